"""The time limit on a read (rumbo.io.bounded): it stops parsers that loop, even ones that
swallow the first alarm, and gives back any alarm timer that was running before it."""

from __future__ import annotations

import ctypes
import signal
import threading
import time

import pytest

import rumbo.io.bounded
from rumbo.errors import FileFormatError
from rumbo.io.bounded import _Expired, time_limit

pytestmark = pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="the time limit needs SIGALRM (POSIX)")

LIMIT = 0.05  # s; each test below loops until stopped, so each costs about this much


class Hung(Exception):
    """Raised in the test by the watchdog: the read was not stopped (a failure, not a hang)."""


@pytest.fixture(autouse=True)
def short_limit(monkeypatch):
    monkeypatch.setattr(rumbo.io.bounded, "BASE_SECONDS", LIMIT)
    main = threading.get_ident()
    watchdog = threading.Timer(
        10.0, ctypes.pythonapi.PyThreadState_SetAsyncExc, (ctypes.c_ulong(main), ctypes.py_object(Hung))
    )
    watchdog.start()
    yield
    watchdog.cancel()
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0), "an alarm was left running"


def test_a_loop_that_raises_and_catches_its_own_errors_is_stopped(tmp_path):
    """pyulog's loop on some damaged ULog files: a ValueError raised and caught at every turn.
    CPython loses the alarm's exception in about a third of such alarms (one lost alarm let the
    loop run for ever); the repeated alarm stops it. 30 reads make a miss of the old single alarm
    near certain (0.7**30 ~ 2e-5 for none lost)."""
    for _ in range(30):  # each would run until the watchdog without the repeats
        with pytest.raises(FileFormatError, match="did not finish within"):
            with time_limit(tmp_path / "log.ulg", "ulog"):
                while True:
                    try:
                        int("1x")
                    except ValueError:
                        pass


def test_a_parser_that_swallows_the_first_alarm_is_stopped_by_the_next(tmp_path):
    swallowed = 0
    with pytest.raises(FileFormatError, match="did not finish within"):
        with time_limit(tmp_path / "log.bin", "dataflash"):
            while True:
                try:
                    while True:
                        time.sleep(0.001)
                except _Expired:  # as a bare except in a parser would, once
                    if swallowed:
                        raise
                    swallowed += 1
    assert swallowed == 1


def test_a_read_that_ends_in_time_is_untouched(tmp_path):
    with time_limit(tmp_path / "log.csv", "csv"):
        total = sum(range(1000))
    assert total == 499500
    time.sleep(2 * LIMIT)  # no alarm arrives later either


def test_a_timer_running_before_the_read_is_given_back_less_the_time_the_read_took(tmp_path, monkeypatch):
    monkeypatch.setattr(rumbo.io.bounded, "BASE_SECONDS", 2.0)  # the read below takes 0.2 s
    fired = []
    previous = signal.signal(signal.SIGALRM, lambda signum, frame: fired.append(time.monotonic()))
    try:
        signal.setitimer(signal.ITIMER_REAL, 5.0, 2.0)
        started = time.monotonic()
        with time_limit(tmp_path / "log.csv", "csv"):
            time.sleep(0.2)
        remaining, interval = signal.getitimer(signal.ITIMER_REAL)
        took = time.monotonic() - started
        assert interval == pytest.approx(2.0)
        assert 5.0 - took - 0.05 <= remaining <= 5.0 - 0.2  # less at least the read's 0.2 s, at most what it took
        assert not fired
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
