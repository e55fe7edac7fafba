"""Error messages come out whole: one line (wrapped on a narrow terminal), never cut before their advice."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.cli.commands import error_text
from rumbo.data import demo_path
from rumbo.errors import one_line, whole_line
from rumbo.io import read_log, write_delimited
from rumbo.model import Calibration


def error_of(argv: list[str], capsys) -> str:
    assert main([str(word) for word in argv]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("rumbo: error: ") and captured.err.count("\n") == 1, captured.err
    assert "Traceback" not in captured.err and captured.out == ""
    return captured.err


@pytest.fixture
def flat_log(tmp_path) -> Path:
    """The bundled sweep with an accelerometer that never tilts: gravity cannot align it."""
    log = read_log(demo_path("sweep"))
    rng = np.random.default_rng(0)
    gravity = np.tile([0.0, 0.0, -1.0], (len(log.time), 1)) + rng.normal(0.0, 0.002, (len(log.time), 3))
    path = tmp_path / "flat.csv"
    write_delimited(
        path,
        {
            "t": log.time,
            **{f"m{axis}": log.magnetometer[:, i] for i, axis in enumerate("xyz")},
            **{f"a{axis}": gravity[:, i] for i, axis in enumerate("xyz")},
        },
    )
    return path


def test_the_alignment_refusal_keeps_its_advice(flat_log, capsys):
    err = error_of(["fit", flat_log, "--align", "gravity", "--max-rate-dps", "0", "-q"], capsys)
    assert len(err) > 300  # what the old cut at 300 characters turned into '(--align po…'
    assert "or align to known poses (--align poses LOG2)" in err and "…" not in err
    assert err.rstrip().endswith("give --align auto to apply the alignment only when it helps")


def test_the_counts_export_refusal_keeps_its_advice(tmp_path, capsys):
    path = tmp_path / "counts.json"
    Calibration([1.0, 2.0, 3.0], np.eye(3)).save(path)
    err = error_of(["export", path, "--format", "px4"], capsys)
    assert len(err) > 300 and "…" not in err
    assert "--units counts:SIZE with the sensor's datasheet sensitivity (e.g. counts:0.15uT" in err
    assert err.rstrip().endswith("or with --units uT if the log is already in a field unit")


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_long_message_wraps_on_a_terminal_and_stays_whole(monkeypatch):
    monkeypatch.setenv("COLUMNS", "61")
    message = "the quasi-static samples tilt by only 0.2 deg RMS; " * 6 + "align to known poses (--align poses LOG2)"
    text = error_text("rumbo: error: ", message, Terminal())
    lines = text.splitlines()
    assert len(lines) > 1 and all(len(line) <= 60 for line in lines)
    assert lines[0].startswith("rumbo: error: ") and all(line.startswith("  ") for line in lines[1:])
    assert " ".join(line.strip() for line in lines) == "rumbo: error: " + message.strip()
    # not a terminal (a pipe, a log file, a test): the same message on one line
    assert error_text("rumbo: error: ", message, io.StringIO()) == f"rumbo: error: {message}\n"


def test_a_word_longer_than_the_terminal_is_not_broken(monkeypatch):
    monkeypatch.setenv("COLUMNS", "50")
    path = "/data/" + "x" * 80 + ".ulg"
    text = error_text("rumbo: error: ", f"{path} is not a readable ULog file; check --format", Terminal())
    assert path in text.split()


def test_only_third_party_text_is_cut():
    dump = "unpack requires a buffer of 16 bytes\n" + "\x00\x01" * 400
    assert len(one_line(dump)) == 300 and one_line(dump).endswith("…") and "\n" not in one_line(dump)
    ours = "tilt the board (nose up and down, each side down) while recording; " * 10
    assert whole_line(ours) == ours.strip()
