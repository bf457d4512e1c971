"""Run-up and coast-down through the oil-whirl onset: the record, the onset rule, its limit.

A run-up is a :class:`~rotor_sim.scenario.Scenario` with speed ``ramp`` events
(:func:`ramp_scenario`), played by the scenario player the live simulator uses
(:class:`~rotor_sim.schedule.ScenarioRunner` applying the events at exact RK4 steps to a
:class:`~rotor_sim.simulation.RotorSimulation`, whose ``set_speed(target, rate)`` is the one
speed law of the simulator's ``speed`` / ``speed_ramp_rate`` parameters and of every scenario
ramp).  So ``python -m rotor_sim runup``
and a run-up scenario played live (``config/scenarios/runup_case2.yaml``) integrate the same
trajectory for the same events.

The onset rule (one level, one window, up and down alike, so the rule itself adds no
hysteresis):

* the quantity is the journal's largest sub-synchronous whirl component, the amplitude (0-pk,
  m) of the full spectrum of the noise-free journal orbit ``xj + i yj`` between 0.05 X and
  0.95 X (3 bins clear of 1X) -- what the analyzer reports as ``sub_amplitude``
  (:func:`rotor_sim.analysis.window_features`) -- over a Hann window of ``window`` s, every
  ``hop`` s, assigned to the window's centre time and the mean speed in it;
* relative to the radial clearance c; the level is :data:`DEFAULT_LEVEL` = 0.02 c (the ground
  truth's whirl level, :data:`rotor_sim.truth.SUB_THRESHOLD`: for a circular whirl the
  amplitude equals the RMS the truth uses);
* **appearance** on the way up: the first upward crossing of the level by windows centred
  after the ramp starts; **disappearance** on the way down: the last downward crossing in the
  coast-down; each crossing interpolated linearly in log-amplitude between the two windows
  that straddle it (exponential growth is linear there), and the speed taken at that instant.

The slowly ramped onset lags the quasi-static one (the perturbation needs time to grow: a slow
passage through an instability is delayed, by about ``sqrt(2 r ln(A*/A0) / sigma')`` for a
rate r, a growth rate ``sigma = sigma' (f - f*)`` and a growth from A0 to the level A*), so
:func:`convergence` repeats the run-up at r, r/2, r/4, r/8 and extrapolates with that
``sqrt(r)`` law, and :func:`quasi_static_onset` gives an independent estimate: constant-speed
runs bracketing, by bisection, the lowest speed at which a whirl at or above the level is
present after ``duration`` s.  :func:`linear_threshold` is the linear threshold of the static
equilibrium (:mod:`rotor_sim.stability`), reported beside them and never in place of them:
with unbalance the orbit that loses stability is the 1X orbit, not the equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from . import stability
from .analysis import AnalysisConfig, window_features
from .cases import RunConfig, resolve_run
from .errors import ParameterError
from .params import BearingModel
from .scenario import Scenario, parse
from .schedule import ScenarioRunner
from .simulation import RotorSimulation, Samples, run
from .truth import SUB_THRESHOLD

#: Whirl level of the onset rule, fraction of the radial clearance.
DEFAULT_LEVEL = SUB_THRESHOLD
#: Window of the sub-synchronous amplitude, s (at least :data:`MIN_WINDOW_REVOLUTIONS` revs).
DEFAULT_WINDOW = 0.5
#: The window holds at least this many revolutions at the lowest speed (0.5 X lies 4 bins up).
MIN_WINDOW_REVOLUTIONS = 8.0
#: Window step, s.
DEFAULT_HOP = 0.05
#: Time at the start speed before the ramp, s (the initial conditions ring down).
DEFAULT_SETTLE = 5.0
#: Time at the top speed before the coast-down, and at the end, s.
DEFAULT_HOLD = 1.0
#: Constant-speed run of the quasi-static estimate, s.
QUASI_STATIC_DURATION = 30.0
#: Bisection tolerance of the quasi-static estimate, Hz.
QUASI_STATIC_TOLERANCE = 0.02
#: Rates of the convergence study: r, r/2, r/4, r/8.
CONVERGENCE_DIVISORS = (1, 2, 4, 8)
#: Lowest record sample rate, Hz, and samples per revolution at the top speed at least.
MIN_SAMPLE_RATE = 2000.0
SAMPLES_PER_REV = 8.0
#: Most RK4 steps one ``runup`` command may take (about 5 minutes of one core).
MAX_STEPS = 1.0e9


@dataclass(frozen=True)
class RunupSpec:
    """What to run.

    Parameters
    ----------
    run : RunConfig
        Case, bearing, parameters (SI) and RK4 step dt (s); its speed is ignored.
    start, top : float
        Start and top speed of the run-up, Hz (``start < top``).
    rate : float
        Ramp rate, Hz/s.
    down : bool
        Coast down from ``top`` back to ``start`` at the same rate after the hold.
    settle, hold : float
        Time at ``start`` before the ramp, and at ``top`` (and at the end), s.
    window, hop : float
        Window and window step of the sub-synchronous amplitude, s.
    level : float
        Whirl level of the onset rule, fraction of the clearance.
    """

    run: RunConfig
    start: float
    top: float
    rate: float
    down: bool = False
    settle: float = DEFAULT_SETTLE
    hold: float = DEFAULT_HOLD
    window: float | None = None
    hop: float = DEFAULT_HOP
    level: float = DEFAULT_LEVEL

    @property
    def window_s(self) -> float:
        """The window used, s: ``window`` or the default (>= 8 revolutions at ``start``)."""
        if self.window is not None:
            return self.window
        return max(DEFAULT_WINDOW, MIN_WINDOW_REVOLUTIONS / self.start)

    @property
    def ramp_time(self) -> float:
        """Duration of one ramp, s."""
        return (self.top - self.start) / self.rate

    @property
    def duration(self) -> float:
        """Simulated time of the whole record, s."""
        legs = 2 if self.down else 1
        return self.settle + legs * (self.ramp_time + self.hold)

    def validate(self) -> None:
        """Check the speeds, the rate, the times and the window.

        Raises
        ------
        ParameterError
            Naming the option and what is allowed.
        """
        for name, v in (("--from", self.start), ("--to", self.top), ("--rate", self.rate)):
            if not (v > 0 and math.isfinite(v)):
                raise ParameterError(name, f"must be a finite number > 0, got {v!r}")
        if self.top <= self.start:
            raise ParameterError(
                "--to",
                f"{self.top:g} Hz must be above --from {self.start:g} Hz (a run-up; --down adds "
                "the coast-down from --to back to --from)",
            )
        if self.top > 2000.0:
            raise ParameterError("--to", f"{self.top:g} Hz is above the model's 2000 Hz")
        for name, v in (("--settle", self.settle), ("--hold", self.hold)):
            if not (v >= 0 and math.isfinite(v)):
                raise ParameterError(name, f"must be >= 0 s, got {v!r}")
        if not (0 < self.level < 1):
            raise ParameterError(
                "--level", f"must lie in (0, 1) of the clearance, got {self.level}"
            )
        need = MIN_WINDOW_REVOLUTIONS / self.start
        if self.window_s < need * (1 - 1e-9):
            raise ParameterError(
                "--window",
                f"{self.window_s:g} s holds {self.window_s * self.start:.3g} revolutions at "
                f"{self.start:g} Hz; the whirl band needs >= {MIN_WINDOW_REVOLUTIONS:g}: use "
                f"--window >= {need:.3g} s or a higher --from",
            )
        if not (0 < self.hop <= self.window_s):
            raise ParameterError("--hop", f"must lie in (0, window {self.window_s:g} s]")


def ramp_scenario(
    spec: RunupSpec, rate: float | None = None, down: bool | None = None
) -> Scenario:
    """The run-up as a scenario: hold ``start``, ramp to ``top``, hold, (coast down, hold).

    The same events a scenario file would hold (``kind: ramp, param: speed``), validated by
    :func:`rotor_sim.scenario.parse`.

    Parameters
    ----------
    spec : RunupSpec
        The run (speeds Hz, times s).
    rate : float, optional
        Ramp rate, Hz/s (default ``spec.rate``).
    down : bool, optional
        Add the coast-down (default ``spec.down``).
    """
    rate = spec.rate if rate is None else rate
    down = spec.down if down is None else down
    ramp = (spec.top - spec.start) / rate
    events = [
        {
            "name": "run_up",
            "kind": "ramp",
            "at": spec.settle,
            "fault": "operating",
            "param": "speed",
            "to": spec.top,
            "rate": rate,
        }
    ]
    duration = spec.settle + ramp + spec.hold
    if down:
        events.append(
            {
                "name": "coast_down",
                "kind": "ramp",
                "at": duration,
                "fault": "operating",
                "param": "speed",
                "to": spec.start,
                "rate": rate,
            }
        )
        duration += ramp + spec.hold
    return parse(
        {
            "name": "runup",
            "case": spec.run.case,
            "bearing": spec.run.bearing.value,
            "duration": duration,
            "overrides": {**spec.run.overrides, "speed": spec.start},
            "events": events,
        }
    )


def stride_for(spec: RunupSpec) -> int:
    """RK4 steps per recorded sample: at least 2 kHz and 8 samples per revolution at the top."""
    rate = max(MIN_SAMPLE_RATE, SAMPLES_PER_REV * spec.top)
    return max(1, int(math.floor(1.0 / (spec.run.dt * rate) + 1e-9)))


def play(
    scenario: Scenario,
    run_cfg: RunConfig,
    stride: int,
    progress: Callable[[float], None] | None = None,
    chunk_steps: int = 1 << 18,
) -> Samples:
    """Integrate ``scenario`` from its start, applying its events as the live simulator does.

    The loop of :meth:`rotor_sim.stream.RigStream._advance`: advance to the next change of the
    :class:`~rotor_sim.schedule.ScenarioRunner`, apply it, go on.  On journal contact the
    samples end at the last good one and carry the error.

    Parameters
    ----------
    scenario : Scenario
        Case, bearing, duration (s), starting overrides (SI) and events.
    run_cfg : RunConfig
        Parameters (SI) the overrides apply to, and the RK4 step dt (s).
    stride : int
        RK4 steps per recorded sample.
    progress : callable, optional
        Called with the fraction done (0-1) after every chunk.
    chunk_steps : int
        Most RK4 steps between two progress calls.
    """
    params = run_cfg.params.with_overrides({**scenario.overrides})
    sim = RotorSimulation(params, scenario.bearing, run_cfg.dt)
    runner = ScenarioRunner(scenario, run_cfg.dt)
    n_total = int(round(scenario.duration / run_cfg.dt))
    parts = [sim.initial_sample()]
    done = 0
    while done < n_total and sim.error is None:
        runner.apply_due(sim)
        seg = min(chunk_steps, n_total - done)
        nxt = runner.next_change()
        if nxt is not None:
            seg = min(seg, max(1, nxt - sim.step_index))
        parts.append(sim.advance(seg, stride))
        done += seg
        if progress is not None:
            progress(done / n_total)
    return Samples.joined(parts, sim.error)


@dataclass
class Track:
    """The journal's sub-synchronous whirl amplitude window by window.

    Attributes
    ----------
    time : ndarray
        Window centre, s.
    speed : ndarray
        Mean shaft speed in the window, Hz.
    amplitude : ndarray
        Largest sub-synchronous component (0.05-0.95 X), 0-pk, m.
    frequency : ndarray
        Its frequency, Hz (NaN where the band holds no bin).
    forward : ndarray of bool
        Forward (the sense of rotation) whirl.
    """

    time: np.ndarray
    speed: np.ndarray
    amplitude: np.ndarray
    frequency: np.ndarray
    forward: np.ndarray

    def to_json(self, clearance: float) -> dict[str, Any]:
        """Plain lists (s, Hz, fraction of the clearance, Hz); no NaN (None instead)."""
        return {
            "time_s": self.time.tolist(),
            "speed_hz": self.speed.tolist(),
            "sub_amplitude_c": (self.amplitude / clearance).tolist(),
            "sub_frequency_hz": [f if math.isfinite(f) else None for f in self.frequency.tolist()],
            "forward": [bool(v) for v in self.forward],
        }


def sub_track(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
    window: float,
    hop: float = DEFAULT_HOP,
) -> Track:
    """Sub-synchronous amplitude of the orbit ``x + i y`` per window (the analyzer's feature).

    Parameters
    ----------
    t : ndarray
        Uniform sample times, s.
    x, y : ndarray
        Horizontal and vertical position, m.
    theta : ndarray
        Shaft angle, rad (unwrapped).
    window, hop : float
        Window length and step, s.
    """
    if len(t) < 2:
        empty = np.empty(0)
        return Track(empty, empty, empty, empty, np.empty(0, bool))
    fs = (len(t) - 1) / (t[-1] - t[0])
    n = max(2, int(round(window * fs)))
    h = max(1, int(round(hop * fs)))
    cfg = AnalysisConfig(window=window, x_angle=90.0, y_angle=0.0)
    rows = []
    for i in range(0, len(t) - n + 1, h):
        sl = slice(i, i + n)
        f, _ = window_features(t[sl], x[sl], y[sl], theta[sl], fs, cfg, unwrapped=theta[sl])
        rows.append(
            (0.5 * (t[i] + t[i + n - 1]), f.speed, f.sub_amplitude, f.sub_frequency, f.sub_forward)
        )
    if not rows:
        empty = np.empty(0)
        return Track(empty, empty, empty, empty, np.empty(0, bool))
    a = np.array(rows, dtype=float)
    return Track(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4] > 0.5)


@dataclass
class Crossing:
    """Where the whirl amplitude crosses the level in one leg of the run.

    Attributes
    ----------
    state : str
        ``appeared`` / ``disappeared`` (a crossing), ``present_from_start`` (at or above the
        level in the leg's first window), ``not_reached`` (below it throughout; up) or
        ``persists`` (still above it at the end; down), ``absent`` (below from the start; down).
    time, speed : float or None
        Time (s) and speed (Hz) of the crossing.
    frequency : float or None
        Whirl frequency (Hz) of the window at or above the level next to the crossing.
    background : float or None
        Amplitude in the leg's first window (up) or last window (down), m: the level the
        whirl grew from, or fell to.
    """

    state: str
    time: float | None = None
    speed: float | None = None
    frequency: float | None = None
    background: float | None = None

    def to_json(self) -> dict[str, Any]:
        """Plain data; a whirl ratio is added when there is a crossing."""
        out = {
            "state": self.state,
            "time_s": self.time,
            "speed_hz": self.speed,
            "whirl_frequency_hz": self.frequency,
            "whirl_ratio": (
                self.frequency / self.speed if self.frequency is not None and self.speed else None
            ),
            "background_c": self.background,
        }
        return out


def _interpolate(track: Track, i: int, j: int, level: float) -> tuple[float, float]:
    """Time and speed where the amplitude passes ``level`` between windows i and j (log-linear)."""
    a0, a1 = track.amplitude[i], track.amplitude[j]
    if a0 > 0 and a1 > 0 and a0 != a1:
        u = (math.log(level) - math.log(a0)) / (math.log(a1) - math.log(a0))
    else:
        u = 1.0 if a1 >= level else 0.0
    u = min(1.0, max(0.0, u))
    t = track.time[i] + u * (track.time[j] - track.time[i])
    s = track.speed[i] + u * (track.speed[j] - track.speed[i])
    return float(t), float(s)


def _frequency(track: Track, k: int) -> float | None:
    f = float(track.frequency[k])
    return f if math.isfinite(f) else None


def _leg(track: Track, level: float, t0: float, t1: float):
    """The windows centred in ``[t0, t1]`` (indices), their amplitudes, and which of those are at
    or above ``level`` (positions among them)."""
    idx = np.flatnonzero((track.time >= t0) & (track.time <= t1))
    amp = track.amplitude[idx]
    return idx, amp, np.flatnonzero(amp >= level)


def _at_window(track: Track, status: str, i: int) -> Crossing:
    """A crossing at window ``i`` itself (the whirl there already at the leg's first window, or
    still at its last)."""
    return Crossing(status, float(track.time[i]), float(track.speed[i]), _frequency(track, i))


def appearance(track: Track, level: float, t0: float, t1: float) -> Crossing:
    """First upward crossing of ``level`` by windows centred in ``[t0, t1]``.

    Parameters
    ----------
    track : Track
        Whirl amplitude per window (m).
    level : float
        Whirl level, m.
    t0, t1 : float
        The leg (the ramp up and the hold at the top), s.
    """
    idx, amp, above = _leg(track, level, t0, t1)
    if len(idx) == 0:
        return Crossing("not_reached")
    if len(above) == 0:
        return Crossing("not_reached", background=float(amp[0]))
    k = int(above[0])
    if k == 0:
        return _at_window(track, "present_from_start", int(idx[0]))
    t, s = _interpolate(track, int(idx[k - 1]), int(idx[k]), level)
    return Crossing("appeared", t, s, _frequency(track, int(idx[k])), float(amp[0]))


def disappearance(track: Track, level: float, t0: float, t1: float) -> Crossing:
    """Last downward crossing of ``level`` by windows centred in ``[t0, t1]``.

    Parameters
    ----------
    track : Track
        Whirl amplitude per window (m).
    level : float
        Whirl level, m.
    t0, t1 : float
        The leg (the coast-down and the final hold), s.
    """
    idx, amp, above = _leg(track, level, t0, t1)
    if len(idx) == 0:
        return Crossing("absent")
    if len(above) == 0:
        return Crossing("absent", background=float(amp[-1]))
    k = int(above[-1])
    if k == len(idx) - 1:
        return _at_window(track, "persists", int(idx[-1]))
    t, s = _interpolate(track, int(idx[k]), int(idx[k + 1]), level)
    return Crossing("disappeared", t, s, _frequency(track, int(idx[k])), float(amp[-1]))


@dataclass
class RunupResult:
    """One run-up (and coast-down): the record, the track and the crossings."""

    spec: RunupSpec
    rate: float
    samples: Samples
    track: Track
    up: Crossing
    down: Crossing | None


def run_runup(
    spec: RunupSpec,
    rate: float | None = None,
    down: bool | None = None,
    progress: Callable[[float], None] | None = None,
) -> RunupResult:
    """Play the run-up and find its crossings.

    Parameters
    ----------
    spec : RunupSpec
        The run.
    rate : float, optional
        Ramp rate, Hz/s (default ``spec.rate``).
    down : bool, optional
        Add the coast-down (default ``spec.down``).
    progress : callable, optional
        Called with the fraction done (0-1).
    """
    rate = spec.rate if rate is None else float(rate)
    down = spec.down if down is None else down
    scen = ramp_scenario(spec, rate, down)
    samples = play(scen, spec.run, stride_for(spec), progress)
    track = sub_track(
        samples.t,
        samples.column("xj"),
        samples.column("yj"),
        samples.theta,
        spec.window_s,
        spec.hop,
    )
    level = spec.level * spec.run.params.clearance
    ramp = (spec.top - spec.start) / rate
    top_end = spec.settle + ramp + spec.hold
    up = appearance(track, level, spec.settle, top_end)
    dn = disappearance(track, level, top_end, top_end + ramp + spec.hold) if down else None
    if samples.error is not None:
        # the journal reached the wall: what follows the last sample is unknown
        if up.state == "not_reached":
            up = Crossing("stopped")
        if dn is not None and dn.state in ("persists", "absent"):
            dn = Crossing("stopped")
    return RunupResult(spec, rate, samples, track, up, dn)


def linear_threshold(run_cfg: RunConfig, low: float, high: float, n: int = 200) -> dict[str, Any]:
    """Linear threshold of the static equilibrium between ``low`` and ``high`` Hz.

    Parameters
    ----------
    run_cfg : RunConfig
        Rotor (SI) and bearing.
    low, high : float
        Speed range, Hz.
    n : int
        Speeds of the grid, spaced geometrically (the crossing is refined by Brent's method).

    Returns ``{"state": "threshold" | "unstable_from_start" | "stable_in_range" |
    "no_equilibrium" | "not_linearisable", "threshold_hz", "whirl_ratio", "range_hz",
    "message"}``.
    """
    out: dict[str, Any] = {
        "range_hz": [low, high],
        "threshold_hz": None,
        "whirl_ratio": None,
        "message": "",
    }
    try:
        th = stability.threshold(run_cfg.params, run_cfg.bearing, np.geomspace(low, high, n))
    except stability.StabilityError as exc:
        no_eq = isinstance(exc, stability.NoEquilibriumError)
        out["state"] = "no_equilibrium" if no_eq else "not_linearisable"
        out["message"] = str(exc)
        return out
    if th.unstable_from_start:
        out["state"] = "unstable_from_start"
        out["message"] = f"the equilibrium is linearly unstable already at {low:g} Hz"
    elif th.speed is None:
        out["state"] = "stable_in_range"
        out["message"] = f"the equilibrium is linearly stable from {low:g} to {high:g} Hz"
    else:
        out["state"] = "threshold"
        out["threshold_hz"] = float(th.speed)
        out["whirl_ratio"] = float(th.whirl_ratio)
        out["message"] = (
            f"the equilibrium loses stability at {th.speed:.4g} Hz, whirl ratio "
            f"{th.whirl_ratio:.3f}"
        )
    return out


def whirl_at(spec: RunupSpec, speed: float, duration: float = QUASI_STATIC_DURATION) -> dict:
    """Constant-speed run at ``speed`` (Hz) from the run's initial conditions for ``duration`` (s).

    Returns ``{"speed_hz", "amplitude_c", "present", "wall"}``: the sub-synchronous amplitude
    of the last window (a whole number of revolutions, so 1X sits on a bin), as a fraction of
    c, and whether it is at or above the level (a journal that reached the wall counts as
    whirling).
    """
    run_cfg = spec.run
    params = run_cfg.params.with_overrides({"speed": speed})
    s = run(params, run_cfg.bearing, run_cfg.dt, duration, stride=stride_for(spec))
    if s.error is not None:
        return {"speed_hz": speed, "amplitude_c": None, "present": True, "wall": True}
    fs = (len(s.t) - 1) / (s.t[-1] - s.t[0])
    revs = max(MIN_WINDOW_REVOLUTIONS, round(spec.window_s * speed))
    n = int(round(revs / speed * fs))
    sl = slice(len(s.t) - n, len(s.t))
    tr = sub_track(s.t[sl], s.column("xj")[sl], s.column("yj")[sl], s.theta[sl], n / fs, n / fs)
    amp = float(tr.amplitude[-1]) / run_cfg.params.clearance if len(tr.time) else 0.0
    return {"speed_hz": speed, "amplitude_c": amp, "present": amp >= spec.level, "wall": False}


def quasi_static_onset(
    spec: RunupSpec,
    low: float,
    high: float,
    duration: float = QUASI_STATIC_DURATION,
    tolerance: float = QUASI_STATIC_TOLERANCE,
) -> dict[str, Any]:
    """Lowest speed (Hz) with a whirl at constant speed, by bisection in ``[low, high]`` (Hz).

    ``duration`` (s) is each constant-speed run, ``tolerance`` (Hz) the bracket's final width.

    ``low`` must show no whirl and ``high`` one (else ``state`` is ``not_bracketed``); each
    probe is :func:`whirl_at`.  Returns ``{"state", "onset_hz", "bracket_hz", "runs",
    "duration_s", "tolerance_hz"}``.
    """
    runs = [whirl_at(spec, low, duration), whirl_at(spec, high, duration)]
    out: dict[str, Any] = {
        "duration_s": duration,
        "tolerance_hz": tolerance,
        "runs": runs,
        "onset_hz": None,
        "bracket_hz": [low, high],
    }
    if runs[0]["present"] or not runs[1]["present"]:
        out["state"] = "not_bracketed"
        return out
    lo, hi = low, high
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        r = whirl_at(spec, mid, duration)
        runs.append(r)
        if r["present"]:
            hi = mid
        else:
            lo = mid
    out.update(state="bracketed", onset_hz=0.5 * (lo + hi), bracket_hz=[lo, hi])
    return out


SQRT2 = math.sqrt(2.0)


def extrapolate(rates: list[float], onsets: list[float]) -> dict[str, Any]:
    """The onsets' convergence as the rate halves, and their limit under ``f = f0 + b sqrt(r)``.

    ``rates`` (Hz/s) halve from one to the next; ``onsets`` are Hz.  Returns the differences
    of successive onsets, their ratios (1/sqrt 2 = 0.707 in the sqrt(r) regime), the
    Richardson limit of each successive pair ``f(r/2) - (f(r) - f(r/2)) / (sqrt 2 - 1)`` and,
    as the estimate, the slowest pair's.
    """
    diffs = [a - b for a, b in zip(onsets, onsets[1:])]
    ratios = [b / a if a != 0 else None for a, b in zip(diffs, diffs[1:])]
    limits = [b - (a - b) / (SQRT2 - 1.0) for a, b in zip(onsets, onsets[1:])]
    return {
        "rates_hz_per_s": rates,
        "onset_hz": onsets,
        "differences_hz": diffs,
        "difference_ratios": ratios,
        "richardson_limits_hz": limits,
        "extrapolated_hz": limits[-1] if limits else None,
        "law": "f(r) = f_inf + b sqrt(r); Richardson limit of the two slowest rates",
    }


@dataclass
class Convergence:
    """The run-up at r, r/2, r/4, r/8 and the quasi-static estimate."""

    runs: list[RunupResult] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)
    quasi_static: dict[str, Any] = field(default_factory=dict)


def convergence(
    spec: RunupSpec,
    first: RunupResult | None = None,
    progress: Callable[[float], None] | None = None,
) -> Convergence:
    """Onsets at the rates r / d for d in :data:`CONVERGENCE_DIVISORS`, and their limit.

    ``first`` may pass an up-only run at rate r already made.  The quasi-static bisection runs
    between ``spec.start`` and the fastest run's onset (rounded up by one hop of speed).
    """
    out = Convergence()
    total = sum(CONVERGENCE_DIVISORS)
    done = 0
    for d in CONVERGENCE_DIVISORS:
        rate = spec.rate / d
        if d == 1 and first is not None:
            res = first
        else:

            def part(frac: float, d=d, done=done) -> None:
                if progress is not None:
                    progress((done + frac * d) / total)

            res = run_runup(spec, rate=rate, down=False, progress=part)
        done += d
        out.runs.append(res)
    ok = [r for r in out.runs if r.up.state == "appeared"]
    if len(ok) == len(out.runs):
        out.summary = extrapolate([r.rate for r in ok], [r.up.speed for r in ok])
        out.summary["wall_contact_s"] = [
            r.samples.error.time if r.samples.error is not None else None for r in out.runs
        ]
        high = max(r.up.speed for r in ok) + spec.rate * spec.hop
        out.quasi_static = quasi_static_onset(spec, spec.start, min(high, spec.top))
    else:
        out.summary = {
            "rates_hz_per_s": [r.rate for r in out.runs],
            "states": [r.up.state for r in out.runs],
            "extrapolated_hz": None,
            "law": "no onset at every rate: nothing to extrapolate",
        }
        out.quasi_static = {"state": "not_run", "onset_hz": None}
    return out


def hysteresis(up: Crossing, down: Crossing | None, linear: dict[str, Any]) -> dict[str, Any]:
    """Differences between appearance (up), disappearance (down) and the linear threshold, Hz.

    When the whirl persists to the end of the coast-down, ``up_minus_down_at_least_hz`` is the
    lower bound the record gives (the appearance minus the last window's speed).
    """
    f_up = up.speed if up.state == "appeared" else None
    f_dn = down.speed if down is not None and down.state == "disappeared" else None
    f_lin = linear.get("threshold_hz")

    def diff(a, b):
        return a - b if a is not None and b is not None else None

    # the whirl still there at the end of the coast-down: the hysteresis is at least this
    f_last = down.speed if down is not None and down.state == "persists" else None
    return {
        "up_minus_down_hz": diff(f_up, f_dn),
        "up_minus_down_at_least_hz": diff(f_up, f_last),
        "up_minus_linear_hz": diff(f_up, f_lin),
        "down_minus_linear_hz": diff(f_dn, f_lin),
    }


def linear_range(spec: RunupSpec) -> tuple[float, float]:
    """Speeds of the linear search, Hz: from ``start`` to the model's 2000 Hz."""
    return spec.start, 2000.0


def make_spec(
    case: int,
    bearing: str | BearingModel,
    overrides: dict[str, float],
    start: float,
    top: float,
    rate: float,
    *,
    dt: float | None = None,
    **kwargs: Any,
) -> RunupSpec:
    """A validated :class:`RunupSpec` from command-line values (SI, Hz, Hz/s, s).

    Raises
    ------
    ParameterError
        A ``speed`` override (the run's speeds are ``start`` and ``top``), or any value out of
        its range.
    """
    if "speed" in overrides:
        raise ParameterError("--set speed", "the run's speeds are --from and --to; leave it out")
    run_cfg = resolve_run(case, bearing, overrides, dt=dt, duration=1.0)
    spec = RunupSpec(run_cfg, start, top, rate, **kwargs)
    spec.validate()
    return spec


def cost_steps(spec: RunupSpec, with_convergence: bool) -> float:
    """RK4 steps the command will take (the run, the convergence runs, the bisection)."""
    steps = spec.duration / spec.run.dt
    if with_convergence:
        up = spec.settle + spec.hold
        steps += sum(up + spec.ramp_time * d for d in CONVERGENCE_DIVISORS[1:]) / spec.run.dt
        bisect = 2 + math.ceil(
            math.log2(max(2.0, (spec.top - spec.start) / QUASI_STATIC_TOLERANCE))
        )
        steps += bisect * QUASI_STATIC_DURATION / spec.run.dt
    return steps


def summary_text(result: dict[str, Any]) -> str:
    """The short text report of a ``runup.json`` result."""
    lines = []
    rule = result["rule"]
    lines.append(
        f"run-up case {result['case']} {result['bearing']}: {result['from_hz']:g} -> "
        f"{result['to_hz']:g} Hz at {result['rate_hz_per_s']:g} Hz/s"
        + (" and back" if result["coast_down"] else "")
        + f"; status {result['status']}"
    )
    lines.append(
        f"rule: journal sub-synchronous amplitude (0.05-0.95 X) >= {rule['level_c']:g} c "
        f"({rule['level_m'] * 1e6:.3g} um), {rule['window_s']:g} s Hann window every "
        f"{rule['hop_s']:g} s"
    )

    def leg(name: str, c: dict[str, Any] | None) -> None:
        if c is None:
            return
        if c["speed_hz"] is not None and c["state"] in ("appeared", "disappeared"):
            ratio = f", whirl {c['whirl_ratio']:.3f} X" if c["whirl_ratio"] is not None else ""
            lines.append(
                f"{name}: whirl {c['state']} at {c['speed_hz']:.3f} Hz (t = {c['time_s']:.2f} s)"
                f"{ratio}"
            )
        elif c["speed_hz"] is not None:
            lines.append(f"{name}: whirl {c['state'].replace('_', ' ')} ({c['speed_hz']:.2f} Hz)")
        else:
            lines.append(f"{name}: whirl {c['state'].replace('_', ' ')}")

    if result["error"] is not None:
        lines.append(f"stopped: {result['error']['message']}; the record ends there")
    leg("up", result["up"])
    leg("down", result["down"])
    lin = result["linear"]
    lines.append(f"linear: {lin['message']}")
    hy = result["hysteresis"]
    parts = [
        f"{k.replace('_hz', '').replace('_', ' ')} {v:+.3f} Hz"
        for k, v in hy.items()
        if v is not None
    ]
    if parts:
        lines.append("hysteresis: " + ", ".join(parts))
    conv = result.get("convergence")
    if conv:
        s = conv["summary"]
        if s.get("extrapolated_hz") is not None:
            pairs = ", ".join(
                f"{f:.3f} Hz at {r:g}" for r, f in zip(s["rates_hz_per_s"], s["onset_hz"])
            )
            lines.append(
                f"convergence: {pairs} Hz/s; sqrt(rate) limit {s['extrapolated_hz']:.3f} Hz"
            )
        else:
            lines.append(f"convergence: {s['law']}")
        qs = conv["quasi_static"]
        if qs.get("onset_hz") is not None:
            lo, hi = qs["bracket_hz"]
            lines.append(
                f"quasi-static: whirl present at constant speed from {qs['onset_hz']:.3f} Hz "
                f"(bracket {lo:.3f}-{hi:.3f} Hz, {qs['duration_s']:g} s runs)"
            )
        else:
            lines.append(f"quasi-static: {qs.get('state')}")
    return "\n".join(lines) + "\n"


def result_json(
    main: RunupResult,
    linear: dict[str, Any],
    conv: Convergence | None,
) -> dict[str, Any]:
    """Everything the command reports, as plain data (SI; speeds Hz, amplitudes / c)."""
    spec = main.spec
    c = spec.run.params.clearance
    err = main.samples.error
    out: dict[str, Any] = {
        "format": "rotor_sim-runup/1",
        "case": spec.run.case,
        "bearing": spec.run.bearing.value,
        "params": spec.run.params.to_flat(),
        "overrides": dict(spec.run.overrides),
        "dt_s": spec.run.dt,
        "from_hz": spec.start,
        "to_hz": spec.top,
        "rate_hz_per_s": main.rate,
        "coast_down": spec.down,
        "settle_s": spec.settle,
        "hold_s": spec.hold,
        "duration_s": spec.duration,
        "status": "ok" if err is None else "stopped",
        "error": None if err is None else {"message": str(err), "time_s": err.time},
        "rule": {
            "quantity": "largest sub-synchronous component (0.05-0.95 X, 3 bins clear of 1X) of "
            "the full spectrum of the noise-free journal orbit, 0-pk (analysis.window_features "
            "sub_amplitude)",
            "level_c": spec.level,
            "level_m": spec.level * c,
            "window_s": spec.window_s,
            "hop_s": spec.hop,
            "up": "first upward crossing after the ramp starts",
            "down": "last downward crossing in the coast-down",
            "interpolation": "linear in log amplitude between the two windows around it; time "
            "at the window centre, speed the window's mean",
        },
        "up": main.up.to_json(),
        "down": main.down.to_json() if main.down is not None else None,
        "linear": linear,
        "hysteresis": hysteresis(main.up, main.down, linear),
        "track": main.track.to_json(c),
    }
    for key in ("up", "down"):
        if out[key] is not None and out[key]["background_c"] is not None:
            out[key]["background_c"] /= c
    if conv is not None:
        out["convergence"] = {"summary": conv.summary, "quasi_static": conv.quasi_static}
    return out
