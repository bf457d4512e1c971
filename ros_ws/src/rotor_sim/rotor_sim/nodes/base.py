"""The node contract and the ``main()`` every rotor_sim node shares.

:class:`RotorSimNode` is what :func:`run_node` needs of a node: a name, a
``done`` future (a node that finishes by itself sets it, with its exit code),
a count of work done (so the stop can drain queued messages), and ``close()``
(finish files, wait for subscribers) that runs *before* the ROS context shuts
down, so its logging still reaches ``/rosout``.

:func:`run_node` is the signal-safe spin: signals only set a flag
(:mod:`rotor_sim.stop`), the loop polls it between callbacks, and the stop path --
drain, ``close()``, ``destroy_node()``, shutdown -- runs to its end whatever
signals arrive meanwhile.  It also avoids ``rclpy.spin_until_future_complete``,
which in rclpy 7.1 adds a done-callback to the future on every iteration (a
leak of ~10 MB per simulated minute; upstream rclpy issue #1371, PR #1374).

Each node class names the executor it is spun with (:attr:`RotorSimNode.EXECUTOR`): rclpy's
``SingleThreadedExecutor`` by default, or ``rclpy.experimental.EventsExecutor`` (rclpy >= 7.1.4),
whose dispatch is in C++: the Python executor rebuilds a wait set of every entity of the node
on each wake-up, which at 40 messages per second costs more CPU than a node's own work.
"""

from __future__ import annotations

import difflib
import sys
import time
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from ..errors import RotorSimError
from .ros_args import RosArgsError, check_ros_args
from ..stop import StopRequest

#: Longest wait (s) inside one executor turn, i.e. how late a stop signal may be noticed when idle.
POLL = 0.1
#: Parameters rclpy declares by itself on every node.
RCLPY_PARAMETERS = ("use_sim_time", "start_type_description_service")


class StartupError(RotorSimError):
    """The node cannot start (bad parameter or argument); one log line, exit code 2."""


class RotorSimNode(Node):
    """Base of every rotor_sim node: the contract :func:`run_node` relies on.

    Attributes
    ----------
    NODE_NAME : str
        Default node name (also the logger name before the node exists).
    DRAIN_SECONDS : float
        On a stop, keep taking already-received messages for at most this
        long (s) before :meth:`close`; 0 = stop at once.
    EXECUTOR : str
        The executor :func:`run_node` spins the node with (:func:`make_executor`).
    done : rclpy.task.Future
        Set (with the exit code) by a node that finishes by itself.
    activity : int
        Messages or blocks handled so far; the drain stops once it stays put.
    """

    NODE_NAME = "rotor_sim"
    DRAIN_SECONDS = 0.0
    EXECUTOR = "single_threaded"

    def __init__(self, **kwargs) -> None:
        super().__init__(self.NODE_NAME, **kwargs)
        self.done = Future()
        self.activity = 0
        self.stop: StopRequest | None = None

    def check_overrides(self) -> None:
        """Refuse parameters given on the command line or in a file that this node does not have.

        A misspelled name (``time_sclae``) would otherwise be ignored silently
        and the node run on defaults.  Raises :class:`StartupError` naming the
        closest valid parameter.
        """
        known = set(self._parameters) | set(RCLPY_PARAMETERS)
        unknown = sorted(set(self._parameter_overrides) - known)
        if unknown:
            name = unknown[0]
            close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise StartupError(
                f"unknown parameter {name!r}{hint} (the parameters of '{self.NODE_NAME}' are "
                "listed in the README, or by `ros2 param list` while it runs)"
            )

    def close(self) -> None:
        """Finish the node's work (files, acknowledgements); called once, before shutdown."""


def make_executor(kind: str):
    """A new executor: ``"single_threaded"`` or ``"events"`` (:data:`EXECUTORS`).

    ``"events"`` is rclpy's EventsExecutor; where this rclpy lacks it (before 7.1.4) it falls
    back to the SingleThreadedExecutor, which behaves the same, only at a higher CPU cost.
    """
    if kind not in EXECUTORS:
        raise ValueError(f"unknown executor {kind!r} (one of {', '.join(EXECUTORS)})")
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            pass
        else:
            return EventsExecutor()
    return SingleThreadedExecutor()


#: Executor kinds a node may ask for in :attr:`RotorSimNode.EXECUTOR`.
EXECUTORS = ("single_threaded", "events")


def _fatal(name: str, text: str) -> None:
    # One line on stderr in the ROS log format; the context may not exist yet.
    print(f"[FATAL] [{name}]: cannot start: {text}", file=sys.stderr, flush=True)


def run_node(
    factory: Callable[[], RotorSimNode],
    args: list[str] | None = None,
    stop: StopRequest | None = None,
) -> None:
    """Create the node and spin it until it is done or a stop signal arrives; exit with its code.

    Exit codes: 0 after SIGINT/SIGTERM or when the node finished, the node's
    own code when it failed (``done`` set to non-zero), 2 with one line when
    it cannot start (bad parameter, bad ``--ros-args``, bad parameter file).
    """
    stop = stop or StopRequest().install()
    name = getattr(factory, "NODE_NAME", "rotor_sim")
    try:
        check_ros_args(list(sys.argv if args is None else args))
    except RosArgsError as exc:
        _fatal(name, str(exc))
        sys.exit(2)
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - rcl's argument errors are RCLError/RuntimeError with long text
        _fatal(name, _first_line(exc))
        sys.exit(2)
    code = 0
    node = None
    started = False
    executor = make_executor(getattr(factory, "EXECUTOR", RotorSimNode.EXECUTOR))
    try:
        try:
            node = factory()
            node.stop = stop
            node.check_overrides()
        except RotorSimError as exc:
            _fatal(name, str(exc))
            code = 2
        except Exception as exc:  # noqa: BLE001 - a malformed parameter file surfaces from rclpy's Node()
            if node is not None or not _is_rcl_error(exc):
                raise
            _fatal(name, _first_line(exc))
            code = 2
        if code == 0:
            started = True
            executor.add_node(node)
            code = _spin(node, executor, stop)
    finally:
        if node is not None:
            if started:  # a node that never started has nothing to finish
                node.close()
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    sys.exit(code)


def _spin(node: RotorSimNode, executor, stop: StopRequest) -> int:
    try:
        while not stop.requested and not node.done.done():
            executor.spin_once(timeout_sec=POLL)
        if node.done.done():
            return int(node.done.result() or 0)
        # Stopped by a signal: take what DDS already delivered (a recorder's queue), bounded.
        end = time.monotonic() + node.DRAIN_SECONDS
        seen = -1
        while node.activity != seen and time.monotonic() < end and not stop.hurry:
            seen = node.activity
            executor.spin_once(timeout_sec=POLL)
    except ExternalShutdownException:
        pass
    return 0


def _is_rcl_error(exc: BaseException) -> bool:
    return type(exc).__name__ in (
        "RCLError",
        "RCLInvalidROSArgsError",
        "UnknownROSArgsError",
        "ParameterException",
        "InvalidParameterValueException",
    ) or isinstance(exc, (RuntimeError, ValueError, TypeError))


def _first_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split("\n")[0].split()) or type(exc).__name__
    return text[:300]
