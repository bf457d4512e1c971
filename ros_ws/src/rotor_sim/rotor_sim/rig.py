"""``ros2 run rotor_sim rig``: the whole rig -- simulator, analyzer and recorder -- from one's shell.

Starts the three executables installed beside this one as child processes
(ROS 2 launch is not on the package registries; ``launch/rig.launch.py`` does
the same on a ROS 2 installation), prints where the bag goes, passes SIGINT
and SIGTERM on, and waits until all three have finished their work.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ros2 run rotor_sim rig", description=__doc__.splitlines()[0])
    ap.add_argument("--case", type=int, default=2, help="Table 1 case (default 2)")
    ap.add_argument("--bearing", default="uncavitated", help="uncavitated (default) or cavitated")
    ap.add_argument("--out", help="bag directory (default ./rotor_sim_<date>_<time>)")
    ap.add_argument("--no-record", action="store_true", help="run simulator and analyzer only")
    ap.add_argument("sim_args", nargs=argparse.REMAINDER, help="after --: more simulator --ros-args, e.g. -p time_scale:=0.5")
    a = ap.parse_args(argv)
    here = Path(sys.argv[0]).resolve().parent
    exe = lambda name: str(here / name) if (here / name).exists() else name
    extra = [x for x in a.sim_args if x != "--"]
    out = a.out or f"rotor_sim_{datetime.now().strftime('%Y%m%d_%H%M%S')}"
    cmds = {
        # the simulator starts once analyzer and recorder listen, so the bag holds the run from t = 0
        "simulator": [exe("simulator"), "--ros-args", "-p", f"case:={a.case}", "-p", f"bearing:={a.bearing}",
                      "-p", f"wait_for_subscribers:={1 if a.no_record else 2}", *extra],
        "analyzer": [exe("analyzer"), "--ros-args", "-p", f"case:={a.case}"],
    }
    if not a.no_record:
        cmds["recorder"] = [exe("recorder"), "--ros-args", "-p", f"output:={out}"]
        print(f"rig: recording the bag to {Path(out).resolve()}", flush=True)
    procs = {}
    # recorder and analyzer first, so they hear the simulator from its first block
    for name in ("recorder", "analyzer", "simulator"):
        if name in cmds:
            procs[name] = subprocess.Popen(cmds[name])
            if name != "simulator":
                time.sleep(0.3)

    def forward(sig, _frame):
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(sig)

    signal.signal(signal.SIGINT, forward)
    signal.signal(signal.SIGTERM, forward)
    try:
        # when the simulator ends by itself (duration reached) stop the others
        procs["simulator"].wait()
        time.sleep(1.0)
        for name, p in procs.items():
            if name != "simulator" and p.poll() is None:
                p.send_signal(signal.SIGINT)
        codes = {n: p.wait() for n, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
    bad = {n: c for n, c in codes.items() if c != 0}
    if bad:
        print(f"rig: exit codes {bad}", file=sys.stderr)
    if not a.no_record:
        print(f"rig: bag in {Path(out).resolve()}", flush=True)
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main())
