"""``rumbo record`` end to end against a pseudo-terminal that replays a recorded stream."""

from __future__ import annotations

import os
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

# The replay waits on events, not on the clock: the port being open (its file descriptor in
# /proc) and the rows the recorder has flushed. This bound only stops a broken test from
# hanging forever.
HANG_GUARD_S = 20.0


def _opened(pid: int, port: str) -> int:
    folder = f"/proc/{pid}/fd"
    count = 0
    for name in os.listdir(folder):
        try:
            count += os.readlink(os.path.join(folder, name)) == port
        except OSError:
            pass
    return count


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

    def wait_opened(self, pid: int | None = None) -> None:
        # pyserial flushes the input queue when it opens the port, so write only once the
        # recorder holds the port open (in this process the test's own slave fd counts once).
        if pid is None:
            _wait(lambda: _opened(os.getpid(), self.port) >= 2)
        else:
            _wait(lambda: _opened(pid, self.port) >= 1)

    def send(self, data: bytes, chunk: int = 37) -> None:
        for start in range(0, len(data), chunk):  # odd chunks split lines, as a UART does
            os.write(self.master, data[start:start + chunk])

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


def test_replay_with_garbage_partial_lines_and_disconnect(tmp_path, rng, capsys):
    rows, lines = _stream(rng, 120)
    noise = [b"\x00\xff\xfe garbage \x81\r\n", b"!ANG:1,2,3,RAW:,4,5\r\n", b"\xaa" * 10 + b"\r\n"]
    data = b"".join(lines[:40] + noise + lines[40:] + [b"!ANG:1,2,3,RAW:,1,2,3"])  # last line cut by the unplug
    board = Board()
    out = tmp_path / "session.csv"

    def replay():
        board.wait_opened()
        board.send(data)
        _wait(lambda: _rows(out) == 120)  # everything complete is on disk: now pull the plug
        board.unplug()

    feeder = threading.Thread(target=replay)
    feeder.start()
    try:
        status = main(["record", "--port", board.port, "--format", "mongoose", "-o", str(out)])
    finally:
        feeder.join()
        board.close()
    assert status == 0
    captured = capsys.readouterr()
    assert "recorded 120 samples" in captured.out and "the port disconnected" in captured.out
    assert "3 lines skipped" in captured.out
    log = read_log(out)  # the capture is a CSV rumbo reads back
    np.testing.assert_array_equal(log.magnetometer, rows[:, 6:9])
    np.testing.assert_array_equal(log.accelerometer, rows[:, 0:3])
    assert np.all(np.diff(log.time) >= 0)


def test_noise_is_one_error_and_no_file(tmp_path, capsys):
    board = Board()
    out = tmp_path / "session.csv"
    noise = bytes(np.random.default_rng(3).integers(0, 256, size=(400, 30), dtype=np.uint8).ravel())
    noise = b"\n".join(noise[i:i + 30] for i in range(0, len(noise), 30))  # random bytes in lines
    stop = threading.Event()

    def replay():
        board.wait_opened()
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
        [sys.executable, "-m", "rumbo.cli", "record", "--port", board.port, "--format", "mongoose", "-o", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
    )
    try:
        board.wait_opened(process.pid)
        board.send(b"".join(lines) + b"!ANG:0,0,0,RAW:,1,2")  # a partial line when Ctrl-C comes
        _wait(lambda: _rows(out) == 50)  # every complete line is flushed before Ctrl-C
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=HANG_GUARD_S)
    finally:
        if process.poll() is None:
            process.kill()
        board.close()
    assert process.returncode == 0, stderr
    assert b"stopped (Ctrl-C)" in stdout and b"recorded 50 samples" in stdout
    assert b"recording: samples" in stderr  # the progress line
    np.testing.assert_array_equal(read_log(out).magnetometer, rows[:, 6:9])
