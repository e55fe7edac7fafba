"""Heading on real recordings with optical ground truth (BROAD, ../shared/data/broad)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.assess.angle_errors import angle_error_stats
from rumbo.orientation.heading import tilt_compensated

h5py = pytest.importorskip("h5py")

# BROAD's IMU frame has z up (a level board at rest reads +g on z); rumbo's body frame is
# FRD, so the IMU's (x, y, z) is rumbo's (x, -y, -z) with x the same forward axis.
IMU_TO_FRD = np.array([1.0, -1.0, -1.0])


def trial(shared_data, name):
    with h5py.File(shared_data("broad", f"{name}.hdf5"), "r") as handle:
        accelerometer = handle["imu_acc"][:]
        magnetometer = handle["imu_mag"][:]
        quaternion = handle["opt_quat"][:]
        moving = handle["movement"][:].astype(bool)
    tracked = np.isfinite(quaternion).all(axis=1)
    # opt_quat (w, x, y, z) maps IMU vectors to ENU: the heading of the IMU's x axis is atan2(east, north)
    forward = Rotation.from_quat(quaternion[tracked][:, [1, 2, 3, 0]]).apply([1.0, 0.0, 0.0])
    reference = np.full(len(quaternion), np.nan)
    reference[tracked] = np.degrees(np.arctan2(forward[:, 0], forward[:, 1]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a few samples near pitch ±90° are NaN, by design
        heading = tilt_compensated(accelerometer * IMU_TO_FRD, magnetometer * IMU_TO_FRD, gravity=9.81)
    rest = ~moving & tracked
    return angle_error_stats(reference[rest], heading[rest])


def test_heading_at_rest_follows_the_optical_reference(shared_data):
    stats = trial(shared_data, "05_undisturbed_slow_rotation_with_breaks_B")
    assert stats.n > 20000
    # The README: the reference is aligned with magnetic north to ±1.5° per trial (the mean), and the
    # factory calibration leaves offsets under 3 µT on a horizontal field of √(44² − 41²) ≈ 16 µT, a
    # heading error of at most 3/16 rad = 10.7° whose spread over all headings is at most 10.7°/√2 = 7.6°.
    assert abs(stats.mean_deg) < 1.5
    assert stats.std_deg < 7.6


def test_an_attached_magnet_spoils_the_uncalibrated_heading(shared_data):
    clean = trial(shared_data, "05_undisturbed_slow_rotation_with_breaks_B")
    disturbed = trial(shared_data, "32_disturbed_attached_magnet_1cm")
    # tens of µT of hard iron from the magnet: the README's "tens of degrees off"
    assert disturbed.std_deg > 10 and disturbed.std_deg > 3 * clean.std_deg
