"""The same options wherever they apply: ``-q`` on every command, ``rumbo fit``'s reading options
on every command that reads a log (``live --replay`` and ``batch`` included), and taking effect there."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from rumbo.cli import build_parser, main
from rumbo.cli.commands import COMMANDS
from rumbo.io import write_delimited
from rumbo.model import Calibration
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording

SENSOR = Magnetometer(hard_iron=(33.0, -120.0, 5.0), scale=(1.0, 1.04, 0.9), gain=9.2, noise=1.0)
G = 9.80665
#: The reading options of rumbo fit (add_log_arguments), by destination.
READING = {
    "columns", "log_format", "log_units", "log_accelerometer_units", "log_gyroscope_units", "log_body_frame",
    "log_skip_rows", "log_header_rows", "log_select", "log_exclude", "log_drop_repeats", "log_topic",
    "log_imu_topic", "log_instance",
}  # fmt: skip


def subparser(name: str) -> argparse.ArgumentParser:
    parser = build_parser(name)
    (action,) = (a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices[name]


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_command_takes_quiet(name):
    options = subparser(name)._option_string_actions
    assert options["-q"] is options["--quiet"] and options["-q"].dest == "quiet"


#: Every command that reads a log (issue 26: the same reading options, from one definition).
READERS = ["apply", "compare", "heading", "evaluate", "report", "live", "batch", "inspect"]


@pytest.mark.parametrize("name", READERS)
def test_every_command_that_reads_a_log_takes_the_reading_options_of_fit(name):
    fit = {a.dest: a for a in subparser("fit")._actions if a.dest in READING}
    other = {a.dest: a for a in subparser(name)._actions if a.dest in READING}
    assert fit.keys() == other.keys() == READING
    for dest, action in fit.items():
        assert (other[dest].help, other[dest].choices, other[dest].type) == (action.help, action.choices, action.type)
        if dest != "log_format" or name != "live":  # live's --format is the board's line format
            assert set(action.option_strings) <= set(other[dest].option_strings), dest


@pytest.fixture
def flu_log(tmp_path):
    """A log in FLU (x forward, y left, z up) with the accelerometer in m/s²."""
    rec = simulate_recording(SENSOR, n=400, attitude="tumble", accelerometer=Accelerometer(noise=0.002), seed=5)
    flip = np.array([1.0, -1.0, -1.0])  # FRD -> FLU
    m, a = rec.magnetometer * flip, rec.accelerometer * flip * G
    path = tmp_path / "flu.csv"
    columns = {"t": np.arange(len(m)) / 50.0}
    columns.update({f"m{axis}": m[:, i] for i, axis in enumerate("xyz")})
    columns.update({f"a{axis}": a[:, i] for i, axis in enumerate("xyz")})
    write_delimited(path, columns)
    return path, rec


def test_live_replay_reads_its_log_in_the_given_frame_and_unit(flu_log):
    from rumbo.cli import live

    path, rec = flu_log
    words = ["live", "--replay", str(path), "--body-frame", "flu", "--accelerometer-units", "m/s2", "--units", "uT"]
    args = build_parser("live").parse_args(words)
    log = live._source(args).log
    np.testing.assert_allclose(log.accelerometer, rec.accelerometer, atol=1e-9)
    np.testing.assert_allclose(log.magnetometer, rec.magnetometer, atol=1e-6)
    assert log.magnetometer_units == "uT"
    plain = live._source(build_parser("live").parse_args(["live", "--replay", str(path)])).log
    assert not np.allclose(plain.accelerometer, rec.accelerometer, atol=0.1)  # the old silent reading
    # --log-units stays the same option as --units, --log-format is the log's --format
    args = build_parser("live").parse_args(["live", "--replay", str(path), "--log-units", "uT", "--log-format", "csv"])
    assert (args.log_units, args.log_format, args.line_format) == ("uT", "csv", "mongoose")


@pytest.mark.parametrize("source", [["--simulate"], ["--port", "/dev/null"]])
def test_live_refuses_reading_options_without_a_replay(source, capsys):
    assert main(["live", *source, "--body-frame", "flu", "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert err == "rumbo: error: --body-frame reads the log of --replay; drop it with --port or --simulate\n"


def test_batch_reads_its_logs_in_the_given_frame_and_unit(flu_log, tmp_path, capsys):
    pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    path, _ = flu_log
    offsets = {}
    for name, options in {"plain": [], "flu": ["--body-frame", "flu", "--accelerometer-units", "m/s2"]}.items():
        out = tmp_path / f"{name}.parquet"
        assert main(["batch", str(path), "-o", str(out), "--workers", "0", "-q", *options]) == 0
        (row,) = pq.read_table(out).to_pylist()
        assert not row.get("error"), row
        offsets[name] = np.array([row[f"hard_iron_offset_{axis}"] for axis in "xyz"])
    capsys.readouterr()
    np.testing.assert_allclose(offsets["plain"], np.array(SENSOR.hard_iron) * [1, -1, -1], atol=2.0)
    np.testing.assert_allclose(offsets["flu"], SENSOR.hard_iron, atol=2.0)


def test_quiet_silences_the_notes_of_every_command(tmp_path, capsys):
    rec = simulate_recording(SENSOR, n=400, attitude="tumble", seed=5)
    log = tmp_path / "log.txt"
    write_delimited(log, {f"m{axis}": rec.magnetometer[:, i] for i, axis in enumerate("xyz")})
    log.write_text("# a comment\nrecorded by hand\n" + log.read_text())  # lines the reader skips, with a note
    cal = tmp_path / "cal.json"
    assert main(["fit", str(log), "-o", str(cal), "-q"]) == 0
    turn = np.array([[1.0, 0.2, 0.0], [-0.2, 1.0, 0.0], [0.0, 0.0, 1.0]])  # a rotation PX4's matrix cannot hold
    rotated = Calibration([0.0, 0.0, 0.0], turn, units="uT", raw_units="uT")
    rotated_path = tmp_path / "rotated.json"
    rotated.save(rotated_path)
    capsys.readouterr()
    for argv in (
        ["apply", cal, log],
        ["compare", cal, cal, log],
        ["heading", log, "--calibration", cal],
        ["export", rotated_path, "--format", "px4"],
    ):
        argv = [str(word) for word in argv]
        main(argv)
        assert "rumbo: note:" in capsys.readouterr().err, argv
        main([*argv, "-q"])
        assert "rumbo: note:" not in capsys.readouterr().err, argv
