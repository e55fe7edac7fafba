"""HDF5 (BROAD layout): the gyroscope and the optical reference as SensorLog.attitude, on a
file the test writes and on the real BROAD trials (against their own datasets)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.io import read_log
from rumbo.sim import integrate_rates

h5py = pytest.importorskip("h5py")

FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])  # written out again here: x kept, y and z negated
ENU_TO_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _expected_attitude(opt_quat: np.ndarray) -> Rotation:
    """BROAD's IMU(FLU)→ENU quaternions as FRD→NED rotations, from the frames' definitions."""
    matrices = Rotation.from_quat(opt_quat[:, [1, 2, 3, 0]]).as_matrix()
    return Rotation.from_matrix(ENU_TO_NED @ matrices @ FLU_TO_FRD)


def test_a_written_trial_with_a_gyroscope(tmp_path):
    rng = np.random.default_rng(8)
    attitude = Rotation.random(30, random_state=2)
    path = tmp_path / "trial.hdf5"
    with h5py.File(path, "w") as handle:
        handle["imu_mag"] = attitude.inv().apply([0.0, 18.0, -45.0])
        handle["imu_acc"] = attitude.inv().apply([0.0, 0.0, 9.81])
        handle["imu_gyr"] = rng.normal(0.0, 1.0, (30, 3))
        quat = attitude.as_quat()[:, [3, 0, 1, 2]]
        quat[5] = np.nan
        handle["opt_quat"] = quat
        handle.attrs["sampling_rate"] = 100.0
        gyro = handle["imu_gyr"][()]
    log = read_log(path)
    np.testing.assert_allclose(log.gyroscope, gyro @ FLU_TO_FRD.T, atol=0)
    good = np.delete(np.arange(30), 5)
    error = (Rotation.from_quat(log.attitude[good][:, [1, 2, 3, 0]]).inv() * _expected_attitude(quat[good])).magnitude()
    assert error.max() < 1e-12 and np.isnan(log.attitude[5]).all()
    assert log.attitude_reference and "±1.5°" in " ".join(log.notes) and log.metadata["format"] == "hdf5"
    assert "reference_qw" not in log.extra
    with h5py.File(path, "r+") as handle:
        handle["imu_gyr"][7, 1] = np.nan  # a damaged gyroscope sample
    damaged = read_log(path)
    assert damaged.gyroscope is None and any("imu_gyr has rows that are NaN" in note for note in damaged.notes)


@pytest.mark.parametrize(
    "trial", ["02_undisturbed_slow_rotation_B", "07_undisturbed_fast_rotation_B", "32_disturbed_attached_magnet_1cm"]
)
def test_broad_gyroscope_and_reference_are_their_datasets(shared_data, trial):
    path = shared_data("broad", f"{trial}.hdf5")
    log = read_log(path)
    with h5py.File(path) as handle:
        gyro, quat = handle["imu_gyr"][()], handle["opt_quat"][()]
    np.testing.assert_array_equal(log.gyroscope, gyro @ FLU_TO_FRD.T)
    assert log.metadata == {"format": "hdf5", "trial": trial, "hardware": "myon aktos-t (myon AG, Switzerland)"}
    tracked = np.isfinite(quat).all(axis=1)
    np.testing.assert_array_equal(np.isfinite(log.attitude).all(axis=1), tracked)
    expected = _expected_attitude(quat[tracked] / np.linalg.norm(quat[tracked], axis=1, keepdims=True))
    error = (Rotation.from_quat(log.attitude[tracked][:, [1, 2, 3, 0]]).inv() * expected).magnitude()
    assert error.max() < 1e-9


def test_broad_gyroscope_turns_the_reference_attitude(shared_data):
    """The frames agree with each other: the FRD gyroscope, integrated over one second from
    the reference attitude (R_{k+1} = R_k · exp(ω dt)), lands on the reference a second later.
    With the gyroscope's rest bias (0.33 °/s here) removed, the median error over 60 tracked
    seconds of the trial is 0.32°; the IMU's FLU rates taken for FRD miss by 6.3°."""
    log = read_log(shared_data("broad", "02_undisturbed_slow_rotation_B.hdf5"))
    rate = 1.0 / float(np.median(np.diff(log.time)))
    bias = log.gyroscope[log.extra["movement"] == 0].mean(axis=0)
    tracked = np.isfinite(log.attitude).all(axis=1)
    window = int(rate)

    def median_error(gyroscope):
        errors = []
        for start in range(0, len(log) - window, 3 * window):
            part = slice(start, start + window + 1)
            if tracked[part].all():
                reference = Rotation.from_quat(log.attitude[part][:, [1, 2, 3, 0]])
                integrated = integrate_rates(reference[0], gyroscope[part], rate)
                errors.append(np.degrees((integrated[-1].inv() * reference[-1]).magnitude()))
        return float(np.median(errors))

    # 1° allows the optical reference's noise and the gyroscope's scale errors at 50 °/s.
    assert median_error(log.gyroscope - bias) < 1.0
    assert median_error((log.gyroscope - bias) @ FLU_TO_FRD.T) > 3.0
