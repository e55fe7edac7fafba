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
``rumbo`` command) whose ``SIGALRM`` handler is Python's to replace; elsewhere the read is
not bounded (:mod:`rumbo.batch.deadline` bounds work in other threads). Once the limit has
passed, the alarm repeats every :data:`REPEAT_SECONDS` until the read has stopped: CPython
loses an exception raised by a signal handler in about a third of the alarms that arrive
while the interrupted code is raising and catching exceptions of its own (measured on
CPython 3.11 with a loop of ``try: int("1x") except ValueError: pass``) — which is what
pyulog does, for ever, on some damaged ULog files, and a single alarm then let ``make fuzz``
run until CI's limit. An alarm timer that was running before the read (a caller's own limit, or atheris's
timeout check) is restored afterwards with the time the read took deducted.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from types import FrameType, TracebackType

from ..errors import FileFormatError

__all__ = ["time_limit", "limit_seconds", "BASE_SECONDS", "SECONDS_PER_MEGABYTE", "REPEAT_SECONDS"]

#: Seconds any read may take, whatever the file's size.
BASE_SECONDS = 10.0
#: Further seconds per megabyte of the file.
SECONDS_PER_MEGABYTE = 60.0
#: Seconds between the alarms once the limit has passed and the read has not yet stopped.
REPEAT_SECONDS = 0.1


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


class time_limit:  # noqa: N801 - used as a function: ``with time_limit(path, format):``
    """Stop reading ``path`` with :class:`FileFormatError` once :func:`limit_seconds` have passed.

    Examples
    --------
    >>> with time_limit("/nonexistent", "csv"):
    ...     total = sum(range(10))
    >>> total
    45
    """

    def __init__(self, path: str | os.PathLike[str], format: str) -> None:
        self.path = path
        self.format = format
        self.seconds = 0.0
        self._active = False

    def __enter__(self) -> time_limit:
        usable = threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer")
        # A handler set by C code outside Python (getsignal gives None) could not be put back: leave it.
        if not usable or signal.getsignal(signal.SIGALRM) is None:
            return self
        self.seconds = limit_seconds(self.path)
        self._previous = signal.signal(signal.SIGALRM, self._expire)
        self._started = time.monotonic()
        self._outer = signal.setitimer(signal.ITIMER_REAL, self.seconds, REPEAT_SECONDS)
        self._active = True
        return self

    def _expire(self, signum: int, frame: FrameType | None) -> None:
        if frame is not None and frame.f_code is time_limit.__exit__.__code__:
            return  # the read is already over: __exit__ is stopping the alarm
        raise _Expired

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, traceback: TracebackType | None
    ) -> None:
        if not self._active:
            return
        self._active = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, self._previous)
        remaining, interval = self._outer
        if remaining:  # an outer timer was running: give it back what it had left
            left = remaining - (time.monotonic() - self._started)
            signal.setitimer(signal.ITIMER_REAL, max(left, 1e-6), interval)
        if kind is not None and issubclass(kind, _Expired):
            raise FileFormatError(
                f"{self.path}: the {self.format} reader did not finish within {self.seconds:.0f} s; the file is "
                "damaged in a way that makes the parser loop (check it, or re-download/re-export the log)"
            ) from None
