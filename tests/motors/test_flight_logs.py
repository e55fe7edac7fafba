"""Issue 19's "done when": ``rumbo fit LOG --compensate current`` on an ArduPilot DataFlash
log (MAG, BAT, a current of 0–40 A while the vehicle turns) and on a PX4 ULog recovers the
motors' field, and each autopilot's own correction with the exported parameters — written
here from its source — reproduces rumbo's calibrated field on the log's samples, with a
radial spread at the noise's (the true calibration's on the same samples) where the fit
without compensation leaves several times more."""

from __future__ import annotations

import json

import numpy as np
import pytest
from motor_flight import FIELD_PER_AMPERE_GAUSS

from rumbo.cli import main
from rumbo.io import read_log
from rumbo.model import Calibration

pytest.importorskip("pymavlink")
pytest.importorskip("pyulog")
from dataflash_writer import flight_messages, write_bin  # noqa: E402


def _parameters(text: str, separator: str) -> dict[str, float]:
    values = {}
    for line in text.splitlines():
        if line.startswith("#") or not line.strip():
            continue
        fields = line.split(separator)
        name, value = (fields[0], fields[1]) if separator == "," else (fields[2], fields[3])
        values[name] = float(value)
    return values


def _symmetric(diagonal, off_diagonal) -> np.ndarray:
    (a, b, c), (d, e, f) = diagonal, off_diagonal
    return np.array([[a, d, e], [d, b, f], [e, f, c]])


def ardupilot_correction(text: str, raw_mgauss: np.ndarray, current: np.ndarray) -> np.ndarray:
    """AP_Compass_Backend::correct_field: mag += offsets; mag *= scale; mag = mat * mag;
    motor_offset = mot * current (COMPASS_MOTCT 2) or * throttle (1); mag += motor_offset."""
    p = _parameters(text, ",")
    offsets = np.array([p[f"COMPASS_OFS_{axis}"] for axis in "XYZ"])
    matrix = _symmetric([p[f"COMPASS_DIA_{a}"] for a in "XYZ"], [p[f"COMPASS_ODI_{a}"] for a in "XYZ"])
    mag = p["COMPASS_SCALE"] * (raw_mgauss + offsets) @ matrix.T
    if p.get("COMPASS_MOTCT", 0) == 2:
        mag = mag + current[:, None] * np.array([p[f"COMPASS_MOT_{axis}"] for axis in "XYZ"])
    return mag


def px4_correction(text: str, raw_gauss: np.ndarray, current: np.ndarray) -> np.ndarray:
    """calibration::Magnetometer::Correct: S * ((data + power * power_compensation) - offset), with
    power = battery_status.current_a * 0.001 (kA) for CAL_MAG_COMP_TYP 2 (VehicleMagnetometer::Run)."""
    p = _parameters(text, "\t")
    offset = np.array([p[f"CAL_MAG0_{axis}OFF"] for axis in "XYZ"])
    scale = _symmetric([p[f"CAL_MAG0_{a}SCALE"] for a in "XYZ"], [p[f"CAL_MAG0_{a}ODIAG"] for a in "XYZ"])
    data = raw_gauss
    if p.get("CAL_MAG_COMP_TYP", 0) == 2:
        power = current * 0.001
        data = data + power[:, None] * np.array([p[f"CAL_MAG0_{axis}COMP"] for axis in "XYZ"])
    return (data - offset) @ scale.T


CORRECTIONS = {"ardupilot": ardupilot_correction, "px4": px4_correction}
#: The raw unit each log holds (DataFlash MAG: milligauss; ULog sensor_mag: gauss), per gauss.
PER_GAUSS = {"ardupilot": 1000.0, "px4": 1.0}


def _spread(field: np.ndarray) -> float:
    radius = np.linalg.norm(field, axis=1)
    return float(radius.std() / radius.mean())


def _truth(truth: Calibration, per_gauss: float, unit: str) -> Calibration:
    """The simulator's calibration in the log's unit, with the true motors' field."""
    return Calibration(
        truth.hard_iron_offset * per_gauss,
        truth.soft_iron_matrix / per_gauss,
        raw_units=unit,
        interference=np.array(FIELD_PER_AMPERE_GAUSS) * per_gauss,
        interference_source="current",
    )


