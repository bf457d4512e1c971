"""Is a probe block the continuation of its stream?  One rule for live analysis and for bags.

A stream of sampled blocks carries absolute sample times (``stamp + t``).
Knowing the time of the last sample and the sample period, the next block is
classified by how its first sample compares with the expected one:

========== ====================================================================
contiguous within half a period of the expected time
gap        more than half a period late: samples are missing (dropped blocks)
overlap    early, but some samples are new: the repeated ones are dropped
duplicate  every sample is old and the block is one of the last
           :data:`HISTORY` blocks (same first sample, length and data): a
           block seen before (retransmission, a second publisher); dropped
restart    every sample is old and the block is not a recent one: the source
           started again (a looping player, a restarted simulator); the
           stream begins anew from this block
========== ====================================================================

A restarted source that repeats its previous run sample for sample (same
initial conditions, no noise) is indistinguishable from duplicates for as long
as it repeats blocks still in the history; the stream resumes at the latest
:data:`HISTORY` blocks later.

Half a period is the tolerance because sample times are multiples of the
period: anything closer than that *is* the expected sample, anything further
is another sample.
"""

from __future__ import annotations

import enum
from collections import deque
from dataclasses import dataclass

import numpy as np
from numba import njit

#: How many recent blocks a duplicate may repeat (retransmissions and doubled publishers repeat the
#: last few); a block that goes back further is a restart of the source.
HISTORY = 8


@njit(cache=True, inline="always")
def digest_step(h, bits):
    """One step of :func:`sample_digest`: ``h`` (uint64) with the next sample's bits mixed in."""
    h = h * np.uint64(0x9E3779B97F4A7C15) + bits
    return h ^ (h >> np.uint64(29))


@njit(cache=True)
def sample_digest(a):
    """A 64-bit digest of the float64 samples ``a`` (1-D, any strides), bit pattern by pattern.

    Equal samples give equal digests; for :meth:`StreamContinuity.check_span`, where a
    duplicate block (the same samples) must be told from a restart (others).
    """
    buf = np.empty(a.size)
    for i in range(a.size):
        buf[i] = a[i]
    h = np.uint64(a.size)
    for b in buf.view(np.uint64):
        h = digest_step(h, b)
    return h


class Verdict(enum.Enum):
    """How a block continues its stream (the table above); ``FIRST`` for its first block."""

    FIRST = "first"
    CONTIGUOUS = "contiguous"
    GAP = "gap"
    OVERLAP = "overlap"
    DUPLICATE = "duplicate"
    RESTART = "restart"


@dataclass(frozen=True)
class Continuation:
    """The verdict on one block.

    Attributes
    ----------
    verdict : Verdict
    keep : numpy.ndarray of bool, or None
        The samples of the block that are new (None from :meth:`StreamContinuity.check_span`:
        all of them).
    missing : float
        For a gap: the time missing between the expected and the first new sample, s.
    """

    verdict: Verdict
    keep: np.ndarray | None
    missing: float = 0.0


class StreamContinuity:
    """Tracks the last accepted sample time (ns) and the recent blocks of one stream."""

    def __init__(self) -> None:
        self.last_ns: float | None = None
        self._recent: deque[tuple] = deque(maxlen=HISTORY)

    def reset(self) -> None:
        """Forget the stream: the next block is judged ``FIRST``."""
        self.last_ns = None
        self._recent.clear()

    def check(self, t_ns: np.ndarray, period_ns: float, data: bytes = b"") -> Continuation:
        """Classify a block and accept its new samples.

        Parameters
        ----------
        t_ns : numpy.ndarray
            Absolute sample times of the block, ns, ascending.
        period_ns : float
            Sample period, ns.
        data : bytes
            The block's samples (any stable encoding); tells a duplicate from a restart.
        """
        if t_ns.size == 0:
            return Continuation(
                Verdict.FIRST if self.last_ns is None else Verdict.CONTIGUOUS,
                np.ones(t_ns.shape, dtype=bool),
            )
        c = self.check_span(
            float(t_ns[0]), float(t_ns[-1]), t_ns.size, period_ns, hash(data), lambda: t_ns
        )
        if c.keep is None:
            c = Continuation(c.verdict, np.ones(t_ns.shape, dtype=bool), c.missing)
        return c

    def check_span(
        self, first_ns: float, last_ns: float, n: int, period_ns: float, digest, times
    ) -> Continuation:
        """:meth:`check` of a block of ``n >= 1`` samples from its first and last sample times.

        ``digest`` stands for the samples (equal for equal samples, e.g. a hash of them); a
        stream is checked with one kind of digest.  ``times()`` gives the block's sample times
        (ns, as :meth:`check` takes them) when they are needed (an overlap).  ``keep`` is None
        when every sample is new.
        """
        key = (round(first_ns / period_ns), n, digest)
        verdict, keep, missing = Verdict.CONTIGUOUS, None, 0.0
        if self.last_ns is None:
            verdict = Verdict.FIRST
        else:
            expected = self.last_ns + period_ns
            early = expected - first_ns
            if early < -0.5 * period_ns:
                verdict, missing = Verdict.GAP, (first_ns - expected) * 1e-9
            elif early > 0.5 * period_ns:
                keep = times() > self.last_ns + 0.5 * period_ns
                if keep.any():
                    verdict = Verdict.OVERLAP
                elif key in self._recent:
                    return Continuation(Verdict.DUPLICATE, keep)
                else:
                    verdict, keep = Verdict.RESTART, None
                    self._recent.clear()
        self._recent.append(key)
        self.last_ns = last_ns
        return Continuation(verdict, keep, missing)
