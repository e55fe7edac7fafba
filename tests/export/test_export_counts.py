"""Counts of a stated size (issue 14, item 2): a real ICM-20948 log in counts, its datasheet
sensitivity (0.15 µT per count, the AK09916's) stated on the command line, exported to
ArduPilot and PX4, and checked through each autopilot's own correction formula."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.conventions import Sensitivity
from rumbo.errors import InputError
from rumbo.export import export
from rumbo.model import Calibration

from support.parameter_files import parameters

#: The AK09916's datasheet sensitivity: 0.15 µT = 1.5 mGauss = 0.0015 gauss per count.
MGAUSS_PER_COUNT = 1.5


def _symmetric(p, diagonal, off_diagonal):
    d = np.diag([p[name] for name in diagonal])
    d[0, 1] = d[1, 0] = p[off_diagonal[0]]
    d[0, 2] = d[2, 0] = p[off_diagonal[1]]
    d[1, 2] = d[2, 1] = p[off_diagonal[2]]
    return d


@pytest.fixture
def fitted(shared_data, tmp_path, capsys):
    """``rumbo fit`` of the ICM-20948 counts log with its datasheet sensitivity, and the counts."""
    log = shared_data("jremington-icm20948", "icm_20948_cal_mag.csv")
    cal = tmp_path / "cal.json"
    assert main(["fit", str(log), "--units", "counts:0.15uT", "-o", str(cal), "--quiet"]) == 0
    capsys.readouterr()
    counts = np.loadtxt(log, delimiter=",")
    return Calibration.load(cal), counts, json.loads(cal.read_text())


def test_the_sensitivity_is_carried_in_the_calibration_json(fitted):
    calibration, _, document = fitted
    assert document["raw_units"] == "counts"
    assert document["raw_sensitivity"] == {"per_count": 0.15, "units": "uT", "part": ""}
    assert calibration.raw_sensitivity == Sensitivity(0.15, "uT")


def test_ardupilot_parameters_reproduce_the_calibration(fitted):
    calibration, counts, _ = fitted
    text = export(calibration, "ardupilot")
    assert "raw counts of 0.15 uT per count" in text
    p = parameters(text, ",")
    ofs = np.array([p[f"COMPASS_OFS_{axis}"] for axis in "XYZ"])
    d = _symmetric(p, [f"COMPASS_DIA_{a}" for a in "XYZ"], [f"COMPASS_ODI_{a}" for a in "XYZ"])
    field_mgauss = counts * MGAUSS_PER_COUNT  # what ArduPilot's AK09916 driver hands the compass library
    corrected = p["COMPASS_SCALE"] * (field_mgauss + ofs) @ d.T  # AP_Compass: C = s·D·(m + OFS), mGauss
    # rumbo's output is normalised (|c| ≈ 1); the export rescales it to the raw ellipsoid's mean
    # radius in mGauss: 1.5 mGauss per count over the cube root of det K's inverse.
    scale = MGAUSS_PER_COUNT / np.cbrt(np.linalg.det(calibration.soft_iron_matrix))
    expected = scale * calibration.symmetric().apply(counts)
    # 10 significant digits per parameter: ~5e-10 relative on ~500 mGauss
    np.testing.assert_allclose(corrected, expected, rtol=0, atol=1e-5)
    radius = np.linalg.norm(corrected, axis=1).mean()
    assert 200.0 < radius < 700.0  # an Earth field in mGauss: the counts were scaled, not relabelled
    assert np.linalg.norm(ofs) < 1800.0  # within COMPASS_OFFS_MAX: ArduPilot arms


def test_px4_parameters_reproduce_the_calibration(fitted):
    calibration, counts, _ = fitted
    p = parameters(export(calibration, "px4"), "\t")
    off = np.array([p[f"CAL_MAG0_{axis}OFF"] for axis in "XYZ"])
    s = _symmetric(p, [f"CAL_MAG0_{a}SCALE" for a in "XYZ"], [f"CAL_MAG0_{a}ODIAG" for a in "XYZ"])
    field_gauss = counts * MGAUSS_PER_COUNT / 1000.0  # PX4's sensor_mag is in gauss
    corrected = (field_gauss - off) @ s.T  # PX4 Magnetometer::Correct: C = S·(m − OFF), gauss
    scale = MGAUSS_PER_COUNT / 1000.0 / np.cbrt(np.linalg.det(calibration.soft_iron_matrix))
    np.testing.assert_allclose(corrected, scale * calibration.symmetric().apply(counts), rtol=0, atol=1e-8)


def test_counts_with_a_sensitivity_export_as_the_same_log_in_microtesla(fitted, tmp_path, capsys):
    """Stating 0.15 µT per count is the same as converting the log to µT first."""
    calibration, counts, _ = fitted
    in_ut = tmp_path / "icm_ut.csv"
    np.savetxt(in_ut, counts * 0.15, delimiter=",", fmt="%.12g")
    cal_ut = tmp_path / "cal_ut.json"
    assert main(["fit", str(in_ut), "--units", "uT", "-o", str(cal_ut), "--quiet"]) == 0
    capsys.readouterr()
    for target, separator in (("ardupilot", ","), ("px4", "\t")):
        from_counts = parameters(export(calibration, target), separator)
        from_ut = parameters(export(Calibration.load(cal_ut), target), separator)
        assert from_counts.keys() == from_ut.keys()
        for name in from_counts:
            assert from_counts[name] == pytest.approx(from_ut[name], rel=1e-7, abs=1e-9), name


def test_a_part_name_gives_its_datasheet_gain(shared_data, tmp_path, capsys):
    log = shared_data("jremington-icm20948", "icm_20948_cal_mag.csv")
    cal = tmp_path / "cal.json"
    assert main(["fit", str(log), "--units", "counts:ICM-20948", "-o", str(cal), "--quiet"]) == 0
    assert "0.15 uT per count (ICM-20948 at 4900uT, datasheet)" in capsys.readouterr().out
    assert Calibration.load(cal).raw_sensitivity.per_count == 0.15


def test_counts_of_unknown_size_point_to_the_sensitivity(tmp_path, capsys):
    counts = Calibration([1.0, 2.0, 3.0], np.eye(3))
    with pytest.raises(InputError, match="--units counts:SIZE.*counts:0.15uT.*counts:HMC5883L"):
        export(counts, "ardupilot")
    path = tmp_path / "cal.json"
    counts.save(path)
    assert main(["export", str(path), "--format", "px4"]) == 2
    err = capsys.readouterr().err
    assert "--units counts:SIZE" in err and "--units mgauss" not in err
