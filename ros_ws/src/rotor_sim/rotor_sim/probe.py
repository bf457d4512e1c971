"""Proximity-probe model: what an X/Y probe pair on a real rig reads.

A probe measures the shaft surface displacement along its own axis.  The pair
is mounted at ``x_angle`` and ``y_angle`` degrees from the vertical (top dead
centre), positive towards +x: the usual API 670 pair is X at +45 deg and Y at
-45 deg, i.e. either side of vertical, Y 90 deg counter-clockwise of X.  The
reading of probe ``a`` is ``r . n_a`` with ``n_a = (sin a, cos a)``, plus

* a DC gap offset (m),
* mechanical/electrical runout: a shaft-fixed 1X pattern of amplitude
  ``runout`` (m) seen by each probe at its own angle,
* white Gaussian noise of RMS ``noise_rms`` (m), seeded.

With the defaults (no offset, runout or noise) the readings are the exact
model displacements rotated into the probe axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numba import njit

from .errors import ParameterError
from .params import ParamSpec, check_value, spec

#: Probe settings (``probe.<name>`` on the simulator): unit, meaning, physical range.  The ranges
#: are those of real eddy-current probes (a linear range of about 2 mm, noise and runout far
#: below it), so no reading can overflow.
PROBE_SETTINGS: dict[str, ParamSpec] = {
    "x_angle": spec("deg", "X probe mounting angle from vertical, towards +x", -360.0, 360.0),
    "y_angle": spec("deg", "Y probe mounting angle from vertical, towards +x", -360.0, 360.0),
    "noise_rms": spec("m", "white noise RMS per probe", 0.0, 1e-3),
    "gap_offset": spec("m", "DC gap offset added to the readings", -1e-2, 1e-2),
    "runout": spec("m", "1X mechanical/electrical runout amplitude", 0.0, 1e-3),
    "runout_phase": spec("deg", "runout high spot from the keyphasor mark", -360.0, 360.0),
    "seed": spec("1", "random seed of the probe noise", 0.0, 2.0**63 - 1),
}


@dataclass(frozen=True)
class ProbeConfig:
    """Probe-pair settings (units at the edges: degrees, metres).

    Parameters
    ----------
    x_angle, y_angle : float
        Mounting angles from the vertical, towards +x, deg.
    noise_rms : float
        White noise RMS per probe, m.
    gap_offset : float
        DC offset added to both readings, m.
    runout : float
        Amplitude of the 1X runout pattern, m.
    runout_phase : float
        Shaft angle of the runout high spot from the keyphasor mark, deg.
    seed : int
        Seed of the noise generator.
    """

    x_angle: float = 45.0
    y_angle: float = -45.0
    noise_rms: float = 0.0
    gap_offset: float = 0.0
    runout: float = 0.0
    runout_phase: float = 0.0
    seed: int = 0

    def validate(self) -> None:
        """Check every setting against :data:`PROBE_SETTINGS` and the pair's geometry.

        Raises
        ------
        ParameterError
            Naming the setting (``probe.<name>``).
        """
        for name, setting in PROBE_SETTINGS.items():
            value = getattr(self, name)
            if name == "seed":
                if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2**63:
                    raise ParameterError(
                        "probe.seed",
                        f"{value!r} is out of range: must be an integer {setting.allowed}",
                    )
                continue
            check_value(name, value, PROBE_SETTINGS, label=f"probe.{name}")
        if abs(math.sin(math.radians(self.y_angle - self.x_angle))) < 1e-3:
            raise ParameterError(
                "probe.y_angle",
                f"X and Y probes at {self.x_angle:g} and {self.y_angle:g} deg are parallel; they "
                "must differ",
            )

    @property
    def ideal(self) -> bool:
        """True when the probes add nothing to the motion: no noise, gap offset or runout."""
        return self.noise_rms == 0.0 and self.gap_offset == 0.0 and self.runout == 0.0


def axis(angle_deg: float) -> tuple[float, float]:
    """Unit vector of a probe mounted ``angle_deg`` from vertical towards +x."""
    a = math.radians(angle_deg)
    return math.sin(a), math.cos(a)


class ProbePair:
    """An X/Y probe pair looking at one plane (disc or journal).

    Parameters
    ----------
    config : ProbeConfig
        Mounting and signal settings.
    stream : int
        Index of this pair's independent noise stream (0, 1, ...).
    """

    def __init__(self, config: ProbeConfig, stream: int = 0) -> None:
        config.validate()
        self._rng = np.random.default_rng(np.random.SeedSequence(config.seed, spawn_key=(stream,)))
        self.set_config(config)

    def set_config(self, config: ProbeConfig) -> None:
        """Change settings at run time (the noise stream continues)."""
        config.validate()
        self.config = config
        ax, ay = axis(config.x_angle)
        bx, by = axis(config.y_angle)
        # the kernel's geometry arguments, worked out once per setting rather than per block
        self._geometry = np.array(
            [
                ax,
                ay,
                bx,
                by,
                config.gap_offset,
                config.runout,
                math.radians(config.runout_phase),
                math.atan2(ax, -ay),
                math.atan2(bx, -by),
            ]
        )

    def read(
        self, x: np.ndarray, y: np.ndarray, theta: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Probe readings for displacements ``x, y`` (m) at shaft angles ``theta`` (rad)."""
        n = np.shape(x)[0]
        pts = np.empty((n, 4))
        self.read_points(x, y, theta, np.zeros(n), pts)
        return pts[:, 1].copy(), pts[:, 2].copy()

    def read_points(
        self, x: np.ndarray, y: np.ndarray, theta: np.ndarray, t: np.ndarray, out: np.ndarray
    ) -> bool:
        """Fill ``out`` (n x 4) with block points: ``t - t[0]``, X and Y readings, keyphasor phase.

        One compiled pass per plane and block (the simulator's hot path): the rows are the
        :data:`rotor_sim.blocks.POINT_DTYPE` layout, ready to be sent as they are.

        Parameters
        ----------
        x, y : ndarray
            Displacements of the plane in model axes, m.
        theta : ndarray
            Unwrapped shaft angle, rad.
        t : ndarray
            Sample times, s.
        out : ndarray, shape (n, 4), float64
            Written in place.

        Returns
        -------
        bool
            False if any value written is not finite (the caller must not send it).
        """
        return self.read_blocks(x, y, theta, t, max(1, np.shape(x)[0]), out)

    def read_blocks(
        self,
        x: np.ndarray,
        y: np.ndarray,
        theta: np.ndarray,
        t: np.ndarray,
        block: int,
        out: np.ndarray,
    ) -> bool:
        """:meth:`read_points` of consecutive blocks of ``block`` samples in one compiled pass.

        ``len(x)`` must be a multiple of ``block``; each block's times count from its own first
        sample.  The rows, noise included, are those of one :meth:`read_points` call per block,
        bit for bit: the noise is drawn as before, a block's X then its Y, block after block.
        """
        return read_planes((self,), (x,), (y,), theta, t, block, (out,))[0]

    def to_model_axes(self, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Invert the ideal probe geometry: readings back to model x, y (m)."""
        return probes_to_xy(px, py, self.config.x_angle, self.config.y_angle)

    def _noise(self, n: int, block: int) -> np.ndarray:
        """The noise of ``n`` samples in blocks of ``block``: ``(blocks, 2, block)`` (X, Y), m."""
        c = self.config
        if c.noise_rms:
            return self._rng.normal(0.0, c.noise_rms, size=(n // block, 2, block))
        return _NO_NOISE


def read_planes(
    pairs: Sequence[ProbePair],
    xs: Sequence[np.ndarray],
    ys: Sequence[np.ndarray],
    theta: np.ndarray,
    t: np.ndarray,
    block: int,
    outs: Sequence[np.ndarray],
) -> list[bool]:
    """:meth:`ProbePair.read_blocks` of several planes sampled together, in one compiled pass.

    Plane ``p`` is read by ``pairs[p]`` at displacements ``xs[p], ys[p]`` (m) into ``outs[p]``;
    ``theta`` (rad) and ``t`` (s) are the planes' common shaft angles and times.  The rows are
    :meth:`ProbePair.read_blocks`' of each plane, bit for bit (each pair draws its own noise as
    there); the time and phase columns, the same for every plane, are worked out once.
    Returns, per plane, False if any value written is not finite.
    """
    n = np.shape(theta)[0]
    finite = np.empty(len(pairs), np.bool_)
    _probe_points(
        tuple(xs),
        tuple(ys),
        theta,
        t,
        block,
        np.array([p._geometry for p in pairs]),
        tuple(p._noise(n, block) for p in pairs),
        tuple(outs),
        finite,
    )
    return finite.tolist()


_NO_NOISE = np.empty((0, 2, 1))
_TWO_PI = 2.0 * math.pi
# 2 pi split into its top 26 significant bits and the rest (Cody-Waite): for a whole k below
# 2**26, k * _TWO_PI_HI and k * _TWO_PI_LO are exact products, theta - k * _TWO_PI_HI is exact,
# and so is the last subtraction, whose exact result fmod's remainder always is.
_M, _E = math.frexp(_TWO_PI)
_TWO_PI_HI = math.ldexp(math.floor(math.ldexp(_M, 26)), _E - 26)
_TWO_PI_LO = _TWO_PI - _TWO_PI_HI


#: Angles below this (rad) take the exact fast remainder: k < 2**25 turns, so every product in
#: it is exact; beyond (or below 0, or NaN) the floating remainder.
_FAST_LIMIT = float(1 << 25) * _TWO_PI


@njit(cache=True, inline="always")
def _wrap_fast(theta):
    """:func:`wrap_phase` for ``0 <= theta < _FAST_LIMIT`` (the caller checks)."""
    k = np.floor(theta / _TWO_PI)
    ph = (theta - k * _TWO_PI_HI) - k * _TWO_PI_LO
    # the quotient's rounding can leave the remainder one turn out of range: then the remainder
    # of k -+ 1 (both worked out and one selected: no branch, so the loop stays vectorised)
    below = (theta - (k - 1.0) * _TWO_PI_HI) - (k - 1.0) * _TWO_PI_LO
    above = (theta - (k + 1.0) * _TWO_PI_HI) - (k + 1.0) * _TWO_PI_LO
    return below if ph < 0.0 else (above if ph >= _TWO_PI else ph)


@njit(cache=True)
def wrap_phase(theta):
    """Shaft angle since the once-per-revolution mark, in [0, 2 pi) (``theta`` in rad).

    The one rule for the keyphasor phase: the blocks' ``phase`` column and the shaft message.
    Bit for bit ``theta % (2 pi)`` (tested), without the floating remainder instruction, which
    costs a quarter of the simulator's probe pass.
    """
    if 0.0 <= theta < _FAST_LIMIT:
        return _wrap_fast(theta)
    ph = theta % _TWO_PI  # a negative angle (a few ulps below 0 at most), a huge one, NaN
    if ph >= _TWO_PI:  # a tiny negative theta rounds up to 2 pi
        ph = 0.0
    return ph


@njit(cache=True)
def wrap_phases(theta):
    """:func:`wrap_phase` of each of ``theta`` (rad; a 1-D array), in one compiled call."""
    out = np.empty(theta.shape[0])
    for i in range(theta.shape[0]):
        out[i] = wrap_phase(theta[i])
    return out


@njit(cache=True)
def _probe_points(xs, ys, theta, t, block, geometry, noises, outs, finite):
    """Kernel of :func:`read_planes` (angles in rad, lengths in m).

    ``xs``, ``ys``, ``noises`` and ``outs`` have one entry per plane; ``geometry[p]`` is plane
    ``p``'s ``(ax, ay, bx, by, gap, runout, runout_phase, px_theta, py_theta)``, where
    ``px_theta``/``py_theta`` are the shaft angles at which the runout high spot passes each
    probe (CCW from -y, like theta); a noise is ``(blocks, 2, block)`` (X, Y) or empty (none).
    ``finite[p]`` is set False when a value of plane ``p`` is not finite.
    """
    # Block by block, so that a block's rows stay in the core's cache between the passes: the
    # rows of every plane in one pass (the time and phase once per sample), then each optional
    # term in a pass of its own, in the order of the arithmetic (the same sums as one loop
    # adding the terms sample by sample), then the finiteness check.
    n = theta.shape[0]
    planes = len(outs)
    acc = np.zeros(planes)
    for s in range(0, n, block):
        e = min(s + block, n)
        t0 = t[s]
        for i in range(s, e):
            th = theta[i]
            dt = t[i] - t0
            # the exact fast remainder, else (below 0, huge, NaN) the floating one
            ph = _wrap_fast(th) if 0.0 <= th < _FAST_LIMIT else wrap_phase(th)
            for p in range(planes):
                out, x, y, g = outs[p], xs[p][i], ys[p][i], geometry[p]
                out[i, 0] = dt
                out[i, 1] = x * g[0] + y * g[1]
                out[i, 2] = x * g[2] + y * g[3]
                out[i, 3] = ph
        for p in range(planes):
            out, noise = outs[p], noises[p]
            gap, runout, runout_phase, px_theta, py_theta = geometry[p, 4:]
            if gap != 0.0:
                for i in range(s, e):
                    out[i, 1] = out[i, 1] + gap
                    out[i, 2] = out[i, 2] + gap
            if runout != 0.0:
                for i in range(s, e):
                    out[i, 1] = out[i, 1] + runout * math.cos(theta[i] - runout_phase - px_theta)
                    out[i, 2] = out[i, 2] + runout * math.cos(theta[i] - runout_phase - py_theta)
            if noise.shape[0] > 0:
                b = s // block
                for i in range(s, e):
                    out[i, 1] = out[i, 1] + noise[b, 0, i - s]
                    out[i, 2] = out[i, 2] + noise[b, 1, i - s]
            # all finite <=> the sum of every value times 0 is 0 (an inf or NaN makes it NaN)
            for i in range(s, e):
                acc[p] += out[i, 1] * 0.0 + out[i, 2] * 0.0 + (out[i, 3] + out[i, 0]) * 0.0
    for p in range(planes):
        finite[p] = acc[p] == 0.0


def probes_to_xy(px, py, x_angle: float = 45.0, y_angle: float = -45.0):
    """Solve ``[n_x; n_y] r = [px; py]`` for the displacement ``r = (x, y)``.

    Works for any non-parallel pair (the probes need not be orthogonal).
    """
    ax, ay = axis(x_angle)
    bx, by = axis(y_angle)
    det = ax * by - ay * bx
    x = (by * np.asarray(px) - ay * np.asarray(py)) / det
    y = (-bx * np.asarray(px) + ax * np.asarray(py)) / det
    return x, y
