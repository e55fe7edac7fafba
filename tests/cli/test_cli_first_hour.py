"""A new user's first hour (issue 14, items 5-8 and 10): units between a calibration and a log,
--strict, acting on the warnings, accelerometer calibrations, one rule for outputs, -q."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rumbo.cli import POOR_VERDICT_STATUS, main
from rumbo.errors import InputError
from rumbo.fit import EllipsoidCalibrator, SphereCalibrator
from rumbo.io import read_log, with_units, write_delimited
from rumbo.model import Calibration
from rumbo.pipeline import judge
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording


def run(argv, capsys):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture
def recording():
    """A tumbled board in µT (gain 1) with an accelerometer in g."""
    return simulate_recording(
        Magnetometer(hard_iron=[12.0, -7.0, 3.0], scale=[1.05, 0.97, 1.0], noise=0.05),
        n=1500,
        attitude="tumble",
        accelerometer=Accelerometer(noise=0.002),
        seed=14,
    )


def _write(path, magnetometer, accelerometer=None, time=None):
    columns = {} if time is None else {"t": time}
    columns.update({"mx": magnetometer[:, 0], "my": magnetometer[:, 1], "mz": magnetometer[:, 2]})
    if accelerometer is not None:
        columns.update({"ax": accelerometer[:, 0], "ay": accelerometer[:, 1], "az": accelerometer[:, 2]})
    write_delimited(path, columns)
    return path


# ---------------------------------------------------------------- item 5: units
def test_an_nt_calibration_on_a_microtesla_log_is_converted(tmp_path, recording, capsys):
    in_nt = _write(tmp_path / "nt.csv", recording.magnetometer * 1000.0)
    in_ut = _write(tmp_path / "ut.csv", recording.magnetometer, recording.accelerometer)
    cal = tmp_path / "cal.json"
    assert run(["fit", in_nt, "--units", "nT", "-o", cal, "--quiet"], capsys)[0] == 0
    status, out, err = run(["apply", cal, in_ut, "--units", "uT"], capsys)
    assert status == 0 and "converted from uT to nT" in err
    calibrated = np.loadtxt(out.splitlines()[1:], delimiter=",")[:, 0:3]
    assert np.median(np.linalg.norm(calibrated, axis=1)) == pytest.approx(1.0, abs=0.01)  # not 0.001


def test_a_microtesla_calibration_on_counts_is_refused(tmp_path, recording, capsys):
    log = _write(tmp_path / "log.csv", recording.magnetometer, recording.accelerometer)
    cal = tmp_path / "cal.json"
    assert run(["fit", log, "--units", "uT", "-o", cal, "--quiet"], capsys)[0] == 0
    for command in (
        ["apply", cal, log],
        ["heading", log, "--calibration", cal],
        ["evaluate", log, "--calibration", cal],
    ):
        status, out, err = run(command, capsys)
        assert status == 2 and "the log's unit is not known (counts): declare it with --units uT" in err, command
        assert out == ""
    counts = tmp_path / "counts.json"
    assert run(["fit", log, "-o", counts, "--quiet"], capsys)[0] == 0
    status, _, err = run(["apply", counts, log, "--units", "uT"], capsys)
    assert status == 2 and "fitted on counts of unknown size" in err


def test_the_python_api_keeps_a_log_s_units(tmp_path, recording):
    log = read_log(_write(tmp_path / "log.csv", recording.magnetometer), units="uT")
    assert EllipsoidCalibrator().fit(log).calibration_.raw_units == "uT"
    assert SphereCalibrator().fit(log).calibration_.raw_units == "uT"
    counts = read_log(tmp_path / "log.csv", units="counts:0.15uT")
    assert EllipsoidCalibrator().fit(counts).calibration_.raw_sensitivity.per_count == 0.15
    with pytest.raises(InputError, match="raw_units is 'nT'"):
        EllipsoidCalibrator(raw_units="nT").fit(log)
    nanotesla = Calibration(np.zeros(3), np.eye(3) / 1000.0, raw_units="nT")
    result = judge(log, nanotesla)  # the µT log put in nT first
    assert result.notes and "converted from uT to nT" in result.notes[0]
    same = judge(with_units(log, "nT"), nanotesla)
    assert result.quality.sphere.radius == pytest.approx(same.quality.sphere.radius, rel=1e-12)


# ---------------------------------------------------------------- item 6: --strict
def test_strict_exits_3_on_a_poor_verdict(tmp_path, capsys):
    noisy = simulate_recording(Magnetometer(hard_iron=[30.0, 0.0, 0.0], noise=8.0), n=600, attitude="tumble", seed=2)
    log = _write(tmp_path / "noisy.csv", noisy.magnetometer * 10.0)
    cal = tmp_path / "cal.json"
    status, out, _ = run(["fit", log, "--strict", "-o", cal], capsys)
    assert "verdict           poor" in out and status == POOR_VERDICT_STATUS == 3
    assert cal.exists()  # the calibration is still written
    assert run(["fit", log], capsys)[0] == 0  # without --strict a poor verdict is not an error
    status, out, _ = run(["report", log, "--strict", "-o", tmp_path / "r.html"], capsys)
    assert status == 3 and "verdict           poor" in out


def test_strict_exits_0_on_a_good_fit(tmp_path, recording, capsys):
    log = _write(tmp_path / "log.csv", recording.magnetometer)
    status, out, _ = run(["fit", log, "--strict"], capsys)
    assert status == 0 and "verdict           good" in out


# ---------------------------------------------------------------- item 7: acting on the advice
def test_exclude_what_the_warning_names(tmp_path, recording, capsys):
    disturbed = recording.magnetometer.copy()
    disturbed[600:700] *= 1.4  # a magnet near the sensor for 100 samples
    log = _write(tmp_path / "log.csv", disturbed, time=recording.time)
    status, out, _ = run(["fit", log, "--robust"], capsys)  # the robust fit finds the segment's ends
    warning = next(line for line in out.splitlines() if "--exclude" in line)
    advised = warning.split("--exclude ")[1].split()[0].rstrip(";,")
    start, stop = (int(v) for v in advised.split(":"))
    assert abs(start - 600) <= 3 and abs(stop - 699) <= 3
    status, out, err = run(["fit", log, "--exclude", advised], capsys)
    assert "--exclude" not in out and "left out" in err and "verdict           good" in out
    seconds = f"{recording.time[600]:.3f}s:{recording.time[699]:.3f}s"
    status, out_time, _ = run(["fit", log, "--exclude", seconds, "--quiet"], capsys)
    assert "verdict           good" in out_time
    status, out, err = run(["fit", log, "--select", "0:599", "--select", "700:"], capsys)
    assert "kept 1400 of 1500 samples" in err and "verdict           good" in out


def test_drop_repeats(tmp_path, recording, capsys):
    held = np.repeat(recording.magnetometer[::2], 2, axis=0)  # a sample-and-hold driver polled twice as fast
    log = _write(tmp_path / "held.csv", held)
    status, out, _ = run(["fit", log], capsys)
    assert "sample-and-hold" in out and "--drop-repeats" in out
    status, out, err = run(["fit", log, "--drop-repeats"], capsys)
    assert "dropped 750 samples that repeat" in err and "sample-and-hold" not in out
    assert run(["fit", log, "--exclude", "10:5"], capsys)[0] == 2


# ---------------------------------------------------------------- item 8: accelerometer calibrations
def test_an_accelerometer_calibration_end_to_end(tmp_path, capsys):
    rng = np.random.default_rng(8)
    directions = rng.normal(size=(400, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    counts = directions * [256.0, 250.0, 262.0] + [12.0, -30.0, 8.0] + rng.normal(0.0, 1.0, (400, 3))
    counts[100:140] *= 1.2  # the board was shaken for a moment
    path = tmp_path / "acc.csv"
    write_delimited(path, {"ax": counts[:, 0], "ay": counts[:, 1], "az": counts[:, 2]})
    cal = tmp_path / "acc.json"
    status, out, err = run(["fit", path, "--sensor", "accelerometer", "-o", cal], capsys)
    assert status == 0
    text = (out + err).lower()
    assert "iron" not in text and "magnet" not in text and "heading error" not in text
    assert "b (offset)" in text and "gravity" in text
    assert json.loads(cal.read_text())["sensor"] == "accelerometer"
    status, out, _ = run(["apply", cal, path], capsys)
    calibrated = np.loadtxt(out.splitlines()[1:], delimiter=",")
    assert out.splitlines()[0] == "ax (g),ay (g),az (g)"  # the calibrated columns name their unit
    # 1 g, but for the shaken tenth of the samples, which pulls the fit by a few percent
    assert np.median(np.linalg.norm(calibrated, axis=1)) == pytest.approx(1.0, abs=0.03)


# ---------------------------------------------------------------- item 10: one rule for outputs, -q
def test_an_existing_output_is_replaced_only_with_force(tmp_path, recording, capsys):
    log = _write(tmp_path / "log.csv", recording.magnetometer)
    cal = tmp_path / "cal.json"
    cal.write_text("my flashed calibration\n")
    commands = {
        "fit": ["fit", log, "-o", cal],
        "export": ["export", tmp_path / "good.json", "--format", "json", "-o", cal],
        "apply": ["apply", tmp_path / "good.json", log, "-o", cal],
        "simulate": ["simulate", "--samples", "20", "-o", cal],
    }
    assert run(["fit", log, "-o", tmp_path / "good.json", "--quiet"], capsys)[0] == 0
    for name, command in commands.items():
        status, _, err = run(command, capsys)
        assert status == 2 and "already exists; give --force" in err, name
        assert cal.read_text() == "my flashed calibration\n", name
    for name, command in commands.items():
        assert run([*command, "--force"], capsys)[0] == 0, name
    report = tmp_path / "report.html"
    report.write_text("old")
    assert run(["report", log, "-o", report, "--quiet"], capsys)[0] == 2 and report.read_text() == "old"


def test_demo_refuses_to_replace_its_outputs(tmp_path, capsys):
    folder = tmp_path / "demo"
    folder.mkdir()
    (folder / "summary.txt").write_text("earlier run")
    status, _, err = run(["demo", "--output-dir", folder, "--quiet"], capsys)
    assert status == 2 and "summary.txt already exists" in err


def test_quiet_silences_notes_not_warnings(tmp_path, capsys):
    log = tmp_path / "log.txt"
    log.write_text(
        "# a comment\nrecorded by hand\nmx,my,mz\n"
        + "\n".join(f"{np.cos(k)},{np.sin(k)},{np.cos(3 * k)}" for k in range(60))
    )
    status, _, err = run(["fit", log], capsys)
    assert "rumbo: note:" in err
    status, _, err = run(["fit", log, "--quiet"], capsys)
    assert "rumbo: note:" not in err


def test_remove_bias_keeps_errors_within_180(tmp_path, capsys):
    n = 200
    yaw = np.linspace(-179.0, 179.0, n)
    field = np.column_stack([20.0 * np.cos(np.radians(yaw)), -20.0 * np.sin(np.radians(yaw)), np.full(n, 30.0)])
    reference = np.where(np.arange(n) % 2, yaw + 170.0, yaw - 170.0)  # errors of ±170°: a bias near 0
    columns = {"mx": field[:, 0], "my": field[:, 1], "mz": field[:, 2], "ax": np.zeros(n), "ay": np.zeros(n)}
    columns.update({"az": -np.ones(n), "yaw_deg": reference})
    path = tmp_path / "log.csv"
    write_delimited(path, columns)
    cal = tmp_path / "cal.json"
    Calibration(np.zeros(3), np.eye(3)).save(cal)
    status, out, _ = run(["evaluate", path, "--calibration", cal, "--remove-bias", "--json"], capsys)
    assert status == 0
    assert json.loads(out)["angles"]["yaw"]["max_abs_deg"] <= 180.0


def test_report_and_evaluate_take_broad_s_reference_orientation(shared_data, tmp_path, capsys):
    trial = shared_data("broad", "02_undisturbed_slow_rotation_B.hdf5")
    report = tmp_path / "report.html"
    status, _, err = run(["report", trial, "--select", "20000:30000", "-o", report], capsys)
    assert status == 0 and "reference attitude from its reference orientation" in err
    assert "<h2>Against the reference orientations</h2>" in report.read_text()
    other = tmp_path / "r2.html"
    status, _, err = run(["report", trial, "--reference", trial, "--select", "20000:30000", "-o", other], capsys)
    assert status == 0 and "<h2>Against the reference orientations</h2>" in other.read_text()


def test_folders_and_binary_files_say_what_they_are(shared_data, tmp_path, capsys):
    empty = tmp_path / "bag"
    empty.mkdir()
    status, _, err = run(["fit", empty], capsys)
    assert status == 2 and "is a folder and is empty" in err and "damaged" not in err
    trial = shared_data("broad", "02_undisturbed_slow_rotation_B.hdf5")
    status, _, err = run(["fit", trial, "--format", "csv"], capsys)
    assert status == 2 and "looks like an HDF5 file" in err and "--format hdf5" in err
