#!/usr/bin/env python3
"""Benchmark: corpus bag synthesis per core, and Dask scaling from one worker to two.

1. Synthesis, one core: ``rig_bag.write_bag`` of the default stream (case 4, pi-film bearing,
   dt 1e-4 s, both probe planes at 10 kHz, 20 blocks/s, truth) for 60 simulated s, with each
   chunk compression, and the ``fouling`` scenario (a drift: parameters re-packed every 50 ms);
   beside it the same stream without a bag (RigStream + messages) and the bare model (RK4 in
   blocks), which show where the time goes.  Median CPU time of --repeats runs, as x real time
   per core.
2. One corpus item as a worker makes it (``dataset.make_item``: the bag, then its labels read
   back, message counts and SHA-256), x real time.
3. A corpus of --items healthy items of --item-seconds each (default 48 x 45 s: 36 simulated
   minutes, items of the baseline corpus's mean length; the last item's tail, when one worker
   already idles, is then a few per cent of the run as in a real corpus of hundreds, not a
   sixth of it) on a Dask ``LocalCluster`` of one worker and of two (processes, one thread
   each), in --rounds paired rounds: wall times and the median speed-up.  The machine's other
   load is printed; on a shared machine the speed-up is bounded by the cores actually free.

    python scripts/bench_dataset.py [--repeats 5] [--items 48] [--item-seconds 45] [--rounds 3]
                                    [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from rotor_sim import dataset
from rotor_sim.rig_bag import BATCH_BLOCKS, WIRE_ALIGN, wire_form, wire_rows, write_bag
from rotor_sim.rig_topics import batch_columns, block_columns, block_messages, like_runs
from rotor_sim.scenario import load, parse
from rotor_sim.simulator_config import SimulatorConfig, scenario_values

TARGET_PER_CORE = 300.0
TARGET_SCALING = 1.8
DEFAULT_STREAM = {"name": "healthy", "case": 4, "bearing": "cavitated", "duration": 60.0}


def config(sc) -> SimulatorConfig:
    return SimulatorConfig.from_flat(sc.case, sc.bearing, scenario_values(sc), None, sc)


def median_time(fn, repeats: int) -> float:
    """Median CPU time of this process over ``repeats`` calls, s (one core; other load on a
    shared machine changes it less than wall time)."""
    cleanup = fn()  # warm: numba's compiled code loaded, caches filled
    if callable(cleanup):
        cleanup()
    times = []
    for _ in range(repeats):
        t = time.process_time()
        cleanup = fn()
        times.append(time.process_time() - t)
        if callable(cleanup):  # deleting the output is not part of making it
            cleanup()
    return statistics.median(times)


def stream_only(cfg: SimulatorConfig, messages: bool) -> None:
    """The stream (and its messages) as write_bag makes them, in batches, without the bag."""
    s = cfg.make_stream()
    end = int(round(cfg.duration * 1e9))
    while s.time_ns < end:
        cols, blocks = s.next_batch(BATCH_BLOCKS, end)
        if cols is None and not blocks:
            break
        if messages and cols is not None:  # as rig_bag makes them: the columns' rows
            for _, columns, _ in batch_columns(s, cols, align=WIRE_ALIGN):
                for c in columns:
                    wire_rows(c)
        if messages:  # then runs of like blocks as rows, others one by one
            for run in like_runs(blocks):
                made = block_columns(s, run, align=WIRE_ALIGN) if len(run) > 1 else None
                if made is not None:
                    for c in made[1]:
                        wire_rows(c)
                    continue
                for b in run:
                    for _, data in block_messages(s, b, align=WIRE_ALIGN):
                        wire_form(data)


def bag_once(cfg: SimulatorConfig, compression: str):
    """Write the bag; returns the function that deletes it."""
    d = tempfile.mkdtemp(prefix="bench_dataset-")
    try:
        write_bag(cfg, Path(d) / "bag", compression=compression, chunk_size=dataset.CHUNK_SIZE)
    except BaseException:
        shutil.rmtree(d)
        raise
    return lambda: shutil.rmtree(d)


def synthesis(repeats: int) -> dict:
    out = {}
    for name, sc in (("default", parse(dict(DEFAULT_STREAM))), ("fouling", load("fouling"))):
        cfg = config(sc)
        rows = {
            "model only (RK4 blocks)": lambda: rk4_only(cfg),
            "stream + messages, no bag": lambda: stream_only(cfg, True),
        }
        for comp in ("none", "lz4", "zstd"):
            rows[f"bag, {comp}"] = lambda comp=comp: bag_once(cfg, comp)
        out[name] = {k: sc.duration / median_time(f, repeats) for k, f in rows.items()}
    return out


def rk4_only(cfg: SimulatorConfig) -> None:
    s = cfg.make_stream()
    sim = s.sim
    n = cfg.block_samples * cfg.stride
    for _ in range(int(round(cfg.duration / (n * cfg.run.dt)))):
        sim.advance(n, stride=cfg.stride)


def item_speed(repeats: int) -> float:
    spec = dataset.parse_spec(
        {"seed": 1, "groups": [{"name": "healthy", "count": 1, "template": DEFAULT_STREAM}]}
    )
    (task,) = spec.tasks()

    def once():
        d = tempfile.mkdtemp(prefix="bench_dataset-")
        try:
            dataset.make_item(task, d)
        except BaseException:
            shutil.rmtree(d)
            raise
        return lambda: shutil.rmtree(d)

    return task.duration / median_time(once, repeats)


def _corpus_spec(seed: int, items: int, seconds: float, name: str = "healthy") -> dataset.Spec:
    return dataset.parse_spec(
        {
            "seed": seed,
            "groups": [
                {
                    "name": name,
                    "count": items,
                    "template": dict(DEFAULT_STREAM, duration=seconds),
                    "draw": {"overrides.speed": {"uniform": [25.0, 40.0]}},
                }
            ],
        }
    )


def corpus_wall(workers: int, spec: dataset.Spec) -> tuple[float, float, float]:
    """``(wall s, load average before, the client's CPU s)`` of ``spec`` on a fresh
    ``LocalCluster`` of ``workers`` processes (one thread each), started and warmed first."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        d = tempfile.mkdtemp(prefix="bench_dataset-")
        try:  # warm the workers (imports, compiled code) on a throw-away corpus
            warm = _corpus_spec(3, workers, 1.0, "w")
            dataset.generate(warm, Path(d) / "warm", scheduler=cluster.scheduler_address)
            load = os.getloadavg()[0]
            t, c = time.perf_counter(), time.process_time()
            dataset.generate(spec, Path(d) / "c", scheduler=cluster.scheduler_address)
            return time.perf_counter() - t, load, time.process_time() - c
        finally:
            shutil.rmtree(d)


def scaling(items: int, seconds: float, rounds: int) -> dict:
    """One worker against two, in ``rounds`` paired rounds (1 then 2 workers, the same corpus).

    The machine's speed drifts by tens of per cent over minutes; a round's two runs are
    seconds apart, so each round's ratio compares like with like, and the median of the
    rounds' ratios is the figure.
    """
    spec = _corpus_spec(2, items, seconds)
    rows = []
    for _ in range(rounds):
        row = {}
        for workers in (1, 2):
            wall, load, client = corpus_wall(workers, spec)
            row[workers] = {"wall_s": wall, "load_average_before": load, "client_cpu_s": client}
        row["speedup"] = row[1]["wall_s"] / row[2]["wall_s"]
        rows.append(row)
    return {
        "items": items,
        "item_seconds": seconds,
        "rounds": rows,
        "speedup": statistics.median(r["speedup"] for r in rows),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--items", type=int, default=48)
    ap.add_argument("--item-seconds", type=float, default=45.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", help="write the figures here too")
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    res = {"synthesis_x_real_time": synthesis(args.repeats)}
    for name, rows in res["synthesis_x_real_time"].items():
        print(f"\n{name} stream, 60 simulated s, one core (median of {args.repeats}):")
        for k, v in rows.items():
            print(f"  {k:28s} {v:7.0f}x real time")
    res["item_x_real_time"] = item_speed(args.repeats)
    item = res["item_x_real_time"]
    print(f"\none corpus item (bag + labels + counts + sha256): {item:.0f}x real time")
    sc = res["scaling"] = scaling(args.items, args.item_seconds, args.rounds)
    print(
        f"\nDask LocalCluster, {args.items} items x {args.item_seconds:g} s, {args.rounds} paired "
        "rounds (1 worker, then 2):"
    )
    for k, row in enumerate(sc["rounds"], 1):
        cells = "; ".join(
            f"{w} worker(s) {row[w]['wall_s']:5.2f} s = "
            f"{args.items * args.item_seconds / row[w]['wall_s']:4.0f}x (load "
            f"{row[w]['load_average_before']:.2f}, client "
            f"{1000 * row[w]['client_cpu_s'] / args.items:.0f} ms/item)"
            for w in (1, 2)
        )
        print(f"  round {k}: {cells}; speed-up {row['speedup']:.2f}")
    print(f"  speed-up 2 vs 1, median of rounds: {sc['speedup']:.2f} (target {TARGET_SCALING:g})")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    best = res["synthesis_x_real_time"]["default"]["bag, none"]
    verdict = {True: "met", False: "NOT met"}
    print(
        f"\nper-core synthesis target {TARGET_PER_CORE:.0f}x: {verdict[best >= TARGET_PER_CORE]} "
        f"({best:.0f}x); scaling target {TARGET_SCALING}: "
        f"{verdict[sc['speedup'] >= TARGET_SCALING]} ({sc['speedup']:.2f})"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
