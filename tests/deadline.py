"""A bound on how long a test may wait: a reader that would block for ever (a FIFO opened without O_NONBLOCK waits
for a writer) fails the test instead of hanging the suite."""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager


class Hung(Exception):
    """A call that waited past its deadline; not an OSError (as TimeoutError is), which a reader under test would
    turn into one of its refusals and so hide the hang."""


@contextmanager
def deadline(seconds: int) -> Iterator[None]:
    """Raise :class:`Hung` in the block after ``seconds`` s (SIGALRM: the main thread of a pytest process)."""

    def expire(signum, frame):
        raise Hung(f"still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
