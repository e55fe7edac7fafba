"""Real recordings from other people's sensors (../shared/data; skipped when absent).

- jremington/ICM_20948-AHRS: raw ICM-20948 logs with the results that Magneto 1.4 and the
  author's Python script published beside them. Both fit the same Li–Griffiths ellipsoid
  with a symmetric K, so rumbo must reproduce them to the precision they were printed with.
- BROAD trials 32 and 33: a magnet attached to the board (a real, moving-with-the-body hard
  iron) with optical ground-truth orientation.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from rumbo import EllipsoidCalibrator, SphereCalibrator
from rumbo.io import read_log

NUMBER = r"[-+]?\d+\.\d+"


def numbers(text: str) -> np.ndarray:
    return np.array([float(value) for value in re.findall(NUMBER, text)])


def test_magneto_published_result_is_reproduced(shared_data):
    log = read_log(shared_data("jremington-icm20948", "icm_20948_cal_mag.csv"))
    listing = shared_data("jremington-icm20948", "cal_mag_1.lis").read_text()
    bias = numbers(listing.split("Combined bias vector B:")[1].split("Correction matrix")[0])
    ainv = numbers(listing.split("Correction matrix Ainv")[1].split("Where")[0].split(":", 1)[1])
    rejected = [int(i) for i in re.findall(r"reject #(\d+)", listing)]
    # Magneto's default expected norm: the mean raw length of all samples
    hm = float(np.linalg.norm(log.magnetometer, axis=1).mean())
    fit = EllipsoidCalibrator(
        estimator="li-griffiths", outlier_rejection="magneto", rejection_sigma=2.0, field_strength=hm
    ).fit(log.magnetometer)  # Magneto 1.4 is Li & Griffiths with its 2σ rule
    assert np.flatnonzero(~fit.inlier_mask_).tolist() == rejected
    # printed with 2 and 5 decimals: agreement to half a unit in the last printed digit
    np.testing.assert_allclose(fit.calibration_.hard_iron_offset, bias, atol=0.005)
    np.testing.assert_allclose(fit.calibration_.soft_iron_matrix, ainv.reshape(3, 3), atol=0.5e-5)


def test_python_script_published_result_is_reproduced(shared_data):
    log = read_log(shared_data("jremington-icm20948", "mag3_raw.csv"))
    output = shared_data("jremington-icm20948", "mag3_out.txt").read_text()
    matrix = numbers(output.split("Soft iron transformation matrix:")[1].split("Hard iron bias:")[0]).reshape(3, 3)
    bias = numbers(output.split("Hard iron bias:")[1].split("First 5 rows")[0])
    first_rows = numbers(output.split("First 5 rows calibrated:")[1].split("*")[0]).reshape(5, 3)
    fit = EllipsoidCalibrator(estimator="li-griffiths", field_strength=1000.0).fit(
        log.magnetometer
    )  # normalised to 1000
    np.testing.assert_allclose(fit.calibration_.soft_iron_matrix, matrix, atol=0.5e-8)
    np.testing.assert_allclose(fit.calibration_.hard_iron_offset, bias, atol=0.5e-6)
    np.testing.assert_allclose(fit.transform(log.magnetometer[:5]), first_rows, atol=0.5e-8 * 1000)


def _broad_segment(path):
    h5py = pytest.importorskip("h5py")
    with h5py.File(path, "r") as f:
        magnetometer = f["imu_mag"][:]
        quaternion = f["opt_quat"][:]
        rate = float(f.attrs["sampling_rate"])
    norm = np.linalg.norm(magnetometer, axis=1)
    reference = np.median(norm[: int(30 * rate)])  # the first 30 s are undisturbed
    window = int(rate)
    medians = np.array([np.median(norm[i : i + window]) for i in range(0, len(norm) - window, window)])
    disturbed = np.flatnonzero(np.abs(medians - reference) > 3.0)  # µT; undisturbed windows vary < 1 µT
    # the magnet is attached and removed at the ends: keep 5 s clear of both
    start, stop = disturbed[0] * window + int(5 * rate), (disturbed[-1] + 1) * window - int(5 * rate)
    return magnetometer, quaternion, reference, start, stop


def _world_heading(magnetometer, quaternion):
    from scipy.spatial.transform import Rotation

    world = Rotation.from_quat(quaternion[:, [1, 2, 3, 0]]).apply(magnetometer)  # ENU
    return np.degrees(np.arctan2(world[:, 0], world[:, 1]))


def _rms_about(heading, centre):
    error = (heading - centre + 180.0) % 360.0 - 180.0
    return float(np.sqrt(np.mean(error**2)))


@pytest.mark.parametrize("trial", ["32_disturbed_attached_magnet_1cm", "33_disturbed_attached_magnet_2cm"])
@pytest.mark.parametrize("calibrator", [SphereCalibrator, EllipsoidCalibrator])
def test_broad_attached_magnet_offset_shrinks_heading_error(shared_data, trial, calibrator):
    magnetometer, quaternion, reference, start, stop = _broad_segment(shared_data("broad", f"{trial}.hdf5"))
    tracked = ~np.isnan(quaternion).any(axis=1)
    before = np.zeros(len(magnetometer), dtype=bool)
    before[: start - int(10 * 285.7)] = True
    calm = before & tracked
    # the reference heading of magnetic north: the circular mean before the magnet
    h0 = _world_heading(magnetometer[calm], quaternion[calm])
    north = np.degrees(np.angle(np.mean(np.exp(1j * np.radians(h0)))))
    segment = np.zeros(len(magnetometer), dtype=bool)
    segment[start:stop] = True
    segment &= tracked
    fit = calibrator(field_strength=reference, raw_units="uT").fit(magnetometer[segment])
    error_before = _rms_about(_world_heading(magnetometer[segment], quaternion[segment]), north)
    error_after = _rms_about(_world_heading(fit.transform(magnetometer[segment]), quaternion[segment]), north)
    # the magnet throws heading off by tens of degrees; its fitted offset must remove most of it
    # (what remains, a few degrees, is motion, the 14 ms lag and the magnet's own soft iron)
    assert error_before > 30.0
    assert error_after < 10.0
    assert np.linalg.norm(fit.calibration_.hard_iron_offset) > 10.0  # tens of µT, as the data README says


BROAD_TRIALS = (
    "02_undisturbed_slow_rotation_B",
    "05_undisturbed_slow_rotation_with_breaks_B",
    "07_undisturbed_fast_rotation_B",
    "31_disturbed_stationary_magnet_D",
    "32_disturbed_attached_magnet_1cm",
    "33_disturbed_attached_magnet_2cm",
)


@pytest.mark.parametrize("trial", BROAD_TRIALS)
def test_the_recommended_calibration_spreads_heading_at_most_0_3_deg_beyond_raw(shared_data, trial):
    """Issue 13: on every real recording with a reference orientation, the calibration that
    ``rumbo fit LOG --method auto --align gravity`` produces (or, where the alignment is refused,
    ``--method auto``) spreads the field's world-frame heading no more than the raw readings + 0.3°.
    With the gyroscope weighed (issue 29) the choice is no longer the identity everywhere (a
    diagonal, the fit from motion, a sphere of the magnet's part), so the comparison bites.
    The fit sees every 4th sample (the test stays quick); the spread is measured on all."""
    from rumbo.assess.world_field import world_field
    from rumbo.errors import DegenerateDataError
    from rumbo.pipeline import Settings, calibrate

    log = read_log(shared_data("broad", f"{trial}.hdf5"))
    part = log.rows(slice(None, None, 4))
    try:
        result = calibrate(part, Settings(method="auto", align="gravity"))
    except DegenerateDataError as refused:
        assert "--align gravity refused" in str(refused) or "cannot be fitted" in str(refused)
        result = calibrate(part, Settings(method="auto"))
    raw = world_field(log.magnetometer, log.reference_attitude)
    calibrated = world_field(result.calibration.apply(log.magnetometer), log.reference_attitude)
    assert calibrated.heading_spread_deg <= raw.heading_spread_deg + 0.3, (result.calibration.method, calibrated)
