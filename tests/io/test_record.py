"""``rumbo record`` end to end against a pseudo-terminal that replays a recorded stream."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
import tty

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.io import read_log

pytest.importorskip("serial")

# The replay waits on events, not on the clock: the rows the recorder has flushed. This
# bound only stops a broken test from hanging; the recorder also gets --duration as a net.
HANG_GUARD_S = 20.0
SAFETY_NET = ["--duration", "60"]

# pyserial empties the port's input queue while it opens it, so nothing sent before the
# open has finished is guaranteed to arrive. The replay first sends this marker line until
# one row of it is on disk; the replayed stream follows it.
WARM_UP = b"!ANG:0,0,0,RAW:,7,7,7,7,7,7,7,7,7\r\n"


def _rows(path) -> int:
    return path.read_text().count("\n") - 1 if path.exists() else 0


def _wait(condition) -> None:
    deadline = time.monotonic() + HANG_GUARD_S
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError("the recorder did not read the replayed stream")
        time.sleep(0.005)


class Board:
    """A pty pair: the test writes to the master, rumbo opens the slave's name."""

    def __init__(self) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)

    def warm_up(self, out) -> None:
        deadline = time.monotonic() + HANG_GUARD_S
        while _rows(out) < 1:
            if time.monotonic() > deadline:
                raise TimeoutError("the recorder never opened the port")
            os.write(self.master, WARM_UP)
            time.sleep(0.01)

    def send(self, data: bytes, chunk: int = 37) -> None:
        for start in range(0, len(data), chunk):  # odd chunks split lines, as a UART does
            os.write(self.master, data[start : start + chunk])

    def unplug(self) -> None:
        os.close(self.master)

    def close(self) -> None:
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass


def _stream(rng, n):
    rows = rng.integers(-500, 500, size=(n, 9))
    lines = [f"!ANG:0.1,0.2,0.3,RAW:,{','.join(str(v) for v in row)},***\r\n".encode() for row in rows]
    return rows, lines


def _last_row_is(out, row) -> bool:
    text = out.read_text() if out.exists() else ""
    last = text.rstrip("\n").rsplit("\n", 1)[-1].split(",")
    return len(last) > 4 and [float(v) for v in last[1:4]] == [float(v) for v in row[6:9]]


def _replayed(out, n):
    """The rows after the warm-up lines, which must all be the marker."""
    log = read_log(out)
    marker = (log.magnetometer == 7).all(axis=1)
    warm = int(np.argmin(marker)) if not marker.all() else len(marker)
    assert warm >= 1 and marker[:warm].all() and not marker[warm:].any()
    assert len(log) - warm == n
    return log, warm


def test_replay_with_garbage_partial_lines_and_disconnect(tmp_path, rng, capsys):
    rows, lines = _stream(rng, 120)
    noise = [b"\x00\xff\xfe garbage \x81\r\n", b"!ANG:1,2,3,RAW:,4,5\r\n", b"\xaa" * 10 + b"\r\n"]
    data = b"".join(lines[:40] + noise + lines[40:] + [b"!ANG:1,2,3,RAW:,1,2,3"])  # last line cut by the unplug
    board = Board()
    out = tmp_path / "session.csv"

    def replay():
        try:
            board.warm_up(out)
            board.send(data)
            _wait(lambda: _last_row_is(out, rows[-1]))  # everything complete is on disk
        finally:
            board.unplug()  # pull the plug

    feeder = threading.Thread(target=replay)
    feeder.start()
    try:
        status = main(["record", "--port", board.port, "--format", "mongoose", "-o", str(out), *SAFETY_NET])
    finally:
        feeder.join()
        board.close()
    assert status == 0
    captured = capsys.readouterr()
    log, warm = _replayed(out, 120)
    assert f"recorded {warm + 120} samples" in captured.out and "the port disconnected" in captured.out
    # the three bad lines, plus at most one warm-up line cut by the flush at open
    assert int(re.search(r"(\d+) lines skipped", captured.out).group(1)) in (3, 4)
    np.testing.assert_array_equal(log.magnetometer[warm:], rows[:, 6:9])
    np.testing.assert_array_equal(log.accelerometer[warm:], rows[:, 0:3])
    assert np.all(np.diff(log.time) >= 0)


def test_noise_is_one_error_and_no_file(tmp_path, capsys):
    board = Board()
    out = tmp_path / "session.csv"
    noise = bytes(np.random.default_rng(3).integers(0, 256, size=(400, 30), dtype=np.uint8).ravel())
    noise = b"\n".join(noise[i : i + 30] for i in range(0, len(noise), 30))  # random bytes in lines
    stop = threading.Event()

    def replay():
        os.set_blocking(board.master, False)  # once rumbo gives up nobody reads: never block
        while not stop.is_set():  # a board that never stops talking nonsense
            try:
                board.send(noise, 1000)
            except BlockingIOError:
                time.sleep(0.01)

    feeder = threading.Thread(target=replay)
    feeder.start()
    try:
        status = main(["record", "--port", board.port, "--format", "uquad", "-o", str(out), "--quiet"])
    finally:
        stop.set()
        feeder.join()
        board.close()
    assert status == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("rumbo: error:") and "check --format and --baud" in err
    assert not out.exists()


def test_existing_output_and_missing_port(tmp_path, capsys):
    out = tmp_path / "session.csv"
    out.write_text("precious\n")
    board = Board()
    try:
        assert main(["record", "--port", board.port, "-o", str(out)]) == 2
    finally:
        board.close()
    assert out.read_text() == "precious\n"
    assert main(["record", "--port", str(tmp_path / "ttyNOPE"), "-o", str(tmp_path / "new.csv")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "already exists" in err[0] and "cannot open serial port" in err[1]


def test_ctrl_c_keeps_every_complete_line(tmp_path, rng):
    rows, lines = _stream(rng, 50)
    board = Board()
    out = tmp_path / "session.csv"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "rumbo.cli",
            "record",
            "--port",
            board.port,
            "--format",
            "mongoose",
            "-o",
            str(out),
            *SAFETY_NET,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )
    try:
        board.warm_up(out)
        board.send(b"".join(lines) + b"!ANG:0,0,0,RAW:,1,2")  # a partial line when Ctrl-C comes
        _wait(lambda: _last_row_is(out, rows[-1]))  # every complete line is flushed before Ctrl-C
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=HANG_GUARD_S)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
        board.close()
    assert process.returncode == 0, stderr
    log, warm = _replayed(out, 50)
    assert b"stopped (Ctrl-C)" in stdout and f"recorded {warm + 50} samples".encode() in stdout
    assert b"recording: samples" in stderr  # the progress line
    np.testing.assert_array_equal(log.magnetometer[warm:], rows[:, 6:9])
