"""Stateful stepping of the rotor model: the one code path every user shares.

:class:`RotorSimulation` owns the state, the step counter and the speed law,
and advances the compiled RK4 kernel of :mod:`rotor_sim.model` in chunks.  The
offline command line, the ROS simulator node and the paper reproduction all
drive it, so a trajectory is the same whoever asks for it.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import model
from .errors import JournalContactError, NonFiniteStateError, ParameterError, SimulationError
from .params import BearingModel, RotorParams

log = logging.getLogger(__name__)


def whole_ratio(ratio: float) -> int | None:
    """``round(ratio)`` when ``ratio`` is a whole number >= 1 (to 1e-6 relative), else None."""
    n = round(ratio)
    return int(n) if n >= 1 and abs(ratio - n) <= 1e-6 * ratio else None


def steps_per_sample(dt: float, sample_rate: float | None, max_rate: float | None = None) -> int:
    """Number of RK4 steps per output sample.

    Parameters
    ----------
    dt : float
        RK4 step, s.
    sample_rate : float or None
        Requested sample rate, Hz; the period must be a whole number of steps.
    max_rate : float or None
        With no ``sample_rate``: output every step, but at most this many
        samples per simulated second (Hz).

    Raises
    ------
    ParameterError
        If ``1 / (sample_rate dt)`` is not a whole number >= 1.
    """
    if sample_rate is None:
        if max_rate is None:
            return 1
        return max(1, math.ceil(1.0 / (dt * max_rate) - 1e-9))
    if not (sample_rate > 0 and math.isfinite(sample_rate)):
        raise ParameterError("sample_rate", f"must be > 0 Hz, got {sample_rate!r}")
    ratio = 1.0 / (sample_rate * dt)
    stride = whole_ratio(ratio)
    if stride is None:
        raise ParameterError(
            "sample_rate",
            f"{sample_rate:g} Hz is not a whole number of steps of dt = {dt:g} s (1/(rate*dt) = "
            f"{ratio:.6g}); use 1/(n*dt) for a whole n >= 1, e.g. "
            f"{1.0 / (max(1, round(ratio)) * dt):g} Hz",
        )
    return stride


@dataclass(frozen=True)
class Samples:
    """A run of consecutive output samples.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times, s.
    state : ndarray, shape (n, 6)
        ``[xc, vxc, yc, vyc, xj, yj]`` at those times, m and m/s.
    theta : ndarray, shape (n,)
        Shaft angle at those times, rad (unwrapped).
    omega : ndarray, shape (n,)
        Shaft speed at those times, rad/s.
    error : SimulationError or None
        Set when the run stopped early (journal at the wall, non-finite
        state); the samples are the good ones before that point.
    """

    t: np.ndarray
    state: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    error: SimulationError | None = None

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @classmethod
    def joined(cls, parts: "list[Samples]", error: SimulationError | None) -> "Samples":
        """Consecutive runs ``parts`` as one, ending with ``error`` (None: ran to the end)."""
        return cls(
            np.concatenate([p.t for p in parts]),
            np.concatenate([p.state for p in parts]),
            np.concatenate([p.theta for p in parts]),
            np.concatenate([p.omega for p in parts]),
            error,
        )

    def column(self, name: str) -> np.ndarray:
        """One state variable by name (``xc``, ``vxc``, ``yc``, ``vyc``, ``xj``, ``yj``)."""
        return self.state[:, model.STATE_NAMES.index(name)]


class RotorSimulation:
    """The rotor-bearing model advancing in fixed RK4 steps.

    Parameters
    ----------
    params : RotorParams
        Physical parameters (SI) and initial conditions.
    bearing : BearingModel or str
        Fluid-film model.
    dt : float
        RK4 step, s.
    """

    def __init__(self, params: RotorParams, bearing: BearingModel | str, dt: float) -> None:
        if not (dt > 0 and math.isfinite(dt)):
            raise ParameterError("dt", f"must be > 0 s, got {dt!r}")
        params.validate()
        self.bearing = BearingModel.parse(bearing)
        self.dt = float(dt)
        self._use_params(params)
        self.reset()

    # -- state ---------------------------------------------------------------
    def reset(self) -> None:
        """Return to the initial conditions at t = 0 and the parameters' speed."""
        ic = self._params.initial
        self.state = np.array([ic.xc, ic.vxc, ic.yc, ic.vyc, ic.xj, ic.yj], dtype=np.float64)
        self.step_index = 0
        self._t_ref = 0.0
        self._theta_ref = 0.0
        self._omega_ref = self._params.omega
        self._alpha = 0.0
        self._omega_target = self._params.omega
        self._ramp_rate = 0.0
        self.error: SimulationError | None = None

    @property
    def params(self) -> RotorParams:
        """Current physical parameters."""
        return self._params

    @property
    def packed(self) -> np.ndarray:
        """Current parameters as the kernels take them (:func:`rotor_sim.model.pack_params`)."""
        return self._packed

    @property
    def time(self) -> float:
        """Simulated time of the current state, s."""
        return self.step_index * self.dt

    def theta_at(self, t):
        """Shaft angle at time(s) ``t`` (s; a float or an array) under the current speed law, rad.

        The one place the shaft-angle law lives in Python (the numba kernel has its own copy).
        """
        tau = t - self._t_ref
        return self._theta_ref + tau * (self._omega_ref + 0.5 * self._alpha * tau)

    def omega_at(self, t: float) -> float:
        """Shaft speed at time ``t`` under the current speed law, rad/s."""
        return self._omega_ref + self._alpha * (t - self._t_ref)

    @property
    def theta(self) -> float:
        """Shaft angle now, rad (unwrapped)."""
        return self.theta_at(self.time)

    @property
    def omega(self) -> float:
        """Shaft speed now, rad/s."""
        return self.omega_at(self.time)

    @property
    def eccentricity(self) -> float:
        """Journal eccentricity ratio now."""
        return math.hypot(self.state[4], self.state[5]) / self._params.clearance

    @property
    def attitude(self) -> float:
        """Journal attitude angle psi now (Eq. 9: x = e sin psi, y = -e cos psi), rad."""
        return math.atan2(self.state[4], -self.state[5])

    @property
    def ramping(self) -> bool:
        """True while the speed moves towards its target."""
        return self._alpha != 0.0

    # -- runtime changes -----------------------------------------------------
    def _use_params(self, params: RotorParams) -> None:
        """Adopt ``params`` and pack them for the kernel once, not at every :meth:`advance`."""
        self._params = params
        self._packed = model.pack_params(params, self.bearing)

    def set_params(self, params: RotorParams) -> None:
        """Change physical parameters from now on; the state is kept.

        A change of ``speed`` here is a step change (use :meth:`set_speed`
        for a ramp).
        """
        params.validate()
        old = self._params
        self._use_params(params)
        if params.speed != old.speed:
            self.set_speed(params.speed, 0.0)

    def update_params(self, changes: dict[str, float]) -> None:
        """Change some parameters (not ``speed``) to values already checked; the state is kept.

        The fast path for scenario updates (many per second): no re-validation of the whole
        set, which :meth:`set_params` does.
        """
        self._use_params(dataclasses.replace(self._params, **changes))

    def set_speed(self, speed_hz: float, ramp_rate: float = 0.0) -> None:
        """Move the shaft speed to ``speed_hz`` (Hz) at ``ramp_rate`` (Hz/s; 0 = at once).

        The shaft angle stays continuous; the speed changes linearly and lands
        exactly on the target at a step boundary.
        """
        if not (speed_hz >= 0 and math.isfinite(speed_hz)):
            raise ParameterError("speed", f"must be >= 0 Hz, got {speed_hz!r}")
        if not (ramp_rate >= 0 and math.isfinite(ramp_rate)):
            raise ParameterError("speed_ramp_rate", f"must be >= 0 Hz/s, got {ramp_rate!r}")
        t = self.time
        self._theta_ref = self.theta_at(t)
        self._omega_ref = self.omega_at(t)
        self._t_ref = t
        self._omega_target = 2.0 * math.pi * speed_hz
        self._ramp_rate = 2.0 * math.pi * ramp_rate
        self._alpha = 0.0
        if self._omega_target == self._omega_ref:
            pass
        elif ramp_rate == 0.0:
            self._omega_ref = self._omega_target
        else:
            self._alpha = math.copysign(self._ramp_rate, self._omega_target - self._omega_ref)
        self._use_params(RotorParams.from_flat({**self._params.to_flat(), "speed": speed_hz}))

    def _ramp_steps_left(self) -> int:
        """Whole steps until the ramp reaches its target; re-times the ramp to land on a step."""
        t = self.time
        remaining = (self._omega_target - self.omega_at(t)) / self._alpha
        n = max(1, math.ceil(remaining / self.dt - 1e-9))
        # Re-reference so omega hits the target exactly after n steps.
        self._theta_ref = self.theta_at(t)
        self._omega_ref = self.omega_at(t)
        self._t_ref = t
        self._alpha = (self._omega_target - self._omega_ref) / (n * self.dt)
        return n

    # -- stepping ------------------------------------------------------------
    def advance(self, n_steps: int, stride: int = 1) -> Samples:
        """Take ``n_steps`` RK4 steps; return the states at steps that are multiples of ``stride``.

        On journal contact or a non-finite state the run stops: the returned
        :class:`Samples` hold the good samples and ``error`` says what happened
        (the same error is kept in :attr:`error`; further calls return nothing
        until :meth:`reset`).
        """
        if n_steps < 0:
            raise ParameterError("n_steps", f"must be >= 0, got {n_steps!r}")
        if stride < 1:
            raise ParameterError("stride", f"must be >= 1 step, got {stride!r}")
        cap = n_steps // stride + 1
        out = np.empty((cap, model.STATE_SIZE))
        out_t = np.empty(cap)
        out_theta = np.empty(cap)
        out_omega = np.empty(cap)
        written = 0
        done = 0
        while done < n_steps and self.error is None:
            chunk = n_steps - done
            if self._alpha != 0.0:
                chunk = min(chunk, self._ramp_steps_left())
            status, steps, w = model.rk4_integrate(
                self.state,
                self._packed,
                0.0,
                self.step_index,
                chunk,
                self.dt,
                self._t_ref,
                self._theta_ref,
                self._omega_ref,
                self._alpha,
                stride,
                out[written:],
                out_t[written:],
                out_theta[written:],
                out_omega[written:],
            )
            written += w
            self.step_index += steps
            done += steps
            if status == model.STATUS_WALL:
                self.error = JournalContactError(
                    self.time, self.eccentricity, "journal reached the bearing wall"
                )
            elif status == model.STATUS_NONFINITE:
                self.error = NonFiniteStateError(
                    self.time, self.eccentricity, "state stopped being finite (step too large?)"
                )
            elif (
                self._alpha != 0.0
                and steps == chunk
                and abs(self.omega - self._omega_target) <= 1e-9 * max(1.0, self._omega_target)
            ):
                # The ramp has landed on its target: hold the speed.
                self._theta_ref = self.theta
                self._omega_ref = self._omega_target
                self._t_ref = self.time
                self._alpha = 0.0
        if self.error is not None and done < n_steps:
            log.error("%s", self.error)
        return Samples(
            out_t[:written], out[:written], out_theta[:written], out_omega[:written], self.error
        )

    def warm_up(self) -> None:
        """Load (or compile) the numba kernel now, on a scratch copy of the state.

        The first call of a cached numba function costs a few tenths of a second; a real-time
        caller does this before its clock starts, so the first block is not late.
        """
        out = np.empty((2, model.STATE_SIZE))
        model.rk4_integrate(
            self.state.copy(),
            self._packed,
            0.0,
            self.step_index,
            1,
            self.dt,
            self._t_ref,
            self._theta_ref,
            self._omega_ref,
            self._alpha,
            1,
            out,
            np.empty(2),
            np.empty(2),
            np.empty(2),
        )

    def initial_sample(self) -> Samples:
        """The current state as a one-sample :class:`Samples` (e.g. t = 0 of a run)."""
        return Samples(
            np.array([self.time]),
            self.state.reshape(1, -1).copy(),
            np.array([self.theta]),
            np.array([self.omega]),
        )


def run(
    params: RotorParams,
    bearing: BearingModel | str,
    dt: float,
    duration: float,
    stride: int = 1,
    progress: Callable[[float], None] | None = None,
    chunk_steps: int = 1 << 18,
) -> Samples:
    """Integrate from the initial conditions for ``duration`` s; sample every ``stride`` steps.

    The samples include t = 0.

    ``progress`` (if given) is called with the fraction done after every chunk.
    On journal contact the result ends at the last good sample and carries the
    error in ``Samples.error``.
    """
    sim = RotorSimulation(params, bearing, dt)
    n_total = int(round(duration / dt))
    if n_total < 1:
        raise ParameterError(
            "duration", f"must be at least one step dt = {dt:g} s, got {duration:g} s"
        )
    chunk_steps = max(stride, (chunk_steps // stride) * stride)
    parts = [sim.initial_sample()]
    done = 0
    while done < n_total:
        n = min(chunk_steps, n_total - done)
        part = sim.advance(n, stride)
        parts.append(part)
        done += n
        if progress is not None:
            progress(done / n_total)
        if part.error is not None:
            break
    return Samples.joined(parts, sim.error)
