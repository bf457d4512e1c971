"""Labelled corpora: many scenario bags drawn from one spec, with a manifest (no ROS).

A corpus spec (YAML) names scenario templates (:mod:`rotor_sim.scenario`), how many items of
each, the values to draw for each item and one seed::

    name: my_corpus
    seed: 2026                       # 0 <= seed < 2**63
    compression: none                # MCAP chunk compression: none (default), lz4, zstd
    groups:
      - template: blade_loss         # a shipped scenario, a path (relative to the spec), or an
        count: 20                    # inline scenario mapping (then give the group a name)
        draw:                        # path in the scenario: distribution
          overrides.speed: {uniform: [25.0, 35.0]}              # Hz
          probe.noise_rms: {loguniform: [1.0e-8, 1.0e-7]}       # m
          events.blade_loss.at: {uniform: [5.0, 15.0]}          # s
          events.blade_loss.set.unbalance: {uniform: [2.0e-5, 5.0e-5]}   # m

Paths: ``duration``, ``overrides.<parameter>``, ``probe.<setting>``, ``events.<event name>.<key>``
and ``events.<event name>.set.<parameter>``; values in the scenario format's units.
Distributions: a plain value (constant), ``{uniform: [lo, hi]}``, ``{loguniform: [lo, hi]}``,
``{integer: [lo, hi]}`` (both ends included) and ``{choice: [a, b, ...]}``.

Item ``i`` (counted over the groups in order) is a pure function of (spec, seed, i): its draws
come from ``numpy.random.SeedSequence(seed, spawn_key=(i,))`` and so does its probe-noise seed
(``probe.seed``, unless the group draws it), so a corpus does not depend on how many processes
or which machines make it.  Every drawn scenario is validated by the scenario module before
anything is written; a bad draw is one line naming the group, the item and the problem.

:func:`make_item` is the task: it writes one item's bag with :func:`rotor_sim.rig_bag.write_bag`
(the live simulator's messages, offline) and returns its manifest record.  :func:`generate`
runs the tasks on local processes or on a Dask ``distributed`` cluster, moves each finished bag
into place atomically, skips items already finished (resume) and writes the manifest.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import hashlib
import io
import json
import logging
import math
import os
import secrets
import shutil
import signal
import tempfile
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping

import numpy as np
import yaml

from . import __version__
from .bag_reader import BagError, BagReader
from .bag_writer import COMPRESSION
from .cases import table_path
from .errors import RotorSimError, SimulationError
from .labels import COLUMNS as LABEL_COLUMNS
from .labels import read_labels
from .output import write_text
from .yaml_file import read_yaml
from .params import PARAMETERS
from .probe import PROBE_SETTINGS
from .scenario import ScenarioError, parse, resolve_path
from .stop import StopRequest

log = logging.getLogger(__name__)

FORMAT = "rotor_sim-corpus/1"
#: Default MCAP chunk compression of corpus items: none, the fastest (scripts/bench_dataset.py:
#: on float64 probe data lz4 costs about 18 % of the synthesis speed for 11 % less disk, zstd
#: about 43 % for 42 % less).  A spec may choose lz4 or zstd.
DEFAULT_COMPRESSION = "none"
#: Uncompressed bytes per MCAP chunk of a corpus item.
CHUNK_SIZE = 4 << 20
MAX_SEED = 2**63
DISTRIBUTIONS = ("uniform", "loguniform", "integer", "choice")
MANIFEST_FIELDS = (
    "id",
    "bag",
    "template",
    "seed",
    "params",
    "duration_s",
    "labels",
    "message_counts",
    "sha256",
)
_SPEC_KEYS = {"name", "description", "seed", "compression", "namespace", "groups"}
_GROUP_KEYS = {"template", "name", "count", "draw"}
_PARTIAL = ".partial"


class DatasetError(RotorSimError):
    """A corpus spec, draw or output directory is invalid, or an item cannot be made."""


# -- spec --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Draw:
    """One drawn value: a scenario path and its distribution.

    Attributes
    ----------
    path : str
        Dotted path in the scenario mapping (``events.blade_loss.at``).
    kind : str
        ``constant`` or one of :data:`DISTRIBUTIONS`.
    args : tuple
        The constant, ``(lo, hi)``, or the choices.
    """

    path: str
    kind: str
    args: tuple

    def sample(self, rng: np.random.Generator) -> Any:
        """One value drawn with ``rng`` (a constant draws nothing)."""
        if self.kind == "constant":
            return self.args[0]
        if self.kind == "uniform":
            return float(rng.uniform(self.args[0], self.args[1]))
        if self.kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(self.args[0]), math.log(self.args[1]))))
        if self.kind == "integer":
            return int(rng.integers(self.args[0], self.args[1], endpoint=True))
        return self.args[int(rng.integers(len(self.args)))]


@dataclass(frozen=True)
class Group:
    """``count`` items of one template, each with the group's draws."""

    index: int
    name: str
    template: dict
    count: int
    draws: tuple[Draw, ...]


