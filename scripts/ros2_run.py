#!/usr/bin/env python3
"""A minimal ``ros2`` for machines with the ROS 2 pip wheels but no ros2cli.

Only the ``run`` verb exists, and it behaves as ros2cli's does: look up
``<prefix>/lib/<package>/<executable>`` through the ament index and execute
it with every remaining argument passed on.  Any other verb says plainly that
the full command line needs a ROS 2 installation.  If a real ``ros2`` appears
later on PATH, this one steps aside and hands over to it.

scripts/setup.sh installs this file as ``.venv/bin/ros2`` (only when no real
``ros2`` exists).
"""

import os
import signal
import sys

#: Blocked from the shim's start until the executable installs its handlers: a Ctrl-C meanwhile
#: stays pending and becomes a clean stop, never a KeyboardInterrupt inside an import.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
OWN_PACKAGE = "rotor_sim"

FULL_CLI = (
    "the full ROS 2 command line (ros2 topic, ros2 bag, ros2 param, ...) needs a ROS 2 Jazzy "
    "installation (https://docs.ros.org/en/jazzy/Installation.html); this minimal ros2 from "
    "rotor_sim's setup only implements 'ros2 run <package> <executable> [args...]'"
)
USAGE = "usage: ros2 run [-h] [--prefix PREFIX] package_name executable_name [argv ...]"


def _real_ros2():
    me = os.path.realpath(sys.argv[0])
    for d in os.environ.get("PATH", "").split(os.pathsep):
        cand = os.path.join(d, "ros2")
        if os.path.isfile(cand) and os.access(cand, os.X_OK) and os.path.realpath(cand) != me:
            return cand
    return None


def _run(args):
    prefix = None
    while args and args[0].startswith("-"):
        opt = args.pop(0)
        if opt in ("-h", "--help"):
            print(USAGE)
            return 0
        if opt == "--prefix" and args:
            prefix = args.pop(0)
        elif opt.startswith("--prefix="):
            prefix = opt.split("=", 1)[1]
        else:
            print(f"{USAGE}\nros2 run: error: unrecognized option {opt}", file=sys.stderr)
            return 2
    if len(args) < 2:
        print(
            f"{USAGE}\nros2 run: error: the following arguments are required: package_name, "
            "executable_name",
            file=sys.stderr,
        )
        return 2
    package, executable, rest = args[0], args[1], args[2:]
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    except ImportError:
        print("ros2 run: ament_index_python is missing; run scripts/setup.sh", file=sys.stderr)
        return 1
    try:
        pkg_prefix = get_package_prefix(package)
    except PackageNotFoundError:
        hint = (
            ""
            if os.environ.get("AMENT_PREFIX_PATH")
            else " (AMENT_PREFIX_PATH is empty: source scripts/env.sh)"
        )
        print(f"Package '{package}' not found{hint}", file=sys.stderr)
        return 1
    path = os.path.join(pkg_prefix, "lib", package, executable)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        print("No executable found", file=sys.stderr)
        return 1
    argv = [path] + rest
    if prefix:
        import shlex

        argv = shlex.split(prefix) + argv
    sys.stdout.flush()
    if package != OWN_PACKAGE:
        # only rotor_sim's executables unblock the stop signals themselves (rotor_sim.stop)
        if set(signal.sigpending()) & set(STOP_SIGNALS):
            return 130  # stopped before it started
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    os.execvp(argv[0], argv)  # the node gets our PID, signals (pending ones too) and exit code


def main():
    signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    real = _real_ros2()
    if real:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
        os.execv(real, [real] + sys.argv[1:])
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(f"{USAGE}\n\n{FULL_CLI}")
        return 0
    if args[0] == "run":
        return _run(args[1:])
    print(f"ros2 {args[0]}: not available here: {FULL_CLI}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
