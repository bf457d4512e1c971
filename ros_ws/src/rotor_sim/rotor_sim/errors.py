"""One exception hierarchy for the whole core.

Everything the core raises on purpose derives from :class:`RotorSimError`, so
a command line or a node can catch that one class, print its message and exit
without a traceback.
"""

from __future__ import annotations


class RotorSimError(Exception):
    """Base class of every error the rotor_sim core raises on purpose."""


class ParameterError(RotorSimError, ValueError):
    """A parameter is unknown, malformed or out of its allowed range.

    Parameters
    ----------
    field : str
        Name of the offending parameter, as the user spells it.
    message : str
        What is wrong and what is allowed.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class SimulationError(RotorSimError):
    """The integration cannot go on (journal at the wall, non-finite state).

    Parameters
    ----------
    time : float
        Simulated time of the last good state, s.
    eccentricity : float
        Journal eccentricity ratio at that point (dimensionless).
    reason : str
        Human-readable cause.
    """

    def __init__(self, time: float, eccentricity: float, reason: str) -> None:
        self.time = float(time)
        self.eccentricity = float(eccentricity)
        self.reason = reason
        super().__init__(
            f"{reason} at t = {self.time:.6g} s (journal eccentricity ratio "
            f"epsilon = {self.eccentricity:.6g})"
        )


class JournalContactError(SimulationError):
    """The journal reached the bearing wall (epsilon >= wall_eccentricity)."""


class NonFiniteStateError(SimulationError):
    """The state stopped being finite (the step is far too large)."""


class Interrupted(RotorSimError):
    """A stop signal arrived, and the work stopped at a safe point (its files finished).

    Parameters
    ----------
    signum : int
        The first stop signal (its number), for the exit code ``128 + signum``.
    message : str
        What was kept and how to go on.
    """

    def __init__(self, signum: int, message: str) -> None:
        self.signum = int(signum)
        super().__init__(message)
