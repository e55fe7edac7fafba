"""A time limit on one log's work in any thread, so a damaged file cannot hold a worker for ever.

:func:`rumbo.io.bounded.time_limit` bounds a read with ``SIGALRM``, which only the main
thread receives; a Dask worker runs its tasks in other threads. :func:`deadline` raises
:class:`Expired` in the thread that entered it once ``seconds`` have passed, by CPython's
asynchronous exception (``PyThreadState_SetAsyncExc``): like a signal handler, it takes
effect at the next Python bytecode, so it stops a parser looping in Python (the
pymavlink loop fuzzing found) but not one stuck inside a single C call. Once the time has
passed it is raised again every :data:`~rumbo.io.bounded.REPEAT_SECONDS` until the block
ends, so code that swallows one exception (as CPython itself can swallow a signal
handler's, see :mod:`rumbo.io.bounded`) is stopped by the next. In the main thread
it leaves the bounding to ``time_limit`` (and is a no-op), and where the interpreter has
no such call (not CPython) the work is not bounded.
"""

from __future__ import annotations

import contextlib
import ctypes
import threading
from collections.abc import Iterator

from ..io.bounded import REPEAT_SECONDS

__all__ = ["Expired", "deadline"]


class Expired(BaseException):
    """The time limit passed; a BaseException, so no parser's ``except Exception`` swallows it."""


def _set_async(thread_id: int, exception: type[BaseException] | None) -> None:
    ctypes.pythonapi.PyThreadState_SetAsyncExc(
        ctypes.c_ulong(thread_id), None if exception is None else ctypes.py_object(exception)
    )


@contextlib.contextmanager
def deadline(seconds: float | None) -> Iterator[None]:
    """Raise :class:`Expired` in this thread when the block runs longer than ``seconds``.

    Examples
    --------
    >>> import time
    >>> def slow():
    ...     try:
    ...         with deadline(0.05):
    ...             while True:
    ...                 time.sleep(0.001)
    ...     except Expired:
    ...         return "stopped"
    >>> box = []
    >>> worker = threading.Thread(target=lambda: box.append(slow()))
    >>> worker.start(); worker.join(5)
    >>> box
    ['stopped']
    """
    usable = hasattr(ctypes, "pythonapi") and hasattr(ctypes.pythonapi, "PyThreadState_SetAsyncExc")
    if seconds is None or threading.current_thread() is threading.main_thread() or not usable:
        yield
        return
    thread_id = threading.get_ident()
    lock = threading.Lock()
    state: dict = {"active": True, "fired": False, "timer": None}

    def arm(delay: float) -> None:  # called with the lock held, or before the block starts
        timer = threading.Timer(delay, fire)
        timer.daemon = True
        state["timer"] = timer
        timer.start()

    def fire() -> None:
        with lock:
            if state["active"]:
                state["fired"] = True
                _set_async(thread_id, Expired)
                arm(REPEAT_SECONDS)  # again, until the block has ended

    arm(float(seconds))
    try:
        yield
    finally:
        with lock:
            state["active"] = False
            state["timer"].cancel()
            if state["fired"]:
                _set_async(thread_id, None)  # fired as the block ended: withdraw it if not yet raised
