#!/usr/bin/env python3
"""Benchmark: RK4 steps per second of one rotor on one core.

Target (issue 2): >= 3 million steps/s (the same loop in C, gcc -O3, runs
about 3.5 million here).  Usage, inside the environment (source scripts/env.sh):

    python scripts/bench_rk4.py [--steps N]
"""

import argparse
import time

from rotor_sim.cases import resolve_run
from rotor_sim.simulation import RotorSimulation

TARGET = 3.0e6


def measure(case: int, bearing: str, steps: int, stride: int) -> float:
    cfg = resolve_run(case, bearing, {})
    sim = RotorSimulation(cfg.params, cfg.bearing, cfg.dt)
    sim.advance(10, stride)  # compile / load the cache outside the timing
    sim.reset()
    t0 = time.perf_counter()
    s = sim.advance(steps, stride)
    elapsed = time.perf_counter() - t0
    if s.error is not None:
        raise SystemExit(f"benchmark run stopped early: {s.error}")
    return steps / elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10_000_000)
    args = ap.parse_args()
    ok = True
    for case, bearing in ((2, "uncavitated"), (4, "cavitated")):
        for stride in (1, 5):
            rate = max(measure(case, bearing, args.steps, stride) for _ in range(3))
            ok &= rate >= TARGET
            print(
                f"case {case} {bearing:11s} output every {stride} step(s): {rate / 1e6:5.2f} M "
                f"steps/s (target {TARGET / 1e6:.1f}) {'ok' if rate >= TARGET else 'BELOW TARGET'}"
            )
    raise SystemExit(0 if ok else 1)


if __name__ == "__main__":
    main()
