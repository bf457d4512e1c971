"""Console entry points (``ros2 run rotor_sim <executable>``).

Each one installs the stop-signal handlers (:mod:`rotor_sim.stop`) *before* rclpy and
the node module are imported, so that a Ctrl-C during start-up is a clean stop
too, not a ``KeyboardInterrupt`` traceback from inside an import; and once
``main`` has returned, it ignores them (:meth:`.StopRequest.ignore_from_now`).
"""

from __future__ import annotations

import importlib
import sys

from ..stop import StopRequest


def _run(module: str) -> None:
    stop = StopRequest().install()
    try:
        importlib.import_module(f"{__package__}.{module}").main(stop=stop)
    finally:  # main() ends in sys.exit: the process exits from here
        stop.ignore_from_now()


def simulator() -> None:
    """``ros2 run rotor_sim simulator``: :func:`.simulator_node.main` after the stop handlers."""
    _run("simulator_node")


def analyzer() -> None:
    """``ros2 run rotor_sim analyzer``: :func:`.analyzer_node.main` after the stop handlers."""
    _run("analyzer_node")


def recorder() -> None:
    """``ros2 run rotor_sim recorder``: :func:`.recorder_node.main` after the stop handlers."""
    _run("recorder_node")


def player() -> None:
    """``ros2 run rotor_sim player``: :func:`.player_node.main` after the stop handlers."""
    _run("player_node")


def rig() -> None:
    """``ros2 run rotor_sim rig``: :func:`.rig.main` after the stop handlers."""
    stop = StopRequest().install()
    from .rig import main

    try:
        code = main(stop=stop)
    finally:
        stop.ignore_from_now()
    sys.exit(code)