@dataclass(frozen=True)
class ItemTask:
    """Everything a worker needs to make item ``index`` (picklable; no files but the package).

    Attributes
    ----------
    index : int
    id : str
        ``<index, 4 digits>-<group name>``: the bag directory's name.
    template : str
        The group's name (the template scenario).
    seed : int
        The item's probe-noise seed.
    params : dict
        The drawn values by path.
    scenario : dict
        The scenario mapping with the draws substituted (validated).
    duration : float
        Simulated s.
    namespace : str
    compression : str
    """

    index: int
    id: str
    template: str
    seed: int
    params: dict
    scenario: dict
    duration: float
    namespace: str = "/"
    compression: str = DEFAULT_COMPRESSION


@dataclass(frozen=True)
class Spec:
    """A validated corpus spec."""

    path: Path | None
    raw: dict
    name: str
    seed: int
    compression: str
    namespace: str
    groups: tuple[Group, ...]
    _tasks: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def count(self) -> int:
        """Items in the corpus."""
        return sum(g.count for g in self.groups)

    def tasks(self, seed: int | None = None) -> list[ItemTask]:
        """Every item's task with ``seed`` (default: the spec's), validated.

        Raises
        ------
        DatasetError
            Naming the group and item of the first draw the scenario module refuses.
        """
        seed = self.seed if seed is None else check_seed(seed, "--seed")
        if seed not in self._tasks:  # (each draw's validation reads the Table: ~10 ms an item)
            out = []
            index = 0
            for g in self.groups:
                for _ in range(g.count):
                    out.append(_task(self, g, seed, index))
                    index += 1
            self._tasks[seed] = out
        return list(self._tasks[seed])


def check_seed(value: Any, where: str) -> int:
    """A corpus seed: a whole number in [0, 2**63).

    Raises
    ------
    DatasetError
        Naming ``where``.
    """
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < MAX_SEED:
        raise DatasetError(f"{where}: seed must be a whole number in [0, 2**63), got {value!r}")
    return value


def load_spec(path: str | Path) -> Spec:
    """Read and validate a corpus spec file (templates resolved, every draw checked).

    Raises
    ------
    DatasetError
        One line naming the file and the entry that is wrong.
    """
    p = Path(path)
    data = read_yaml(p, DatasetError)
    spec = parse_spec(data, p)
    spec.tasks()  # every draw of every item through the scenario checks
    return spec


def _check_mapping(raw: Any, allowed: set[str], not_mapping: str, fail) -> None:
    """Raise ``fail(...)`` unless ``raw`` is a mapping whose keys are all ``allowed``."""
    if not isinstance(raw, Mapping):
        raise fail(not_mapping)
    unknown = sorted(set(map(str, raw)) - allowed)
    if unknown:
        raise fail(f"unknown key(s) {unknown}; allowed: {sorted(allowed)}")


