"""A board on a pseudo-terminal streams Mongoose (and MotionCal) lines into ``rumbo live --port``."""

from __future__ import annotations

import os
import time
import tty

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.io import read_log
from rumbo.io.formats.motioncal import parse_motioncal_line
from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, simulate_recording

pytest.importorskip("serial")


class Board:
    """A pty pair: the test writes to the master, rumbo opens the slave's name."""

    def __init__(self) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)

    def send(self, lines: list[bytes], per_write: int = 25) -> None:
        for start in range(0, len(lines), per_write):  # bursts that split lines, as a UART does
            data = b"".join(lines[start : start + per_write])
            cut = len(data) // 2
            os.write(self.master, data[:cut])
            os.write(self.master, data[cut:])
            time.sleep(0.005)

    def read(self) -> bytes:
        os.set_blocking(self.master, False)
        try:
            return os.read(self.master, 4096)
        except BlockingIOError:
            return b""

    def unplug(self) -> None:
        os.close(self.master)

    def close(self) -> None:
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass


@pytest.fixture
def board():
    board = Board()
    yield board
    board.close()


def _recording(n=3000):
    return simulate_recording(
        SEED_MAGNETOMETER, n=n, attitude="tumble", accelerometer=Accelerometer(noise=0.004, gravity=256.0), seed=11
    )


def test_a_mongoose_board_streams_into_the_page_and_nothing_complete_is_lost(live, board, tmp_path):
    recording = _recording()
    raw = np.column_stack([np.round(recording.accelerometer), np.zeros((3000, 3)), recording.magnetometer]).astype(int)
    lines = [f"!ANG:0.1,0.2,0.3,RAW:,{','.join(map(str, row))}\r\n".encode() for row in raw]
    server = live("--port", board.port, "--format", "mongoose")
    board.send([b"garbage\xff\r\n"] + lines)
    state = server.wait(lambda s: s["status"]["count"] == 3000 and s["fit"].get("count") == 3000, "every line fitted")
    assert state["status"]["source"]["parse_errors"] == 1
    assert state["fit"]["verdict"] == "good" and state["fit"]["coverage"]["fraction"] > 0.9
    board.unplug()  # the board is pulled out: the session stays, waiting for it
    server.wait(lambda s: s["status"]["source"]["state"] == "waiting", "the disconnect")
    log = read_log(server.folder / "session.csv")
    np.testing.assert_array_equal(log.magnetometer, raw[:, 6:9])
    np.testing.assert_array_equal(log.accelerometer, raw[:, 0:3])
    status, saved = server.post("/api/save")
    assert status == 200, saved
    out = tmp_path / "fit.json"
    assert main(["fit", str(server.folder / "session.csv"), "-o", str(out), "--quiet"]) == 0
    assert (server.folder / saved["file"]).read_text() == out.read_text()


def test_a_motioncal_board_gets_its_calibration_sent_back(live, board):
    recording = _recording(2000)
    field_ut = recording.magnetometer / 9.2  # the simulated counts (9.2 counts/µT) in µT
    words = np.column_stack(
        [np.round(recording.accelerometer / 256.0 * 8192), np.zeros((2000, 3)), np.round(field_ut * 10)]
    ).astype(int)
    lines = [f"Raw:{','.join(map(str, row))}\r\n".encode() for row in words]
    assert parse_motioncal_line(lines[0].decode()).magnetometer == tuple(words[0, 6:9] / 10)
    server = live("--port", board.port, "--format", "motioncal")
    board.send(lines)
    state = server.wait(lambda s: s["fit"].get("count") == 2000, "every line fitted")
    assert state["hello"]["can_send"] and state["hello"]["units"] == ["uT", "g"]
    assert state["fit"]["calibration"]["raw_units"] == "uT"
    assert state["hello"]["command"].endswith("--units uT --accelerometer-units g")
    status, reply = server.post("/api/send")
    assert status == 200 and reply["bytes"] == 68
    deadline, packet = time.monotonic() + 10, b""
    while len(packet) < 68 and time.monotonic() < deadline:
        packet += board.read()
        time.sleep(0.01)
    from rumbo.export.nxp import crc16

    assert packet[:2] == bytes([117, 84]) and int.from_bytes(packet[66:68], "little") == crc16(packet[:66])
