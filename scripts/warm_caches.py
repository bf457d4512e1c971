#!/usr/bin/env python3
"""Compile rotor_sim's numba kernels into their on-disk caches (``scripts/setup.sh`` runs it).

numba compiles a kernel on its first call, for the argument types of that call, and keeps
the machine code beside the sources.  Without this step the first run after an install
compiles inside the live nodes: a cold analyzer spent its first seconds compiling while a
``time_scale 4`` simulator streamed at it.  Here every path runs once on a few simulated
seconds, with the types the nodes and commands pass:

* the model, the probe pass, sensor faults, the truth and the offline bag (a scenario with
  machine and probe faults, and a speed ramp);
* the analyzer on probe blocks decoded from their message bytes without a copy (read-only
  arrays, as the live node receives them), through reports, spectra and detectors;
* the bag reader and the labels of the bag.

A warm cache makes this take a few seconds (numba loads instead of compiling).

    python scripts/warm_caches.py
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

from rotor_sim.analysis import PlaneAnalyzer
from rotor_sim.analyzer_config import AnalyzerConfig
from rotor_sim.bag_reader import BagReader
from rotor_sim.labels import read_labels
from rotor_sim.msgdecode import MessageDecoder
from rotor_sim.rig_bag import write_bag
from rotor_sim.scenario import load
from rotor_sim.simulator_config import SimulatorConfig, scenario_values

#: Shipped scenarios whose paths between them reach every kernel: faults of the machine and
#: of the probes, and a speed ramp (its own kernel arguments).
SCENARIOS = ("probe_faults", "crack", "runup_case2")


def warm(out: Path) -> int:
    """Run every path once; returns the probe blocks analysed."""
    analysed = 0
    for name in SCENARIOS:
        sc = load(name)
        sc = dataclasses.replace(sc, duration=min(sc.duration, 3.0))
        cfg = SimulatorConfig.from_flat(sc.case, sc.bearing, scenario_values(sc), None, sc)
        bag, _ = write_bag(cfg, out / name, compression="none")
        read_labels(bag)
        planes = ["disc", "journal"]
        an_cfg = AnalyzerConfig.from_flat({"case": sc.case}, planes).analysis
        analyzers = {p: PlaneAnalyzer(p, an_cfg) for p in planes}
        decoder = MessageDecoder()
        for m in BagReader(bag).messages():
            plane = m.topic.rsplit("/", 1)[-1]
            if m.topic.endswith(("/probes/disc", "/probes/journal")):
                for _ in analyzers[plane].push(decoder.probe_block(m.data, copy=False)):
                    pass
                analysed += 1
    return analysed


def main() -> int:
    t = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="rotor_sim-warm-") as d:
        n = warm(Path(d))
    took = time.monotonic() - t
    print(f"rotor_sim: compiled kernels cached ({n} blocks analysed, {took:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
