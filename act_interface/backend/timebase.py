"""The arm's clock seen from the node: the offset between their stamps and our time.

A streamed trajectory with ``header.stamp`` 0 starts when the controller takes it; a message
that arrives one controller cycle late then starts one cycle late, and the controller has to
catch up (a velocity wobble, or a refusal by a controller that checks its limits).  Stamped on
the controller's clock, it is sampled where it should be however late it comes (JTC skips the
points behind).  Our clock and the arm's need not agree (another machine, another simulated
time): the arm's joint_states carry its stamps, and for each message ``their stamp - our
receipt time`` is the clock offset minus the message's latency, so the largest value over the
recent messages is the offset, early by the smallest latency (the stream then starts a little
in the past: points behind are skipped, never waited for).

:class:`ClockOffset` keeps that maximum over the last :data:`OFFSET_SAMPLES` messages; it
answers ``None`` (send stamp 0) until enough messages carried a stamp, or when a message had
none (a driver that stamps 0).
"""

from __future__ import annotations

import collections
import threading

__all__ = ['MIN_SAMPLES', 'OFFSET_SAMPLES', 'ClockOffset']

#: messages whose offsets are kept (the maximum over them is the estimate)
OFFSET_SAMPLES = 256
#: messages needed before the estimate is used
MIN_SAMPLES = 10


class ClockOffset:
    """``their clock - our clock`` (ns), estimated from stamped messages (thread-safe)."""

    def __init__(self):
        self._samples: collections.deque = collections.deque(maxlen=OFFSET_SAMPLES)
        self._unstamped = 0
        self._lock = threading.Lock()

    def add(self, their_stamp_ns: int, our_ns: int) -> None:
        """One message stamped ``their_stamp_ns`` on the arm's clock, received at ``our_ns``."""
        with self._lock:
            if their_stamp_ns <= 0:
                self._unstamped = OFFSET_SAMPLES   # until that many stamped ones follow
                self._samples.clear()
                return
            self._unstamped = max(0, self._unstamped - 1)
            self._samples.append(int(their_stamp_ns) - int(our_ns))

    def offset_ns(self) -> int | None:
        """The offset to add to our time for theirs; ``None`` while it is not known."""
        with self._lock:
            if self._unstamped or len(self._samples) < MIN_SAMPLES:
                return None
            return max(self._samples)

    def theirs(self, our_ns: int) -> int:
        """Our time ``our_ns`` on their clock; 0 ("now", unstamped) while unknown."""
        offset = self.offset_ns()
        return 0 if offset is None else int(our_ns) + offset
