"""A time limit on reading one log, so no damaged file can make a reader loop for ever.

The binary formats are parsed by third-party libraries (pyulog, pymavlink, h5py,
rosbags). Fuzzing found DataFlash files on which pymavlink never returns (a damaged
``FMT`` message whose length does not advance its parser), so :func:`time_limit` bounds
every read: :data:`BASE_SECONDS` plus :data:`SECONDS_PER_MEGABYTE` per MB of the file,
after which the read stops with :class:`~rumbo.errors.FileFormatError`. pymavlink, the
slowest of the parsers, read healthy DataFlash logs at 2.3 s/MB (.bin) and 1.6 s/MB
(.log) on the development machine (a 3.6 MB log of 80 000 messages), so the limit leaves
a margin of about 25× for slower computers.

The limit uses ``SIGALRM``, so it applies in the main thread of a POSIX process (the
``rumbo`` command); elsewhere the read is not bounded.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator

from ..errors import FileFormatError

__all__ = ["time_limit", "limit_seconds", "BASE_SECONDS", "SECONDS_PER_MEGABYTE"]

#: Seconds any read may take, whatever the file's size.
BASE_SECONDS = 10.0
#: Further seconds per megabyte of the file.
SECONDS_PER_MEGABYTE = 60.0


class _Expired(BaseException):
    """Raised by the alarm; a BaseException so that the parsers' ``except Exception`` cannot swallow it."""


def limit_seconds(path: str | os.PathLike[str]) -> float:
    """The time limit for reading ``path`` (a file or a rosbag2 folder).

    Examples
    --------
    >>> limit_seconds("/nonexistent") == BASE_SECONDS
    True
    """
    size = 0
    try:
        if os.path.isdir(path):
            size = sum(entry.stat().st_size for entry in os.scandir(path) if entry.is_file())
        else:
            size = os.path.getsize(path)
    except OSError:
        pass
    return BASE_SECONDS + SECONDS_PER_MEGABYTE * size / 1e6


def _expire(signum, frame) -> None:
    raise _Expired


@contextlib.contextmanager
def time_limit(path: str | os.PathLike[str], format: str) -> Iterator[None]:
    """Stop reading ``path`` with :class:`FileFormatError` once :func:`limit_seconds` have passed."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return
    seconds = limit_seconds(path)
    previous = signal.signal(signal.SIGALRM, _expire)
    remaining, _ = signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    except _Expired:
        raise FileFormatError(
            f"{path}: the {format} reader did not finish within {seconds:.0f} s; the file is damaged in a way "
            "that makes the parser loop (check it, or re-download/re-export the log)"
        ) from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if remaining:  # an outer timer was running: give it back what it had left
            signal.setitimer(signal.ITIMER_REAL, remaining)