@pytest.mark.parametrize("target", ["ardupilot", "px4"])
def test_the_autopilot_correction_with_the_exported_motor_terms_leaves_only_the_noise(
    tmp_path, acro_flight, acro_logs, target
):
    path, flight = acro_logs[target], acro_flight
    calibration_path, exported = tmp_path / "cal.json", tmp_path / "cal.params"
    assert main(["fit", str(path), "--compensate", "current", "-o", str(calibration_path)]) == 0
    document = json.loads(calibration_path.read_text())
    log = read_log(path)
    assert log.current.min() < 0.5 and log.current.max() > 39.0  # the 0-40 A
    per_gauss = PER_GAUSS[target]
    # The motors' field within 4 of its standard errors (the Monte Carlo test in
    # tests/fit/test_interference.py shows those errors are the estimate's real spread).
    fitted = np.array(document["interference"])
    std = np.array(document["quality"]["interference"]["per_unit_std"])
    np.testing.assert_array_less(np.abs(fitted - np.array(FIELD_PER_AMPERE_GAUSS) * per_gauss), 4 * std)
    assert document["interference_source"] == "current" and document["schema_version"] == 2

    assert main(["export", str(calibration_path), "--format", target, "-o", str(exported)]) == 0
    text = exported.read_text()
    p = _parameters(text, "," if target == "ardupilot" else "\t")
    assert (p["COMPASS_MOTCT"] if target == "ardupilot" else p["CAL_MAG_COMP_TYP"]) == 2
    corrected = CORRECTIONS[target](text, log.magnetometer, log.current)
    calibration = Calibration.load(calibration_path).symmetric()
    # The targets hold the field in their unit at the raw ellipsoid's mean radius (see
    # rumbo.export._common.in_field_unit): rumbo's normalised output times cbrt(det K)⁻¹.
    expected = calibration.apply(log.magnetometer, log.current) / np.cbrt(np.linalg.det(calibration.soft_iron_matrix))
    np.testing.assert_allclose(corrected, expected, rtol=0, atol=1e-6 * np.abs(expected).max())

    noise_only = _spread(_truth(flight[1], per_gauss, log.magnetometer_units).apply(log.magnetometer, log.current))
    assert 0.9 * noise_only < _spread(corrected) < 1.05 * noise_only

    plain_path, plain_exported = tmp_path / "plain.json", tmp_path / "plain.params"
    assert main(["fit", str(path), "-o", str(plain_path)]) == 0
    assert main(["export", str(plain_path), "--format", target, "-o", str(plain_exported)]) == 0
    assert "MOTCT" not in plain_exported.read_text() and "COMP_TYP" not in plain_exported.read_text()
    uncompensated = CORRECTIONS[target](plain_exported.read_text(), log.magnetometer, log.current)
    assert _spread(uncompensated) > 4 * noise_only


def test_the_fit_reports_the_interference_as_compassmot_does(acro_logs, capsys):
    assert main(["fit", str(acro_logs["ardupilot"]), "--compensate", "current"]) == 0
    out = capsys.readouterr().out
    # |K d| · 40 A / F: the true field is 39 % of the Earth's at 40 A, marginal by compassmot's grades.
    line = next(line for line in out.splitlines() if line.startswith("interference "))
    percent = float(line.split()[1].rstrip("%"))
    truth = np.linalg.norm(np.array(FIELD_PER_AMPERE_GAUSS) / np.array([1.06, 0.96, 1.0])) * 40.0 / 0.23 * 100
    assert abs(percent - truth) < 1.0
    assert "reaches 39% of the Earth's field at 40.0 A: marginal" in out
    assert "d (motors)" in out and "calibrated = K (raw - b - d s)" in out


def test_a_log_without_current_is_one_line(tmp_path, acro_flight, capsys):
    path = tmp_path / "no-current.bin"
    messages = [(name, values) for name, values in flight_messages(acro_flight[0]) if name != "BAT"]
    write_bin(path, messages)
    assert main(["fit", str(path), "--compensate", "current"]) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("rumbo: note: ")]
    assert len(errors) == 1 and errors[0].startswith("rumbo: error: ")
    assert "has no battery current" in errors[0] and "BAT.Curr" in errors[0]
