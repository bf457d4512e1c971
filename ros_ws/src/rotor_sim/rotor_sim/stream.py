"""The virtual rig as a stream of probe blocks (no ROS).

:class:`RigStream` cuts the output of :class:`~rotor_sim.simulation.RotorSimulation`
into blocks of consecutive samples, applies the probe model to the disc and
journal planes and stamps everything in integer nanoseconds of simulated
time.  Sample ``k`` of the stream is at ``k / sample_rate`` s (t = 0 is the
initial state, as in the offline output); block ``n + 1`` starts one sample
period after block ``n`` ends.  After a :meth:`RigStream.reset` the model
restarts from its initial conditions while the stream clock runs on, so
subscribers and bags never see time go backwards.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from .blocks import ProbeBlock
from .errors import ParameterError, SimulationError
from .model import STATE_NAMES
from .probe import ProbeConfig, ProbePair, read_planes, wrap_phase, wrap_phases
from .scenario import Event, Scenario
from .schedule import Edge, ScenarioRunner
from .sensor_faults import SensorFaults
from .simulation import RotorSimulation, Samples, whole_ratio
from .truth import Truth, TruthEvaluator

log = logging.getLogger(__name__)

PLANES = ("disc", "journal")
#: State columns (x, y) each probe plane looks at.
_PLANE_COLUMNS = {
    plane: tuple(STATE_NAMES.index(n) for n in names)
    for plane, names in {"disc": ("xc", "yc"), "journal": ("xj", "yj")}.items()
}


def _ns_array(t: np.ndarray) -> np.ndarray:
    """:meth:`RigStream._ns` of each of ``t`` (s), as int64 ns: the same rounding (to nearest,
    ties to even) of the same products."""
    return np.rint(t * 1e9).astype(np.int64)


def block_size(sample_rate: float, publish_rate: float) -> int:
    """Samples per block; ``sample_rate / publish_rate`` must be whole.

    Raises
    ------
    ParameterError
        Naming ``publish_rate`` if it does not divide the sample rate.
    """
    if not (publish_rate > 0 and math.isfinite(publish_rate)):
        raise ParameterError("publish_rate", f"must be > 0 blocks/s, got {publish_rate!r}")
    ratio = sample_rate / publish_rate
    n = whole_ratio(ratio)
    if n is None:
        raise ParameterError(
            "publish_rate",
            f"{publish_rate:g} blocks/s does not divide sample_rate = {sample_rate:g} Hz into "
            f"whole blocks (ratio {ratio:.6g}); allowed: sample_rate / n for whole n >= 1",
        )
    return n


@dataclass
class RigBlock:
    """One block for every plane, plus the shaft state at its last sample.

    Attributes
    ----------
    planes : dict
        ``{"disc": ProbeBlock, "journal": ProbeBlock}``.
    stamp_ns : int
        Stream time of the first sample, ns.
    end_ns : int
        Stream time one sample period after the last sample, ns (the time the
        simulation has reached).
    theta, omega : float
        Shaft angle (rad, wrapped to [0, 2 pi)) and speed (rad/s) at the last sample.
    eccentricity, attitude : float
        Journal eccentricity ratio and attitude angle (rad) at the last sample.
    last_ns : int
        Stream time of the last sample, ns.
    samples : int
        Samples per plane in the block (a plane lost to a dropout is absent from ``planes``).
    truth : Truth
        Ground truth of the block (:mod:`rotor_sim.truth`).
    edges : list of Edge
        Scenario events that started or ended in the block (stream time in ``stream_time``).
    active : list of Event
        Scenario events holding at the block's last sample.
    error : SimulationError or None
        Set on the last block before the journal reached the wall.
    """

    planes: dict[str, ProbeBlock]
    stamp_ns: int
    end_ns: int
    theta: float
    omega: float
    eccentricity: float
    attitude: float
    last_ns: int
    samples: int
    truth: Truth | None = None
    edges: list[Edge] = field(default_factory=list)
    active: list[Event] = field(default_factory=list)
    error: SimulationError | None = None

    def __len__(self) -> int:
        return self.samples


@dataclass
class BlockColumns:
    """Consecutive whole blocks of one batch (:meth:`RigStream.next_batch`) as columns: what
    the offline writer sends of them, without a :class:`RigBlock` and two probe blocks each.

    Every block has ``samples`` samples on both planes, no scenario edge and no error, and the
    same ``active`` events.  Arrays have one entry per block (times in ns of stream time, the
    same values as the blocks' attributes of those names).

    Attributes
    ----------
    samples : int
        Samples per block.
    stamp_ns, last_ns, end_ns : ndarray of int64
        :attr:`RigBlock.stamp_ns`, ``last_ns``, ``end_ns`` (also each plane's stamp).
    theta, omega : ndarray
        Shaft angle at the last sample (rad, wrapped to [0, 2 pi)) and speed (rad/s).
    points : dict
        ``{plane: (blocks * samples, 4) rows}``: the blocks' probe rows one after another.
    truths : list of Truth or None
        Per block (None: the stream computes no truth).
    active : list of Event
        Scenario events holding at every block's last sample.
    """

    samples: int
    stamp_ns: np.ndarray
    last_ns: np.ndarray
    end_ns: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    points: dict[str, np.ndarray]
    truths: list[Truth] | None
    active: list[Event]

    def __len__(self) -> int:
        return int(self.stamp_ns.size)


class RigStream:
    """Blocks of probe samples from a running simulation.

    Parameters
    ----------
    sim : RotorSimulation
        The model (fresh, at its initial conditions).
    stride : int
        RK4 steps per sample.
    samples_per_block : int
        Samples per block.
    probe : ProbeConfig
        Probe settings used for both planes (independent noise streams).
    scenario : Scenario, optional
        Events to apply as the model advances (its overrides must already be in ``sim``).
    truth : bool
        Compute the ground truth of every block (:mod:`rotor_sim.truth`).
    """

    def __init__(
        self,
        sim: RotorSimulation,
        stride: int,
        samples_per_block: int,
        probe: ProbeConfig | None = None,
        scenario: Scenario | None = None,
        truth: bool = True,
    ) -> None:
        self.sim = sim
        self.stride = int(stride)
        self.samples_per_block = int(samples_per_block)
        probe = probe or ProbeConfig()
        self.probes = {plane: ProbePair(probe, i) for i, plane in enumerate(PLANES)}
        self.scenario = scenario
        self.runner = ScenarioRunner(scenario, sim.dt) if scenario is not None else None
        self._initial_params = sim.params
        self.sensor_faults = SensorFaults(scenario.events if scenario else (), probe.seed)
        self.truth = (
            TruthEvaluator({p: probe for p in PLANES}, self.samples_per_block * sim.dt * stride)
            if truth
            else None
        )
        self.sample_period = sim.dt * self.stride
        self._offset_ns = 0  # stream time of the model's t = 0
        self._next_ns = 0  # stream time of the next sample
        self._emit_initial = True
        self.samples_emitted = 0
        self.blocks_emitted = 0

    @property
    def error(self) -> SimulationError | None:
        """The simulation error (journal contact) that stopped the model, or None."""
        return self.sim.error

    @property
    def time_ns(self) -> int:
        """Stream time the simulation has reached (next sample's time), ns."""
        return self._next_ns

    @property
    def time(self) -> float:
        """Stream time the simulation has reached, s."""
        return self.time_ns * 1e-9

    def stream_time(self, model_time: float) -> float:
        """Stream time (s) of a time (s) of the current model run, which restarts at 0 on reset."""
        return self._offset_ns * 1e-9 + model_time

    def set_probe(self, config: ProbeConfig) -> None:
        """Use ``config`` for both probe pairs from the next block on (noise streams continue)."""
        for p in self.probes.values():
            p.set_config(config)
        if self.truth is not None:
            self.truth.set_probes({p: config for p in PLANES})

    def reset(self) -> None:
        """Restart the model from its initial conditions; the stream clock runs on.

        A scenario restarts too, from its own start (its parameters as they were at t = 0).
        """
        if self.runner is not None:
            # the scenario replays from its start: from the parameters it started with, not
            # from what its events made of them
            self.sim.set_params(self._initial_params)
        self.sim.reset()
        self._offset_ns = self._next_ns
        self._emit_initial = True
        if self.runner is not None:
            self.runner.reset()
        self.sensor_faults.reset()
        if self.truth is not None:
            self.truth.reset()

    @staticmethod
    def _ns(t: float) -> int:
        # float() first: rounding a numpy scalar costs ten times as much (same value)
        return round(float(t) * 1e9)

    def next_block(self) -> RigBlock | None:
        """Integrate and return the next block; None once the model has stopped.

        When the journal reaches the wall inside a block, the good samples
        before it come back as a shorter final block carrying ``error``.
        """
        if self.sim.error is not None:
            return None
        n = self.samples_per_block
        parts: list[Samples] = []
        edges: list[Edge] = []
        if self._emit_initial:
            if self.runner is not None:  # events at t = 0 hold from the first sample
                edges += self.runner.apply_due(self.sim)
            parts.append(self.sim.initial_sample())
            n -= 1
            self._emit_initial = False
        if n > 0:
            parts += self._advance(n * self.stride, edges)
        if len(parts) == 1:
            t, state, theta, omega = parts[0].t, parts[0].state, parts[0].theta, parts[0].omega
        else:
            t = np.concatenate([p.t for p in parts])
            state = np.concatenate([p.state for p in parts])
            theta = np.concatenate([p.theta for p in parts])
            omega = np.concatenate([p.omega for p in parts])
        if t.size == 0:
            return None
        return self._block(t, state, theta, omega, edges, self.sim.error)

    def next_blocks(self, count: int, end_ns: int | None = None) -> list[RigBlock]:
        """The next ``count`` blocks at once, or fewer; ``[]`` once the model has stopped.

        With ``end_ns`` (stream time, ns), no more blocks than it takes to reach it (at least one).

        The blocks :meth:`next_block` would give, bit for bit (tested), from one integration
        call instead of ``count``: what an offline writer or a run at time_scale 0 wants.  A batch
        stops before a scenario change, and none is made while the speed ramps (each block of a
        ramp re-references the speed law), at the first block, or after a reset: those come one
        at a time.
        """
        return self._batch(count, end_ns, False)[1]

    def next_batch(
        self, count: int, end_ns: int | None = None
    ) -> tuple[BlockColumns | None, list[RigBlock]]:
        """:meth:`next_blocks` with its leading run of like whole blocks as columns.

        Returns ``(columns, blocks)``: the batch's first blocks as :class:`BlockColumns` (None
        when fewer than two qualify: no edge, no error, no sensor fault, the same active
        events), then the rest of them as :class:`RigBlock`.  The same blocks, values and
        stream state as :meth:`next_blocks` (tested), without the Python objects of each block
        of the run: what the offline writer wants.
        """
        return self._batch(count, end_ns, True)

    def _batch(
        self, count: int, end_ns: int | None, columns: bool
    ) -> tuple[BlockColumns | None, list[RigBlock]]:
        """:meth:`next_batch`; with ``columns`` False every block as a :class:`RigBlock`."""
        if self.sim.error is not None:
            return None, []
        if end_ns is not None:
            block_ns = self.samples_per_block * self.sample_period * 1e9
            count = min(count, max(1, math.ceil((end_ns - self._next_ns) / block_ns - 1e-9)))
        edges = self.runner.apply_due(self.sim) if self.runner is not None else []
        steps = self.samples_per_block * self.stride
        if (
            count > 1
            and self.runner is not None
            and (nxt := self.runner.next_change()) is not None
        ):
            count = min(count, (nxt - self.sim.step_index) // steps)
        if count < 2 or edges or self._emit_initial or self.sim.ramping:
            block = self.next_block()
            if block is not None and edges:
                block.edges[:0] = edges
            return None, [] if block is None else [block]
        s = self.sim.advance(count * steps, self.stride)
        m = len(s)
        n = self.samples_per_block
        short = m % n != 0  # the journal reached the wall inside the last block
        if self.runner is not None and (short or self.sim.error is None):
            edges = self.runner.apply_due(self.sim)
        whole = m - m % n
        # the probe pass and the truth of the whole blocks in one compiled call each (the same
        # rows and truths as block by block); with sensor faults the probe pass goes block by
        # block (a fault may drop or alter a block), the truth still in one call
        points, truths = {}, []
        if whole and not self.sensor_faults.events:
            points = {plane: np.empty((whole, 4)) for plane in PLANES}
            finite = read_planes(
                [self.probes[plane] for plane in PLANES],
                [s.state[:whole, _PLANE_COLUMNS[plane][0]] for plane in PLANES],
                [s.state[:whole, _PLANE_COLUMNS[plane][1]] for plane in PLANES],
                s.theta[:whole],
                s.t[:whole],
                n,
                list(points.values()),
            )
            for plane, ok in zip(PLANES, finite):
                if not ok:
                    self._not_finite(plane)
        if whole and self.truth is not None:
            truths = self.truth.evaluate_blocks(
                s.t[:whole],
                s.state[:whole],
                s.theta[:whole],
                s.omega[:whole],
                n,
                self.sim.params,
                self.sim.packed,
            )
        # the leading whole blocks without the batch's edges (on its last block) as columns
        run = whole // n - (1 if edges and whole == m else 0) if columns and points else 0
        cols = self._columns(s, run, points, truths) if run >= 2 else None
        skip = 0 if cols is None else len(cols)
        blocks = []
        for i, start in enumerate(range(skip * n, m, n), skip):
            stop = min(start + n, m)
            last = stop == m
            blocks.append(
                self._block(
                    s.t[start:stop],
                    s.state[start:stop],
                    s.theta[start:stop],
                    s.omega[start:stop],
                    edges if last else [],
                    self.sim.error if last and short else None,
                    {plane: pts[start:stop] for plane, pts in points.items()}
                    if stop <= whole
                    else None,
                    truths[i] if stop <= whole and truths else None,
                )
            )
        return cols, blocks

    def _columns(
        self, s: Samples, run: int, points: dict[str, np.ndarray], truths: list[Truth]
    ) -> BlockColumns | None:
        """The first ``run`` blocks of the batch ``s`` as :class:`BlockColumns`, the stream's
        state moved on as by their :meth:`_block` calls; None if their active events differ."""
        n = self.samples_per_block
        end = run * n
        first, last = s.t[:end:n], s.t[n - 1 : end : n]
        active = self.runner.active(float(last[0])) if self.runner is not None else []
        # an event holds from its start on (no edge inside the run): the same at both ends,
        # the same at every block between
        if self.runner is not None and self.runner.active(float(last[-1])) != active:
            return None
        stamp = self._offset_ns + _ns_array(first)
        cols = BlockColumns(
            samples=n,
            stamp_ns=stamp,
            last_ns=stamp + _ns_array(last - first),
            end_ns=self._offset_ns + _ns_array(last + self.sample_period),
            theta=wrap_phases(s.theta[n - 1 : end : n]),
            omega=s.omega[n - 1 : end : n],
            points={plane: pts[:end] for plane, pts in points.items()},
            truths=truths[:run] if truths else None,
            active=active,
        )
        self.samples_emitted += end
        self.blocks_emitted += run
        self._next_ns = int(cols.end_ns[-1])
        return cols

    def _block(
        self,
        t: np.ndarray,
        state: np.ndarray,
        theta: np.ndarray,
        omega: np.ndarray,
        edges: list[Edge],
        error: SimulationError | None,
        points: dict[str, np.ndarray] | None = None,
        truth: Truth | None = None,
    ) -> RigBlock:
        """Probe readings, truth and stamps of the model samples of one block.

        ``points`` (per plane) and ``truth`` are the block's probe rows and truth when a batch
        already worked them out; the rest is done here.
        """
        stamp_ns = self._offset_ns + self._ns(t[0])
        planes = {}
        for plane in PLANES:
            pts = points.get(plane) if points else None
            if pts is None:
                cx, cy = _PLANE_COLUMNS[plane]
                pts = np.empty((t.size, 4))
                probe = self.probes[plane]
                finite = probe.read_points(state[:, cx], state[:, cy], theta, t, pts)
                if self.sensor_faults.events:
                    if not self.sensor_faults.apply(
                        plane, pts, t, theta, probe.config, self.sample_period
                    ):
                        continue  # lost to a dropout: the stream shows a gap
                    finite = finite and bool(np.isfinite(pts).all())  # re-checked after faults
                if not finite:
                    self._not_finite(plane)
            planes[plane] = ProbeBlock.from_points(stamp_ns, pts, plane)
        if truth is None and self.truth is not None:
            truth = self.truth.evaluate(t, state, theta, omega, self.sim.params, self.sim.packed)
        self.samples_emitted += t.size
        self.blocks_emitted += 1
        xj, yj = state[-1, _PLANE_COLUMNS["journal"][0]], state[-1, _PLANE_COLUMNS["journal"][1]]
        self._next_ns = self._offset_ns + self._ns(t[-1] + self.sample_period)
        return RigBlock(
            planes=planes,
            stamp_ns=stamp_ns,
            end_ns=self._next_ns,
            theta=float(wrap_phase(float(theta[-1]))),
            eccentricity=math.hypot(xj, yj) / self.sim.params.clearance,
            attitude=math.atan2(xj, -yj),
            omega=float(omega[-1]),
            last_ns=stamp_ns + self._ns(t[-1] - t[0]),
            samples=int(t.size),
            truth=truth,
            edges=edges,
            active=self.runner.active(float(t[-1])) if self.runner is not None else [],
            error=error,
        )

    def _not_finite(self, plane: str) -> None:
        raise SimulationError(
            self.sim.time, self.sim.eccentricity, f"non-finite {plane} probe reading"
        )

    def _advance(self, n_steps: int, edges: list[Edge]) -> list[Samples]:
        """Advance ``n_steps`` RK4 steps, stopping at every scenario change to apply it."""
        if self.runner is None:
            return [self.sim.advance(n_steps, self.stride)]
        parts = []
        done = 0
        while done < n_steps and self.sim.error is None:
            edges += self.runner.apply_due(self.sim)
            nxt = self.runner.next_change()
            seg = n_steps - done
            if nxt is not None:
                seg = min(seg, max(1, nxt - self.sim.step_index))
            parts.append(self.sim.advance(seg, self.stride))
            done += seg
        edges += self.runner.apply_due(self.sim)
        return parts