def parse_spec(data: Any, path: Path | None = None) -> Spec:
    """Validate a spec mapping; ``path`` names it in messages and anchors relative templates."""
    where = str(path) if path is not None else "spec"

    def fail(msg: str) -> DatasetError:
        return DatasetError(f"{where}: {msg}")

    _check_mapping(data, _SPEC_KEYS, "must be a YAML mapping with seed and groups", fail)
    try:
        json.dumps(data, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise fail(f"must hold only numbers, strings, lists and mappings ({exc})") from None
    if "seed" not in data:
        raise fail("missing 'seed' (a whole number in [0, 2**63))")
    seed = check_seed(data["seed"], where)
    compression = data.get("compression", DEFAULT_COMPRESSION)
    if compression not in COMPRESSION:
        raise fail(f"compression must be one of {', '.join(COMPRESSION)}, got {compression!r}")
    namespace = data.get("namespace", "/")
    if not isinstance(namespace, str):
        raise fail(f"namespace must be a string, got {namespace!r}")
    groups_raw = data.get("groups")
    if not isinstance(groups_raw, list) or not groups_raw:
        raise fail("groups must be a non-empty list of {template, count, draw}")
    base = path.parent if path is not None else Path.cwd()
    groups = tuple(_group(i, g, base, f"{where}: groups[{i}]") for i, g in enumerate(groups_raw))
    return Spec(
        path=path,
        raw=json.loads(json.dumps(data)),  # as the manifest will hold it
        name=str(data.get("name") or (path.stem if path is not None else "corpus")),
        seed=seed,
        compression=compression,
        namespace=namespace,
        groups=groups,
    )


def _group(index: int, raw: Any, base: Path, where: str) -> Group:
    def fail(msg: str) -> DatasetError:
        return DatasetError(f"{where}: {msg}")

    _check_mapping(raw, _GROUP_KEYS, "must be a mapping with template, count and draw", fail)
    if "template" not in raw:
        raise fail("missing 'template' (a scenario name, path or mapping)")
    name, template = _template(raw["template"], raw.get("name"), base, fail)
    count = raw.get("count")
    if isinstance(count, bool) or not isinstance(count, int) or count <= 0:
        raise fail(f"count must be a whole number > 0, got {count!r}")
    draw = raw.get("draw") or {}
    if not isinstance(draw, Mapping):
        raise fail("draw must be a mapping of scenario path: distribution")
    draws = tuple(_draw(str(p), d, template, fail) for p, d in draw.items())
    return Group(index, name, template, count, draws)


def _template(raw: Any, name: Any, base: Path, fail) -> tuple[str, dict]:
    if name is not None and (not isinstance(name, str) or not name.replace("_", "").isalnum()):
        raise fail(f"name must be letters, digits and _, got {name!r}")
    if isinstance(raw, Mapping):
        if name is None:
            raise fail("an inline template needs the group's 'name'")
        data = copy.deepcopy(dict(raw))
    elif isinstance(raw, str):
        text = raw
        if text.endswith((".yaml", ".yml")) or "/" in text:
            candidate = Path(text).expanduser()
            text = str(candidate if candidate.is_absolute() else base / candidate)
        try:
            p = resolve_path(text)
            data = yaml.safe_load(p.read_text(encoding="utf-8"))
        except ScenarioError as exc:
            raise fail(f"template: {exc}") from None
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
            raise fail(f"template {raw!r}: cannot read ({exc})") from None
        if not isinstance(data, Mapping):
            raise fail(f"template {raw!r} is not a scenario mapping")
        data = dict(data)
        name = name or str(data.get("name") or p.stem)
    else:
        raise fail(f"template must be a scenario name, a path or a mapping, got {raw!r}")
    data["name"] = str(data.get("name") or name)
    try:
        parse(copy.deepcopy(data), Path(f"template {name}"))
    except ScenarioError as exc:
        raise fail(str(exc)) from None
    return name, data


def _draw(path: str, raw: Any, template: dict, fail) -> Draw:
    _locate(copy.deepcopy(template), path, fail)  # it must name something a scenario has
    entry = f"draw {path}"
    if isinstance(raw, bool) or isinstance(raw, (int, float, str)):
        if isinstance(raw, float) and not math.isfinite(raw):
            raise fail(f"{entry}: a constant must be finite, got {raw!r}")
        return Draw(path, "constant", (raw,))
    if not isinstance(raw, Mapping) or len(raw) != 1 or next(iter(raw)) not in DISTRIBUTIONS:
        raise fail(
            f"{entry}: a distribution is a value or one of {{uniform: [lo, hi]}}, "
            "{loguniform: [lo, hi]}, {integer: [lo, hi]}, {choice: [a, b, ...]}; "
            f"got {raw!r}"
        )
    kind, args = next(iter(raw.items()))
    if not isinstance(args, list) or not args:
        raise fail(f"{entry}: {kind} takes a list, got {args!r}")
    if kind == "choice":
        for a in args:
            if isinstance(a, (list, dict)) or (isinstance(a, float) and not math.isfinite(a)):
                raise fail(f"{entry}: choices must be finite numbers or strings, got {a!r}")
        return Draw(path, kind, tuple(args))
    if len(args) != 2 or not all(
        isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in args
    ):
        raise fail(f"{entry}: {kind} takes [lo, hi], two finite numbers, got {args!r}")
    lo, hi = args
    if not lo < hi:
        raise fail(f"{entry}: {kind} needs lo < hi, got [{lo!r}, {hi!r}]")
    if kind == "loguniform" and lo <= 0:
        raise fail(f"{entry}: loguniform needs 0 < lo, got {lo!r}")
    if kind == "integer":
        if lo != int(lo) or hi != int(hi):
            raise fail(f"{entry}: integer takes whole numbers, got [{lo!r}, {hi!r}]")
        return Draw(path, kind, (int(lo), int(hi)))
    return Draw(path, kind, (float(lo), float(hi)))


def _locate(data: dict, path: str, fail) -> tuple[dict, str]:
    """The mapping a path's value lives in and its key (created for ``overrides``/``probe``)."""
    parts = path.split(".")
    head = parts[0]
    if parts == ["duration"]:
        return data, "duration"
    if head == "overrides" and len(parts) == 2:
        if parts[1] not in PARAMETERS:
            raise fail(f"draw {path}: unknown parameter {parts[1]!r}")
        data.setdefault("overrides", {})
        if data["overrides"] is None:
            data["overrides"] = {}
        return data["overrides"], parts[1]
    if head == "probe" and len(parts) == 2:
        if parts[1] not in PROBE_SETTINGS:
            raise fail(
                f"draw {path}: unknown probe setting {parts[1]!r}; allowed: "
                + ", ".join(PROBE_SETTINGS)
            )
        data.setdefault("probe", {})
        if data["probe"] is None:
            data["probe"] = {}
        return data["probe"], parts[1]
    if head == "events" and len(parts) in (3, 4):
        events = data.get("events") or []
        named = {
            str(e.get("name") or f"{e.get('kind')}_{i}"): e
            for i, e in enumerate(events)
            if isinstance(e, Mapping)
        }
        if parts[1] not in named:
            raise fail(
                f"draw {path}: the template has no event {parts[1]!r} (events: "
                f"{', '.join(named) or 'none'})"
            )
        event = named[parts[1]]
        if len(parts) == 4:
            if parts[2] != "set" or not isinstance(event.get("set"), Mapping):
                raise fail(f"draw {path}: only events.<name>.set.<parameter> has four parts")
            return event["set"], parts[3]
        if parts[2] in ("name", "kind", "set", "fault", "sensor"):
            raise fail(f"draw {path}: {parts[2]!r} is not a drawable value")
        return event, parts[2]
    raise fail(
        f"draw {path}: unknown path; use duration, overrides.<parameter>, probe.<setting>, "
        "events.<event>.<key> or events.<event>.set.<parameter>"
    )


def _item_seeds(seed: int, index: int) -> tuple[np.random.Generator, int]:
    """The draw generator and the probe-noise seed of item ``index`` (independent streams)."""
    draws, noise = np.random.SeedSequence(seed, spawn_key=(index,)).spawn(2)
    # 53 bits: probe.seed is a ROS double parameter, exact below 2**53
    return np.random.default_rng(draws), int(noise.generate_state(1, np.uint64)[0] >> 11)


def _task(spec: Spec, group: Group, seed: int, index: int) -> ItemTask:
    rng, item_seed = _item_seeds(seed, index)
    data = copy.deepcopy(group.template)
    params = {}
    where = f"{spec.path or 'spec'}: groups[{group.index}] ({group.name}) item {index}"

    def fail(msg: str) -> DatasetError:
        return DatasetError(f"{where}: {msg}")

    for d in group.draws:
        value = d.sample(rng)
        params[d.path] = value
        target, key = _locate(data, d.path, fail)
        target[key] = value
    if "probe.seed" not in params:
        data.setdefault("probe", {})
        data["probe"] = dict(data["probe"] or {}, seed=item_seed)
    try:
        sc = parse(copy.deepcopy(data), Path(group.name))
    except ScenarioError as exc:
        raise fail(f"the drawn scenario {params}: {exc}") from None
    return ItemTask(
        index=index,
        id=f"{index:04d}-{group.name}",
        template=group.name,
        seed=int(data["probe"]["seed"]),
        params=params,
        scenario=data,
        duration=sc.duration,
        namespace=spec.namespace,
        compression=spec.compression,
    )


# -- one item (the task a worker runs) -------------------------------------------------------
@dataclass
class ItemResult:
    """What :func:`make_item` returns: the manifest record and, when asked, the bag's files."""

    record: dict
    files: dict[str, bytes] | None = None
    wall_s: float = 0.0
    version: str = __version__  # of the rotor_sim that made it (a worker's may differ)


def make_item(
    task: ItemTask,
    workdir: str | None = None,
    shared: tuple[str, str, str] | None = None,
    stop: StopRequest | None = None,
) -> ItemResult:
    """Write item ``task``'s bag and describe it; the unit of work of local and Dask workers.

    Parameters
    ----------
    task : ItemTask
    workdir : str, optional
        A directory on this machine to write the bag ``<workdir>/<task.id>`` into (local
        workers); None: write it into a private temporary directory and return its files'
        bytes (remote workers, which may not share the client's disk).
    shared : (directory, token file name, token text), optional
        The client's staging directory, for a worker without ``workdir``: when this worker sees
        the token file there with that text (the same machine, or a shared file system), it
        writes the bag straight into the directory and returns no bytes.
    stop : StopRequest, optional
        Checked between batches of blocks (in-process items): a stop request finishes the
        half-made bag's file and raises :class:`~rotor_sim.errors.Interrupted`.

    Raises
    ------
    DatasetError
        The journal reached the bearing wall (the drawn values are too severe).
    rotor_sim.errors.Interrupted
        ``stop`` was requested (the bag is incomplete: the caller discards it).
    """
    from .rig_bag import write_bag
    from .simulator_config import SimulatorConfig, scenario_values

    start = time.perf_counter()
    if workdir is None and shared is not None and _sees(shared):
        workdir = shared[0]
    sc = parse(copy.deepcopy(task.scenario), Path(task.template))
    cfg = SimulatorConfig.from_flat(sc.case, sc.bearing, scenario_values(sc), None, sc)
    tmp = None if workdir is not None else tempfile.mkdtemp(prefix="rotor_sim-item-")
    bag = Path(workdir if workdir is not None else tmp) / task.id
    if tmp is None and bag.exists():  # left by an attempt of this item on a worker that died
        shutil.rmtree(bag)
    try:
        try:
            _, counts = write_bag(
                cfg,
                bag,
                task.namespace,
                compression=task.compression,
                chunk_size=CHUNK_SIZE,
                strict=True,
                progress=None if stop is None else lambda _frac: _check_stop(stop),
            )
        except SimulationError as exc:
            raise DatasetError(f"item {task.id} {task.params}: {exc}") from None
        record = describe(task, bag, counts)
        files = None
        if tmp is not None:
            files = {p.name: p.read_bytes() for p in sorted(bag.iterdir())}
        return ItemResult(record, files, time.perf_counter() - start)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _sees(shared: tuple[str, str, str]) -> bool:
    try:
        return (Path(shared[0]) / shared[1]).read_text(encoding="utf-8") == shared[2]
    except (OSError, UnicodeDecodeError):
        return False


def describe(task: ItemTask, bag: Path, counts: Mapping[str, int] | None = None) -> dict:
    """The manifest record of ``task``'s finished bag ``bag`` (labels, counts, checksums).

    Parameters
    ----------
    task : ItemTask
    bag : Path
    counts : mapping, optional
        Messages per topic as the writer counted them; None: check the bag's integrity and
        count what its files hold (an item found on disk by a resumed run).

    Raises
    ------
    rotor_sim.bag_reader.BagError
        If the bag is not intact.
    """
    if counts is None:
        integrity = BagReader(bag).check()
        if not integrity.ok:
            raise BagError(f"{bag}: " + "; ".join(integrity.all_problems()[:3]))
        tally: dict[str, int] = {}
        for f in integrity.files:
            for topic, n in f.topics.items():
                tally[topic] = tally.get(topic, 0) + n
        counts = tally
    counts = {t: n for t, n in counts.items() if n}  # a topic without messages is not listed
    labels = [
        dict(zip(LABEL_COLUMNS, (i.start, i.end, i.label, i.source, i.name)))
        for i in read_labels(bag)
    ]
    return {
        "id": task.id,
        "bag": f"items/{task.id}",
        "template": task.template,
        "seed": task.seed,
        "params": dict(task.params),
        "duration_s": task.duration,
        "labels": labels,
        "message_counts": dict(sorted(counts.items())),
        "sha256": {f.name: _sha256(f) for f in sorted(bag.glob("*.mcap"))},
    }


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


# -- executors ----------------------------------------------------------------------------------
#: How often (s) a run that waits for its workers looks for a stop request.
STOP_POLL = 0.05


def _check_stop(stop: StopRequest | None) -> None:
    if stop is not None:
        stop.check()


def _run_inline(
    tasks: list[ItemTask], workdir: Path, stop: StopRequest | None = None
) -> Iterator[tuple[ItemTask, ItemResult]]:
    for t in tasks:
        _check_stop(stop)
        yield t, make_item(t, str(workdir), stop=stop)


def _run_processes(
    tasks: list[ItemTask], workdir: Path, jobs: int, stop: StopRequest | None = None
) -> Iterator[tuple[ItemTask, ItemResult]]:
    # concurrent.futures, not multiprocessing.Pool: a worker killed while it held the task
    # queue's lock (a control-group SIGTERM) left Pool.terminate waiting for that lock for ever;
    # the executor notices a dead worker, ends the others and reports the pool broken
    pool = ProcessPoolExecutor(jobs, initializer=_worker_signals)
    try:
        pending = {pool.submit(make_item, t, str(workdir)): t for t in tasks}
        while pending:
            # a bounded wait, so that a stop request is seen while items run
            done, _ = wait(pending, timeout=STOP_POLL, return_when=FIRST_COMPLETED)
            _check_stop(stop)
            for fut in done:
                t = pending.pop(fut)
                try:
                    res = fut.result()
                except BrokenProcessPool:
                    raise DatasetError(
                        "a worker process died (killed, or out of memory); the items finished "
                        "so far stay: run the same command again to finish the corpus"
                    ) from None
                yield t, res
    finally:
        # an error or a stop: end the items still running, now (their half-made bags are
        # removed with the staging directory)
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.kill()
        pool.shutdown(wait=True, cancel_futures=True)


def _worker_signals() -> None:
    # Ctrl-C reaches the whole process group: the parent stops the workers itself.  SIGTERM
    # keeps its default action: a forked worker inherits the parent's stop handler, which
    # only records, and a service manager's SIGTERM to every process must end it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _connect(address: str):
    """A Dask ``distributed`` client of the scheduler at ``address``.

    Raises
    ------
    DatasetError
        Without dask distributed, or when the scheduler does not answer within 30 s.
    """
    try:
        from distributed import Client
    except ImportError:
        raise DatasetError(
            "--scheduler needs dask distributed: pip install -r scripts/requirements-core.txt "
            "(scripts/setup.sh does)"
        ) from None
    try:
        return Client(address, timeout=30, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise DatasetError(f"--scheduler {address}: cannot connect ({exc})") from None


def _run_dask(
    tasks: list[ItemTask], client, workdir: Path | None, stop: StopRequest | None = None
) -> Iterator[tuple[ItemTask, ItemResult]]:
    from distributed import as_completed

    workers = len(client.scheduler_info().get("workers") or ())
    if not workers:
        log.warning("the scheduler has no workers yet; the items wait for one")
    # workers that see this token share our disk and write into workdir directly; the others
    # send their bags' bytes (either way the same bytes arrive)
    shared = None
    if workdir is not None:
        token = f".token-{secrets.token_hex(8)}"
        text = secrets.token_hex(16)
        (workdir / token).write_text(text, encoding="utf-8")
        shared = (str(workdir.resolve()), token, text)
    run = secrets.token_hex(6)  # keys of this run only: never another run's result
    futures = {
        client.submit(
            make_items, group, shared, key=f"rotor_sim-items-{group[0].id}-{len(group)}-{run}"
        ): group
        for group in task_groups(tasks, max(workers, 1))
    }
    try:
        for fut in _completed(as_completed(list(futures), loop=client.loop), stop):
            group = futures[fut]
            try:
                results = fut.result()
            except ModuleNotFoundError as exc:
                raise DatasetError(
                    f"a Dask worker cannot import {exc.name!r}: install rotor_sim on every "
                    "worker machine (scripts/setup.sh) and start 'dask worker' inside "
                    "'source scripts/env.sh'"
                ) from None
            fut.release()
            yield from zip(group, results)
    finally:
        for fut in futures:
            fut.cancel()


#: Simulated seconds of items one Dask task makes, at most (a task costs the client, the
#: scheduler and the workers a few ms whatever its size: at corpus speed an item is a quarter
#: of a second of work, so one task per item spent ~5 % of the machine on the tasks).
TASK_SIM_SECONDS = 180.0


def task_groups(tasks: list[ItemTask], workers: int) -> list[list[ItemTask]]:
    """``tasks`` in consecutive groups, one Dask task each: up to :data:`TASK_SIM_SECONDS` of
    simulated time per group, and at least four groups per worker while there are items
    enough, so that the workers finish together (the same corpus whatever the grouping)."""
    if not tasks:
        return []
    mean = sum(t.duration for t in tasks) / len(tasks)
    size = max(1, min(int(TASK_SIM_SECONDS // max(mean, 1e-9)), len(tasks) // (4 * workers)))
    return [tasks[i : i + size] for i in range(0, len(tasks), size)]


def make_items(tasks: list[ItemTask], shared: tuple[str, str, str] | None) -> list[ItemResult]:
    """:func:`make_item` of each of ``tasks``, on a Dask worker (one task, many items)."""
    return [make_item(t, None, shared) for t in tasks]


def _completed(ac, stop: StopRequest | None) -> Iterator:
    """The futures of ``ac`` (a ``distributed.as_completed``) as they finish; with ``stop``,
    looked for every :data:`STOP_POLL` s, so that a stop request is seen while items run."""
    if stop is None:
        yield from ac
        return
    while True:
        _check_stop(stop)
        if ac.has_ready():
            yield next(ac)
        elif ac.is_empty():
            return
        else:
            time.sleep(STOP_POLL)


# -- the corpus ---------------------------------------------------------------------------------
@dataclass
class Corpus:
    """What :func:`generate` did.

    Attributes
    ----------
    out : Path
    items : list of dict
        Manifest records by index.
    made, skipped : int
        Items written by this run, and found finished from an earlier one.
    simulated_s : float
        Simulated time of the items this run wrote, s.
    wall_s : float
    """

    out: Path
    items: list[dict] = field(default_factory=list)
    made: int = 0
    skipped: int = 0
    simulated_s: float = 0.0
    wall_s: float = 0.0


def generate(
    spec: Spec,
    out: str | Path,
    seed: int | None = None,
    jobs: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int, float, float, float], None] | None = None,
    share_disk: bool = True,
    stop: StopRequest | None = None,
) -> Corpus:
    """Make every item of ``spec`` under ``out`` and write the manifest.

    Items already finished in ``out`` (same spec and seed) are kept as they are; half-written
    ones (left in ``out/.partial`` by an interrupted run) are made again.

    Parameters
    ----------
    spec : Spec
    out : path
        The corpus directory; new, empty, or an unfinished corpus of the same spec and seed.
    seed : int, optional
        Instead of the spec's seed.
    jobs : int
        Local worker processes (1: in this process).
    scheduler : str, optional
        A Dask ``distributed`` scheduler address (``tcp://HOST:PORT``); the items run on its
        workers instead.
    progress : callable, optional
        ``progress(done, total, simulated_done_s, simulated_total_s, fraction_of_this_run)``.
    share_disk : bool
        With ``scheduler``: let workers that see ``out`` (this machine, a shared file system)
        write their bags into it directly; False: every worker sends its bags' bytes.
    stop : StopRequest, optional
        The process's stop signals (:mod:`rotor_sim.stop`), looked at while items run: a stop
        request ends the run as an error does (finished items stay, the manifest lists them
        and says ``complete: false``, half-made bags are removed).

    Raises
    ------
    DatasetError
        Bad output directory, a different corpus there, or an item that cannot be made (the
        manifest then says ``complete: false``).
    rotor_sim.errors.Interrupted
        ``stop`` was requested.
    """
    start = time.perf_counter()
    tasks = spec.tasks(seed)
    seed = spec.seed if seed is None else seed
    out = Path(out)
    _check_out(out, spec, seed)
    client = _connect(scheduler) if scheduler else None  # before anything is written
    try:
        return _generate(spec, tasks, seed, out, jobs, client, progress, start, share_disk, stop)
    finally:
        if client is not None:
            client.close()


#: Rewrite the manifest at most this often while items arrive (s), and once at the end.  Each
#: rewrite holds every record so far (a corpus of hundreds rewrote a growing file per item,
#: the client's largest cost); an item installed after the last rewrite is still found by a
#: resumed run, which describes it again from its bytes instead of making it again.
MANIFEST_INTERVAL = 2.0


def _generate(spec, tasks, seed, out, jobs, client, progress, start, share_disk, stop) -> Corpus:
    previous = _prepare(out, spec, seed)
    items_dir = out / "items"
    partial = out / _PARTIAL
    records: dict[int, dict] = {}
    todo = []
    for t in tasks:
        bag = items_dir / t.id
        if bag.is_dir():
            old = previous.get(t.id)
            if old is not None and _same_item(old, t, bag):
                records[t.index] = old  # finished by an earlier run: its bytes are as listed
                continue
            try:
                records[t.index] = describe(t, bag)
                continue
            except RotorSimError as exc:
                log.warning("%s is not intact (%s); making it again", bag, exc)
                shutil.rmtree(bag)
        todo.append(t)
    result = Corpus(out, skipped=len(records))
    total_s = sum(t.duration for t in tasks)
    todo_s = sum(t.duration for t in todo)
    done_s = total_s - todo_s
    _write_manifest(out, spec, seed, tasks, records)
    if progress is not None:
        progress(len(records), len(tasks), done_s, total_s, 0.0 if todo else 1.0)
    if todo:
        partial.mkdir(exist_ok=True)
        if client is not None:
            runs = _run_dask(todo, client, partial if share_disk else None, stop)
        elif jobs > 1:
            runs = _run_processes(todo, partial, jobs, stop)
        else:
            runs = _run_inline(todo, partial, stop)
        made_s = 0.0
        written = time.monotonic()
        try:
            with contextlib.closing(runs):  # stops the workers' pending items on any error
                for t, res in runs:
                    if res.version != __version__:
                        raise DatasetError(
                            f"item {t.id} was made by rotor_sim {res.version} on a worker; this "
                            f"client is {__version__}: install the same version on every worker"
                        )
                    _install(partial, items_dir, t, res)
                    records[t.index] = res.record
                    made_s += t.duration
                    result.made += 1
                    if time.monotonic() - written >= MANIFEST_INTERVAL:
                        _write_manifest(out, spec, seed, tasks, records)
                        written = time.monotonic()
                    if progress is not None:
                        progress(
                            len(records), len(tasks), done_s + made_s, total_s, made_s / todo_s
                        )
        finally:
            try:  # every installed item listed, however the loop ended
                _write_manifest(out, spec, seed, tasks, records)
            finally:
                shutil.rmtree(partial, ignore_errors=True)
        result.simulated_s = made_s
    result.items = [records[i] for i in sorted(records)]
    result.wall_s = time.perf_counter() - start
    return result


def _same_item(record: dict, task: ItemTask, bag: Path) -> bool:
    """True when ``record`` (from the manifest) is ``task``'s and ``bag`` holds its bytes."""
    if record.get("params") != task.params or record.get("seed") != task.seed:
        return False
    files = sorted(p.name for p in bag.glob("*.mcap"))
    sha = record.get("sha256") or {}
    if files != sorted(sha) or not (bag / "metadata.yaml").is_file():
        return False
    return all(_sha256(bag / name) == sha[name] for name in files)


def _prepare(out: Path, spec: Spec, seed: int) -> dict[str, dict]:
    """Check and create ``out``; the records of its existing manifest by id."""
    previous = _check_out(out, spec, seed)
    try:
        (out / "items").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DatasetError(f"--out {out}: cannot create ({exc.strerror})") from None
    # a run interrupted mid-item leaves its half-written bag here: it is made again
    shutil.rmtree(out / _PARTIAL, ignore_errors=True)
    return previous


def _check_out(out: Path, spec: Spec, seed: int) -> dict[str, dict]:
    """Refuse an ``--out`` that is not a directory, or holds something else (writes nothing).

    Returns the records of the manifest already there, by id (none: empty).
    """
    manifest = out / "manifest.json"
    if out.exists() and not out.is_dir():
        raise DatasetError(f"--out {out} exists and is not a directory")
    if manifest.is_file():
        try:
            old = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise DatasetError(f"{manifest}: cannot read ({exc}); choose another --out") from None
        if not isinstance(old, dict) or (old.get("format"), old.get("spec"), old.get("seed")) != (
            FORMAT,
            spec.raw,
            seed,
        ):
            raise DatasetError(
                f"--out {out} holds a corpus of another spec or seed; choose another directory "
                "(nothing overwritten)"
            )
        if old.get("rotor_sim") != __version__:
            made_by = old.get("rotor_sim") or "an earlier version (none recorded)"
            raise DatasetError(
                f"--out {out} holds a corpus begun by rotor_sim {made_by}; this is "
                f"{__version__}, whose items would differ (nothing overwritten): finish it with "
                "that version, or make the corpus again in another directory"
            )
        items = old.get("items")
        return (
            {i["id"]: i for i in items if isinstance(i, dict) and "id" in i}
            if isinstance(items, list)
            else {}
        )
    elif out.is_dir() and any(out.iterdir()):
        raise DatasetError(
            f"--out {out} exists, is not empty and holds no corpus; choose another directory"
        )
    return {}


def _install(partial: Path, items_dir: Path, task: ItemTask, res: ItemResult) -> None:
    """Put a finished bag at ``items/<id>`` with one rename (so it is there whole, or not)."""
    if res.files is not None:  # bytes from a remote worker: write them under the final name
        staging = partial / task.id
        staging.mkdir(parents=True, exist_ok=True)
        for name, data in res.files.items():
            with open(staging / name, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
        got = {
            n: hashlib.sha256(d).hexdigest()
            for n, d in res.files.items()
            if n in res.record["sha256"]
        }
        if got != res.record["sha256"]:
            raise DatasetError(f"item {task.id}: the bytes received differ from the worker's")
    os.rename(partial / task.id, items_dir / task.id)


def manifest(spec: Spec, seed: int, tasks: list[ItemTask], records: Mapping[int, dict]) -> dict:
    """The ``manifest.json`` document (:data:`FORMAT`) of the records made so far."""
    return {
        "format": FORMAT,
        "rotor_sim": __version__,  # items of two versions differ in their last bits
        "spec": spec.raw,
        "seed": seed,
        "complete": all(t.index in records for t in tasks),
        "items": [records[i] for i in sorted(records)],
    }


def manifest_csv(items: list[dict]) -> str:
    """``manifest.csv``: one row per item, the nested fields as compact JSON strings."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(MANIFEST_FIELDS)
    for it in items:
        w.writerow(
            [
                json.dumps(it[k], separators=(",", ":"), allow_nan=False)
                if isinstance(it[k], (dict, list))
                else (repr(it[k]) if isinstance(it[k], float) else it[k])
                for k in MANIFEST_FIELDS
            ]
        )
    return buf.getvalue()


def _write_manifest(out: Path, spec, seed, tasks, records) -> None:
    doc = manifest(spec, seed, tasks, records)
    write_text(out / "manifest.csv", manifest_csv(doc["items"]))
    write_text(out / "manifest.json", json.dumps(doc, indent=1, allow_nan=False) + "\n")


def dataset_dir() -> Path:
    """The shipped corpus specs' directory (``config/datasets`` beside the Table)."""
    return table_path().parent / "datasets"


def resolve_spec(name_or_path: str) -> Path:
    """A shipped spec's name (``baseline``) or a path to a spec file.

    Raises
    ------
    DatasetError
        If neither exists.
    """
    p = Path(name_or_path).expanduser()
    if p.is_file():
        return p
    candidate = dataset_dir() / f"{name_or_path}.yaml"
    if "/" not in name_or_path and candidate.is_file():
        return candidate
    shipped = (
        sorted(q.stem for q in dataset_dir().glob("*.yaml")) if dataset_dir().is_dir() else []
    )
    raise DatasetError(
        f"spec {name_or_path}: no such file and not a shipped one ({', '.join(shipped) or 'none'})"
    )
