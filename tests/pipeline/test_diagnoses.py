"""Honest uncertainty for the identity and diagnoses that follow the data (issue 25, items 4
and 5a, 5d, 5e; 5b and 5c are in test_refusals.py). Every log is made here."""

from __future__ import annotations

import json
import re
import types

import numpy as np
import pytest

from rumbo.assess.trust import _safer_warning
from rumbo.cli import main
from rumbo.io import SensorLog, read_log, write_delimited
from rumbo.pipeline import Settings, calibrate
from rumbo.sim import Magnetometer, simulate_recording


@pytest.fixture(scope="module")
def factory_calibrated(tmp_path_factory):
    """A sensor with no offset or gain error (factory-calibrated), turned as a vehicle turns:
    --method auto keeps the identity."""
    recording = simulate_recording(Magnetometer(noise=0.3), n=300, attitude="flight", seed=2)
    path = tmp_path_factory.mktemp("identity") / "factory.csv"
    m = recording.magnetometer
    write_delimited(path, {"time": recording.time, "mx": m[:, 0], "my": m[:, 1], "mz": m[:, 2]})
    return path


def test_the_identity_that_auto_keeps_gets_no_heading_error_of_zero(factory_calibrated, tmp_path, capsys):
    argv = ["fit", str(factory_calibrated), "--units", "uT", "--method", "auto", "--inclination", "-40"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "identity/scale" in text
    heading = next(line for line in text.splitlines() if line.startswith("heading error"))
    assert "not estimated" in heading and "0.00 deg" not in heading
    assert main([*argv, "--json"]) == 0
    uncertainty = json.loads(capsys.readouterr().out)["quality"]["uncertainty"]
    assert uncertainty["heading_error_deg"] is None and uncertainty["heading_error_95_deg"] is None
    assert "not estimated" in uncertainty["withheld"]
    report = tmp_path / "report.html"
    assert main(["report", str(factory_calibrated), "--units", "uT", "--method", "auto", "-o", str(report)]) == 0
    row = re.search(r"heading error</td><td[^>]*>([^<]*)<", report.read_text())
    assert row is not None and "not estimated" in row.group(1) and "0.00 deg" not in row.group(1)


def test_the_identity_auto_kept_is_not_told_to_refit_or_to_use_auto():
    # An offset of half the field on a vehicle's coverage: auto keeps the identity (no model
    # fitted on these samples is trustworthy), and the advice must follow that.
    rng = np.random.default_rng(0)
    recording = simulate_recording(Magnetometer(hard_iron=(20.0, 0.0, 0.0), noise=0.3), n=60, attitude="flight", seed=4)
    log = SensorLog(recording.magnetometer[::2] + rng.normal(0, 0.1, (30, 3)), time=recording.time[::2], source="x")
    result = calibrate(log, Settings(method="auto"))
    if result.calibration.method.split("/")[0] != "identity":
        pytest.skip(f"auto chose {result.calibration.method} here; the advice below is the identity's")
    warnings = " ".join(result.quality.warnings)
    assert "refit on them" not in warnings
    assert "--method auto)" not in warnings and "or use --method" not in warnings
    assert "a identity" not in warnings


def test_advice_never_proposes_what_was_done(factory_calibrated):
    log = read_log(factory_calibrated, units="uT")
    chosen = calibrate(log, Settings(method="auto"))
    warnings = " ".join(chosen.quality.warnings)
    assert "refit on them" not in warnings and "or use --method" not in warnings
    sphere = calibrate(log, Settings(method="sphere"))
    assert "(--method sphere) is safer" not in " ".join(sphere.quality.warnings)


def test_the_article_follows_the_model_name():
    safer = types.SimpleNamespace(label="identity", method="identity", known_radius=None, reason="held-out error")
    assert _safer_warning(safer, "ellipsoid")[1].startswith("for this data an identity fit is safer")
    safer.label = "sphere"
    assert _safer_warning(safer, "ellipsoid")[1].startswith("for this data a sphere fit")


def test_heading_on_a_dataflash_log_is_not_advised_an_option_it_refuses(tmp_path, capsys):
    pytest.importorskip("pymavlink")
    from support.dataflash_writer import write_text

    rng = np.random.default_rng(0)
    d = rng.normal(size=(300, 3))
    field = 230.0 * d / np.linalg.norm(d, axis=1, keepdims=True) + [50.0, -20.0, 10.0]  # mG
    stamps = [int(1e6 + i * 20_000) for i in range(300)]
    path = tmp_path / "compass.log"
    write_text(path, [("MAG", [t, 0, *map(int, np.round(f)), 0, 0, 0, 0, 0, 0, 1, t]) for t, f in zip(stamps, field)])
    calibration = tmp_path / "cal.json"
    assert main(["fit", str(path), "-q", "-o", str(calibration)]) == 0
    capsys.readouterr()
    assert main(["heading", str(path), "--calibration", str(calibration)]) == 2
    error = capsys.readouterr().err.splitlines()[-1]
    assert error.startswith("rumbo: error: ") and "no accelerometer" in error
    assert "--columns" not in error
    # A CSV log is advised --columns, which applies to it.
    csv = tmp_path / "compass.csv"
    write_delimited(csv, {"mx": field[:, 0], "my": field[:, 1], "mz": field[:, 2]})
    assert main(["heading", str(csv), "--calibration", str(calibration), "--units", "mgauss"]) == 2
    assert "--columns ax=" in capsys.readouterr().err


@pytest.mark.parametrize(("offset", "noted"), [(1e-6, False), (0.004, False), (1.5, True)])
def test_a_board_offset_below_a_hundredth_of_a_degree_is_no_rotation(offset, noted, tmp_path):
    pytest.importorskip("pyulog")
    from support.flight_support import simulate_flight
    from support.ulog_writer import INFO, flight_topics, write_ulog

    path = tmp_path / "flight.ulg"
    write_ulog(path, flight_topics(simulate_flight(2.0)), parameters={"SENS_BOARD_X_OFF": offset}, info=INFO)
    notes = " ".join(read_log(path).notes)
    assert ("board is rotated" in notes) is noted
    if noted:
        assert "SENS_BOARD_X_OFF = 1.50" in notes
