"""rumbo apply and rumbo heading with a calibration that removes the motors' field: they use
the log's current, say so in one line when the log has none, and the heading improves by
what the simulator's truth says it should."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.io import read_log
from rumbo.model import Calibration
from rumbo.orientation.per_sample import orient

from support.motor_flight import FIELD_NED_GAUSS, FIELD_PER_AMPERE_GAUSS

pytest.importorskip("pymavlink")
from support.dataflash_writer import flight_messages, write_bin  # noqa: E402

DECLINATION_DEG = float(np.degrees(np.arctan2(FIELD_NED_GAUSS[1], FIELD_NED_GAUSS[0])))


def _columns(path) -> dict[str, np.ndarray]:
    with open(path, newline="") as stream:
        rows = list(csv.DictReader(stream))
    return {name: np.array([float(row[name]) for row in rows]) for name in rows[0]}


def _errors_deg(heading_deg: np.ndarray, log) -> np.ndarray:
    """Heading minus the log's own attitude's yaw (ATT, true north), wrapped to (-180, 180]."""
    yaw = Rotation.from_quat(log.attitude[:, [1, 2, 3, 0]]).as_euler("ZYX", degrees=True)[:, 0]
    return (heading_deg - yaw + 180.0) % 360.0 - 180.0


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.nanmean(values**2)))


@pytest.fixture(scope="module")
def fitted(level_logs, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fitted")
    path = level_logs["ardupilot"]
    files = {"compensated": folder / "compensated.json", "plain": folder / "plain.json"}
    assert (
        main(["fit", str(path), "--method", "sphere", "--compensate", "current", "-o", str(files["compensated"])]) == 0
    )
    assert main(["fit", str(path), "--method", "sphere", "-o", str(files["plain"])]) == 0
    return path, files


def test_a_level_flight_recovers_the_motors_field_too(fitted):
    path, files = fitted
    calibration = Calibration.load(files["compensated"])
    document = __import__("json").loads(files["compensated"].read_text())
    std = np.array(document["quality"]["interference"]["per_unit_std"])
    np.testing.assert_array_less(np.abs(calibration.interference - 1000 * np.array(FIELD_PER_AMPERE_GAUSS)), 4 * std)


def test_heading_improves_by_what_the_truth_predicts(fitted, level_flight, tmp_path):
    path, files = fitted
    log = read_log(path)
    headings = {}
    for name, calibration_path in files.items():
        out = tmp_path / f"{name}.csv"
        # per sample, as the oracles below (a log with a gyroscope is fused by default)
        assert main(["heading", str(path), "--calibration", str(calibration_path), "--declination",
                     f"{DECLINATION_DEG:.6f}", "--filter", "none", "-o", str(out)]) == 0  # fmt: skip
        headings[name] = _rms(_errors_deg(_columns(out)["true_heading_deg"], log))
    # The oracles: the simulator's calibration with the true motors' field (noise only), and
    # the same at the mean current (what a fit that ignores the motors can at best do).
    truth = level_flight[1]
    per_ampere = 1000 * np.array(FIELD_PER_AMPERE_GAUSS)
    exact = Calibration(
        1000 * truth.hard_iron_offset,
        truth.soft_iron_matrix / 1000,
        interference=per_ampere,
        interference_source="current",
    )
    at_mean = Calibration(
        1000 * truth.hard_iron_offset + per_ampere * log.current.mean(), truth.soft_iron_matrix / 1000
    )
    expected = {
        "compensated": orient(log.accelerometer, exact.apply(log.magnetometer, log.current), DECLINATION_DEG),
        "plain": orient(log.accelerometer, at_mean.apply(log.magnetometer), DECLINATION_DEG),
    }
    expected = {name: _rms(_errors_deg(value.true_heading_deg, log)) for name, value in expected.items()}
    assert expected["plain"] > 5 * expected["compensated"]  # the motors' field matters in this flight
    # Compensated: the noise's heading error. Without: no better than the best constant
    # offset (on a level flight's few directions the fit does worse: its offset and radius trade).
    assert 0.8 * expected["compensated"] < headings["compensated"] < 1.15 * expected["compensated"]
    assert headings["plain"] > 0.9 * expected["plain"]


def test_apply_removes_the_motors_field_with_the_logs_current(fitted, tmp_path):
    path, files = fitted
    out = tmp_path / "applied.csv"
    assert main(["apply", str(files["compensated"]), str(path), "-o", str(out)]) == 0
    columns = _columns(out)
    log = read_log(path)
    expected = Calibration.load(files["compensated"]).apply(log.magnetometer, log.current)
    np.testing.assert_allclose(np.column_stack([columns["mx"], columns["my"], columns["mz"]]), expected, atol=1e-9)
    np.testing.assert_allclose(columns["current"], log.current, atol=1e-9)


def test_apply_says_so_in_one_line_when_the_log_has_no_current(fitted, level_flight, tmp_path, capsys):
    _, files = fitted
    path = tmp_path / "no-current.bin"
    write_bin(path, [(name, values) for name, values in flight_messages(level_flight[0]) if name != "BAT"])
    for command in (["apply", str(files["compensated"]), str(path)], ["heading", str(path), "--calibration", str(files["compensated"])]):  # fmt: skip
        assert main(command) == 2
        errors = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("rumbo: note: ")]
        assert len(errors) == 1 and "has no battery current" in errors[0] and errors[0].startswith("rumbo: error: ")
    # The same log is fine for a calibration without the motors' field.
    assert main(["apply", str(files["plain"]), str(path), "-o", str(tmp_path / "plain.csv")]) == 0


def test_samples_whose_current_is_unknown_come_out_nan_with_a_warning(fitted, level_flight, tmp_path, capsys):
    _, files = fitted
    path = tmp_path / "gap.bin"
    stamps = level_flight[0].stamps_us
    gap = (stamps[0] + 30_000_000, stamps[0] + 40_000_000)  # ten seconds without BAT
    messages = [
        (name, values)
        for name, values in flight_messages(level_flight[0])
        if not (name == "BAT" and gap[0] <= values[0] < gap[1])
    ]
    write_bin(path, messages)
    out = tmp_path / "gap.csv"
    assert main(["apply", str(files["compensated"]), str(path), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "samples have no known battery current" in err and "nan in per-sample outputs" in err
    columns = _columns(out)
    unknown = np.isnan(columns["current"])
    assert unknown.any() and np.array_equal(np.isnan(columns["mx"]), unknown)


def test_compare_uses_the_logs_current_for_a_calibration_with_the_motors_field(fitted, capsys):
    path, files = fitted
    assert main(["compare", str(files["compensated"]), str(files["plain"]), str(path)]) == 0
    out = capsys.readouterr().out
    radius_std = next(line for line in out.splitlines() if line.startswith("radius error std")).split()[3:5]
    compensated, plain = (float(value) for value in radius_std)
    assert compensated < plain / 3  # the compensated calibration's shell is the thinner one
