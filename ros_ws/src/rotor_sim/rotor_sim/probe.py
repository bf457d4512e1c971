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

import numpy as np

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
        self.config = config
        self._rng = np.random.default_rng(np.random.SeedSequence(config.seed, spawn_key=(stream,)))

    def set_config(self, config: ProbeConfig) -> None:
        """Change settings at run time (the noise stream continues)."""
        config.validate()
        self.config = config

    def read(
        self, x: np.ndarray, y: np.ndarray, theta: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Probe readings for displacements ``x, y`` (m) at shaft angles ``theta`` (rad)."""
        c = self.config
        out = []
        for ang in (c.x_angle, c.y_angle):
            nx, ny = axis(ang)
            r = x * nx + y * ny
            if c.gap_offset:
                r = r + c.gap_offset
            if c.runout:
                # shaft-fixed pattern: the high spot passes the probe when
                # theta - phase equals the probe's angle (CCW from -y, like theta)
                probe_theta = math.atan2(nx, -ny)
                r = r + c.runout * np.cos(theta - math.radians(c.runout_phase) - probe_theta)
            if c.noise_rms:
                r = r + self._rng.normal(0.0, c.noise_rms, size=np.shape(x))
            out.append(np.asarray(r, dtype=np.float64))
        return out[0], out[1]

    def to_model_axes(self, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Invert the ideal probe geometry: readings back to model x, y (m)."""
        return probes_to_xy(px, py, self.config.x_angle, self.config.y_angle)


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
