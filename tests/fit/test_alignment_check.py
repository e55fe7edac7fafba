"""A gravity alignment is applied only when it helps on held-out data (rumbo.fit.alignment_check)."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import DegenerateDataError
from rumbo.fit import EllipsoidCalibrator
from rumbo.fit.alignment_check import MAX_UNCERTAINTY_DEG, check_gravity_alignment
from rumbo.io import SensorLog, read_log, write_delimited
from rumbo.pipeline import Settings, calibrate
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording


def recording(misalignment_deg, seed=0, motion_g=0.0):
    sensor = Magnetometer(hard_iron=[30.0, -12.0, 5.0], misalignment_deg=misalignment_deg, noise=0.05)
    rec = simulate_recording(sensor, n=3000, accelerometer=Accelerometer(noise=0.002), seed=seed)
    acc = rec.accelerometer
    if motion_g:
        # A hand's accelerations: smooth in time (a random walk, low-passed), the same size as a real hand's.
        rng = np.random.default_rng(seed)
        walk = np.cumsum(rng.normal(size=acc.shape), axis=0)
        smooth = np.apply_along_axis(lambda v: np.convolve(v, np.ones(50) / 50, mode="same"), 0, walk)
        smooth -= smooth.mean(axis=0)
        acc = acc + motion_g * smooth / smooth.std(axis=0)
    return SensorLog(rec.magnetometer, accelerometer=acc, time=rec.time, source="simulated"), rec


def test_a_real_mounting_error_is_applied_and_removes_it():
    log, rec = recording([0.0, 0.0, 4.0])
    result = calibrate(log, Settings(align="gravity", max_rate_dps=None))
    check = result.alignment_check
    assert check.applied and check.reduction_deg > check.reduction_error_deg
    assert check.uncertainty_deg <= MAX_UNCERTAINTY_DEG
    # The calibrated frame is turned onto the body: the rotation left against the truth is well under 4°.
    truth = rec.truth.soft_iron_matrix / rec.truth.field_strength
    relative = result.calibration.soft_iron_matrix / result.calibration.field_strength @ np.linalg.inv(truth)
    u, _, vt = np.linalg.svd(relative)
    angle = np.degrees(np.arccos(np.clip((np.trace(u @ vt) - 1) / 2, -1, 1)))
    assert angle < 0.5


def test_an_alignment_fitted_to_motion_is_refused():
    # No mounting error at all, but the accelerometer also measures the hand's motion (0.05 g):
    # whatever rotation the fit finds is motion, and it does not hold on the blocks it did not see.
    log, _ = recording([0.0, 0.0, 0.0], seed=3, motion_g=0.05)
    calibration = EllipsoidCalibrator().fit(log.magnetometer).calibration_
    check = check_gravity_alignment(calibration, log.magnetometer, log.accelerometer, time=log.time, max_rate_dps=None)
    assert not check.applied
    assert "not fitted to" in check.reason or "too uncertain" in check.reason


def test_auto_keeps_the_unaligned_calibration_and_says_why():
    log, _ = recording([0.0, 0.0, 0.0], seed=3, motion_g=0.05)
    plain = calibrate(log)
    result = calibrate(log, Settings(align="auto", max_rate_dps=None))
    assert result.alignment is None and not result.alignment_check.applied
    np.testing.assert_array_equal(result.calibration.soft_iron_matrix, plain.calibration.soft_iron_matrix)
    assert result.notes and result.notes[0].startswith("no alignment applied: ")
    assert result.to_dict()["alignment_check"]["applied"] is False
    with pytest.raises(DegenerateDataError, match="--align gravity refused: "):
        calibrate(log, Settings(align="gravity", max_rate_dps=None))


def test_cli_exits_2_when_an_explicit_alignment_is_refused(tmp_path, capsys):
    log, _ = recording([0.0, 0.0, 0.0], seed=3, motion_g=0.05)
    path = tmp_path / "moving.csv"
    write_delimited(path, {"t": log.time, **{f"m{a}": log.magnetometer[:, i] for i, a in enumerate("xyz")},
                           **{f"a{a}": log.accelerometer[:, i] for i, a in enumerate("xyz")}})  # fmt: skip
    assert main(["fit", str(path), "--align", "gravity", "--max-rate-dps", "0"]) == 2
    assert "--align gravity refused" in capsys.readouterr().err
    assert main(["fit", str(path), "--align", "auto", "--max-rate-dps", "0"]) == 0
    captured = capsys.readouterr()
    assert "rumbo: note: no alignment applied" in captured.err
    assert "alignment check   not applied" in captured.out


def test_broad_slow_rotation_with_fast_quasi_static_samples_is_refused(shared_data):
    # The case: allowing 60 °/s, the accelerometer's tilt errors of the moving board
    # pulled a 4.2° rotation "± 0.11°" that made headings worse; the held-out check refuses it.
    log = read_log(shared_data("broad", "02_undisturbed_slow_rotation_B.hdf5")).rows(slice(None, None, 4))
    result = calibrate(log, Settings(align="auto", max_rate_dps=60.0))
    assert not result.alignment_check.applied
    assert result.alignment_check.uncertainty_deg > 0.5 or result.alignment_check.reduction_deg <= 0
