"""Signals that only *ask* a process to stop (no rclpy here: installed before rclpy is imported).

Used by every node, the rig and ``python -m rotor_sim dataset``.

Python raises ``KeyboardInterrupt`` between any two bytecodes of the main
thread: inside a library's write, inside MCAP chunk finalisation, inside
``destroy_node``.  A stop path that can be cut half-way corrupts bags and
leaves rclpy handles marked "in use" (``destroy_node`` then spins for ever).
So no rotor_sim process lets a signal raise anything: SIGINT and SIGTERM
only record that a stop was asked for, and the process's ordinary code polls
:attr:`StopRequest.requested` and runs its stop path to the end.

A second signal during the stop changes nothing but :attr:`StopRequest.hurry`,
which lets the stop path skip its *waits* (for subscribers to acknowledge,
for queued messages to drain) -- never a write or a close.
"""

from __future__ import annotations

import signal

from .errors import Interrupted

#: The signals users stop things with: a terminal's Ctrl-C, a service manager or container stop.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Records stop signals instead of raising; install it first thing in ``main()``."""

    def __init__(self) -> None:
        self.signals: list[int] = []
        self._previous: dict[int, object] = {}

    def install(self) -> "StopRequest":
        """Take over SIGINT and SIGTERM for this process (main thread only)."""
        for sig in STOP_SIGNALS:
            self._previous[sig] = signal.signal(sig, self._on_signal)
        # `ros2 run` (rotor_sim's shim) blocks these until now: a signal sent during start-up
        # is pending, and is delivered here, to the handler, as a stop request.
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
        return self

    def _on_signal(self, signum: int, _frame) -> None:
        # Only a list append: nothing here can fail or leave state half-changed.
        self.signals.append(signum)

    @property
    def requested(self) -> bool:
        """A stop signal has arrived."""
        return bool(self.signals)

    @property
    def hurry(self) -> bool:
        """More than one stop signal has arrived: skip waits, still finish every file."""
        return len(self.signals) > 1

    def check(self) -> None:
        """Raise :class:`~rotor_sim.errors.Interrupted` here if a stop signal has arrived.

        Called by long work at its safe points (between batches of blocks, while waiting for
        workers), so that the exception starts where nothing is half-written.
        """
        if self.signals:
            signum = self.signals[0]
            raise Interrupted(signum, f"stopped by {signal.Signals(signum).name}")

    def restore(self) -> None:
        """Give SIGINT and SIGTERM back the handlers :meth:`install` found (a command run
        inside another program, e.g. a test, leaves it as it was)."""
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def ignore_from_now(self) -> None:
        """The stop path has run and the process is exiting: ignore stop signals from now on.

        CPython's interpreter finalisation puts every handler it installed back
        to the default action (``_PySignal_Fini``; ``SIG_IGN`` it leaves
        alone), and the DDS tear-down goes on after that.  A signal in that
        window kills a process whose work is already done, with exit code
        -SIGINT: the rig's own stop SIGINT reaching a node that is already
        exiting from a control-group SIGTERM did exactly that.  Nothing is
        left to ask to stop, so later signals are ignored; SIGKILL still works.
        """
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)
