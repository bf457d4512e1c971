"""``ros2 run rotor_sim rig``: the whole rig -- simulator, analyzer and recorder -- from one's
shell.

Starts the three executables installed beside this one as child processes
(ROS 2 launch is not on the package registries; ``launch/rig.launch.py`` does
the same on a ROS 2 installation) and prints where the bag goes.

Stopping is ordered and happens once.  Each child runs in its own process
group, so a terminal's Ctrl-C (SIGINT to the whole foreground group) or
``timeout(1)`` (its child, then its group) reaches the rig alone, and the
rig -- not the terminal -- tells each child once: first the simulator, which
waits until its subscribers have every block, then analyzer and recorder,
which take what they already received and finish the bag.  Further signals
during the stop change nothing.  A child that fails ends the rig at once
with its message and exit code; if the rig itself dies, the kernel sends
its children SIGTERM (``PR_SET_PDEATHSIG``).
"""

from __future__ import annotations

import argparse
import ctypes
import signal
import subprocess
import sys
import time
from pathlib import Path

from ..bag_writer import default_bag_name
from ..errors import RotorSimError
from ..scenario import load as load_scenario
from ..stop import StopRequest

#: Longest wait (s) for the simulator, then for analyzer and recorder, after their stop signal.
STOP_TIMEOUT = {"simulator": 15.0, "others": 20.0}
PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    # Runs in the child between fork and exec: SIGTERM it if the rig dies (even by SIGKILL).
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def _bag_exists(out: Path) -> bool:
    return out.is_dir() and any(out.glob("*.mcap"))


def _parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        prog="ros2 run rotor_sim rig", description=" ".join(__doc__.split("\n\n")[0].split())
    )
    ap.add_argument("--case", type=int, default=2, help="Table 1 case (default 2)")
    ap.add_argument("--bearing", default="uncavitated", help="uncavitated (default) or cavitated")
    ap.add_argument(
        "--scenario",
        help="scenario name (config/scenarios) or YAML path; it sets case and bearing",
    )
    ap.add_argument("--out", help="bag directory (default ./rotor_sim_<date>_<time>)")
    ap.add_argument("--no-record", action="store_true", help="run simulator and analyzer only")
    ap.add_argument(
        "sim_args",
        nargs=argparse.REMAINDER,
        help="after --: more simulator --ros-args, e.g. -p time_scale:=0.5",
    )
    return ap.parse_args(argv)


class Rig:
    """The three child processes and their ordered stop."""

    def __init__(self, cmds: dict[str, list[str]]) -> None:
        self.procs: dict[str, subprocess.Popen] = {}
        # recorder and analyzer first, so they hear the simulator from its first block
        for name in ("recorder", "analyzer", "simulator"):
            if name in cmds:
                self.procs[name] = subprocess.Popen(
                    cmds[name], process_group=0, preexec_fn=_die_with_parent
                )

    def failed(self) -> tuple[str, int] | None:
        """``(name, exit code)`` of the first child that exited non-zero; None if none did."""
        for name, p in self.procs.items():
            if p.poll() not in (None, 0):
                return name, p.returncode
        return None

    def stop(self, names: list[str], timeout: float) -> None:
        """SIGINT the named children; wait up to ``timeout`` s for them, then kill the rest."""
        procs = [self.procs[n] for n in names if n in self.procs]
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        end = time.monotonic() + timeout
        for p in procs:
            try:
                p.wait(max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                print(
                    f"rig: {p.args[0]} did not stop within {timeout:g} s; killing it",
                    file=sys.stderr,
                )
                p.kill()
                p.wait()

    def stop_all(self) -> None:
        """Stop the simulator first (it waits for its subscribers), then analyzer and recorder."""
        self.stop(["simulator"], STOP_TIMEOUT["simulator"])
        self.stop(["analyzer", "recorder"], STOP_TIMEOUT["others"])


def main(argv: list[str] | None = None, stop: StopRequest | None = None) -> int:
    """Start the rig and supervise it until a stop signal, a failed child or the end of the run.

    Returns the exit code: 0, 2 when the output directory is taken, or the
    first failed child's code.
    """
    stop = stop or StopRequest().install()
    a = _parse(argv)
    here = Path(sys.argv[0]).resolve().parent

    def exe(name):
        return str(here / name) if (here / name).exists() else name

    extra = [x for x in a.sim_args if x != "--"]
    run_args = ["-p", f"case:={a.case}", "-p", f"bearing:={a.bearing}"]
    case = a.case
    if a.scenario:
        try:  # checked here, before anything starts: one line, exit 2
            sc = load_scenario(a.scenario)
        except RotorSimError as exc:
            print(f"rig: {exc} (nothing started)", file=sys.stderr)
            return 2
        path = sc.path.resolve() if sc.path is not None else a.scenario
        run_args, case = ["-p", f"scenario:={path}"], sc.case
    out = Path(a.out or default_bag_name())
    if not a.no_record and out.exists() and (not out.is_dir() or any(out.iterdir())):
        print(
            f"rig: output {out} exists and is not an empty directory; choose another (nothing "
            "started)",
            file=sys.stderr,
        )
        return 2
    cmds = {
        # the simulator starts once analyzer and recorder listen, so the bag holds the run from
        # t = 0
        "simulator": [
            exe("simulator"),
            "--ros-args",
            *run_args,
            "-p",
            f"wait_for_subscribers:={1 if a.no_record else 2}",
            *extra,
        ],
        "analyzer": [exe("analyzer"), "--ros-args", "-p", f"case:={case}"],
    }
    if not a.no_record:
        cmds["recorder"] = [exe("recorder"), "--ros-args", "-p", f"output:={out}"]
        print(f"rig: recording the bag to {out.resolve()}", flush=True)
    if stop.requested:
        return 0
    rig = Rig(cmds)
    code = 0
    try:
        while True:
            bad = rig.failed()
            if bad is not None:
                print(
                    f"rig: {bad[0]} failed (exit code {bad[1]}); stopping the others",
                    file=sys.stderr,
                )
                code = bad[1]
                break
            if stop.requested:
                print(
                    "rig: stopping (simulator first, then analyzer and recorder)",
                    file=sys.stderr,
                    flush=True,
                )
                break
            if rig.procs["simulator"].poll() == 0:  # duration reached
                break
            time.sleep(0.1)
        rig.stop_all()
        if code == 0:
            bad = rig.failed()
            if bad is not None:
                print(f"rig: {bad[0]} exited with code {bad[1]}", file=sys.stderr)
                code = bad[1]
    finally:
        for p in rig.procs.values():
            if p.poll() is None:
                p.kill()
    if not a.no_record:
        if _bag_exists(out):
            print(f"rig: bag in {out.resolve()}", flush=True)
        else:
            print(f"rig: no bag was written ({out})", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
