"""A minimal progress bar on stderr, shown only when stderr is a terminal."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """Callable progress bar: ``bar(fraction)`` redraws, ``bar.close()`` ends the line.

    Parameters
    ----------
    label : str
        Text before the bar.
    stream : file, optional
        Where to draw (default stderr); nothing is drawn unless it is a TTY.
    """

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 30) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.label = label
        self.width = width
        self.start = time.monotonic()
        self._last = -1.0

    def __call__(self, fraction: float) -> None:
        """Redraw the bar at ``fraction`` (0-1) done, at most every 0.1 s until complete."""
        if not self.enabled:
            return
        now = time.monotonic()
        if fraction < 1.0 and now - self._last < 0.1:
            return
        self._last = now
        filled = int(self.width * min(1.0, fraction))
        elapsed = now - self.start
        eta = elapsed * (1.0 - fraction) / fraction if fraction > 0 else 0.0
        self.stream.write(
            f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] {100 * fraction:5.1f}% "
            f"{elapsed:6.1f}s elapsed, {eta:6.1f}s left"
        )
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line, if a bar was drawn."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
