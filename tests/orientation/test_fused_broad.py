"""``rumbo heading --filter vqf`` on BROAD trials against VQF run directly on BROAD's own data (the issue's
"Done when"), and the BROAD-style errors of ``rumbo evaluate`` (skipped without ../shared/data)."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.io import read_log
from rumbo.model import Calibration

h5py = pytest.importorskip("h5py")
vqf = pytest.importorskip("vqf")

TRIAL = "02_undisturbed_slow_rotation_B"


def direct_vqf_heading(path) -> np.ndarray:
    """VQF on BROAD's own arrays and frames (z-up IMU, ENU world, m/s²), the heading of the IMU's x axis
    taken with scipy: atan2(east, north) of R·x. Independent of rumbo's conventions module."""
    with h5py.File(path, "r") as handle:
        gyr, acc, mag = (np.ascontiguousarray(handle[name][()]) for name in ("imu_gyr", "imu_acc", "imu_mag"))
        rate = float(np.asarray(handle.attrs["sampling_rate"]).reshape(-1)[0])
    quat = vqf.offlineVQF(gyr, acc, mag, 1.0 / rate, None)["quat9D"]
    forward = Rotation.from_quat(quat[:, [1, 2, 3, 0]]).apply([1.0, 0.0, 0.0])
    heading = np.degrees(np.arctan2(forward[:, 0], forward[:, 1])) % 360.0
    heading[np.abs(forward[:, 2]) > np.sin(np.radians(85.0))] = np.nan  # rumbo's heading is undefined on end
    return heading


def heading_column(tmp_path, path, calibration_path) -> np.ndarray:
    out = tmp_path / "heading.csv"
    argv = ["heading", str(path), "--calibration", str(calibration_path), "--filter", "vqf", "-o", str(out)]
    assert main(argv) == 0
    return np.genfromtxt(out, delimiter=",", names=True)["heading_deg"]


def rms_difference(a: np.ndarray, b: np.ndarray) -> float:
    both = np.isfinite(a) & np.isfinite(b)
    assert both.mean() > 0.95
    return float(np.sqrt(np.mean(((a[both] - b[both] + 180.0) % 360.0 - 180.0) ** 2)))


@functools.lru_cache(maxsize=1)
def cached_direct_vqf_heading(path: str) -> np.ndarray:
    return direct_vqf_heading(path)


@pytest.fixture
def direct(shared_data):
    path = shared_data("broad", f"{TRIAL}.hdf5")
    return path, cached_direct_vqf_heading(str(path))


def test_an_unchanging_calibration_gives_vqfs_own_heading(direct, tmp_path):
    path, expected = direct
    log = read_log(path)
    strength = float(np.median(np.linalg.norm(log.magnetometer, axis=1)))  # µT, the field's own size
    unchanged = Calibration(np.zeros(3), np.eye(3), field_strength=strength, units="uT", raw_units="uT")
    unchanged.save(tmp_path / "unchanged.json")
    heading = heading_column(tmp_path, path, tmp_path / "unchanged.json")
    assert heading.shape == (len(log),)  # one row per sample
    assert rms_difference(heading, expected) < 0.15


def test_rumbos_own_calibration_of_the_trial_gives_vqfs_heading(direct, tmp_path):
    path, expected = direct
    assert main(["fit", str(path), "--method", "auto", "-o", str(tmp_path / "auto.json")]) == 0
    heading = heading_column(tmp_path, path, tmp_path / "auto.json")
    assert heading.shape == expected.shape
    assert rms_difference(heading, expected) < 0.15


def broad_errors(path) -> tuple[float, float]:
    """BROAD's heading and inclination RMS of VQF on its own data, computed as broad_utils.py does, in ENU, with the
    constant heading offset (circular mean) removed: an oracle for rumbo evaluate's table."""
    with h5py.File(path, "r") as handle:
        gyr, acc, mag = (np.ascontiguousarray(handle[name][()]) for name in ("imu_gyr", "imu_acc", "imu_mag"))
        reference = handle["opt_quat"][()]
        rate = float(np.asarray(handle.attrs["sampling_rate"]).reshape(-1)[0])
    estimate = Rotation.from_quat(vqf.offlineVQF(gyr, acc, mag, 1.0 / rate, None)["quat9D"][:, [1, 2, 3, 0]])
    known = np.isfinite(reference).all(axis=1)
    error = (estimate[known] * Rotation.from_quat(reference[known][:, [1, 2, 3, 0]]).inv()).as_quat()  # x y z w
    heading = 2 * np.arctan2(error[:, 2], error[:, 3])
    heading = np.angle(np.exp(1j * (heading - np.angle(np.mean(np.exp(1j * heading))))))
    inclination = 2 * np.arccos(np.clip(np.hypot(error[:, 3], error[:, 2]), 0.0, 1.0))
    return float(np.degrees(np.sqrt(np.mean(heading**2)))), float(np.degrees(np.sqrt(np.mean(inclination**2))))


def test_evaluate_gives_broads_own_errors(direct, tmp_path, capsys):
    path, _ = direct
    unchanged = Calibration(np.zeros(3), np.eye(3), field_strength=44.0, units="uT", raw_units="uT")
    unchanged.save(tmp_path / "unchanged.json")
    assert main(["evaluate", str(path), "--calibration", str(tmp_path / "unchanged.json"), "--json"]) == 0

    errors = json.loads(capsys.readouterr().out)["orientation_errors"]["errors"]
    heading, inclination = broad_errors(path)
    for field in ("raw", "calibrated"):
        assert errors["vqf"][field]["heading_rms_deg"] == pytest.approx(heading, abs=1e-6)
        assert errors["vqf"][field]["inclination_rms_deg"] == pytest.approx(inclination, abs=1e-6)
    # per sample, the accelerometer measures the motion too: several times the fused error (BROAD: 4-5° of tilt)
    assert errors["none"]["calibrated"]["heading_rms_deg"] > 3 * heading
