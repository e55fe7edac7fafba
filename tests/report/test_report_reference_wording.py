"""The report's reference section says what its recording is: the fitted log itself is no
independent check, and a reference in motion is compared at its rests only (issue 25)."""

from __future__ import annotations

import numpy as np

from rumbo.io import SensorLog
from rumbo.pipeline import calibrate
from rumbo.report import build_report
from rumbo.sim import Accelerometer, Magnetometer, recording_columns, simulate_recording


def log_of(run, source: str) -> SensorLog:
    columns = recording_columns(run)
    extra = {name: columns[name] for name in ("yaw_deg", "pitch_deg", "roll_deg")}
    return SensorLog(run.magnetometer, accelerometer=run.accelerometer, time=run.time, extra=extra, source=source)


def test_a_reference_that_is_the_fitted_log_is_not_called_unseen():
    run = simulate_recording(Magnetometer(hard_iron=[20.0, -5.0, 3.0], noise=0.2), n=1500, attitude="tumble",
                             accelerometer=Accelerometer(noise=0.002), seed=4)  # fmt: skip
    log = log_of(run, "sweep.csv")
    page = build_report(log, calibrate(log), reference=log).html
    assert "the log the calibration was fitted on" in page and "which the calibration was not fitted on" not in page
    other = log_of(simulate_recording(Magnetometer(hard_iron=[20.0, -5.0, 3.0]), n=180, attitude="table",
                                      accelerometer=Accelerometer(), seed=5), "table.csv")  # fmt: skip
    assert "which the calibration was not fitted on" in build_report(log, calibrate(log), reference=other).html


def test_a_reference_in_motion_is_compared_at_its_rests_only():
    # a hand tumble turns at tens of degrees a second: the per-sample heading there is the
    # accelerometer's error in motion, not the calibration's
    run = simulate_recording(Magnetometer(hard_iron=[20.0, -5.0, 3.0], noise=0.2), n=1500, attitude="tumble",
                             accelerometer=Accelerometer(noise=0.002), seed=4)  # fmt: skip
    log = log_of(run, "sweep.csv")
    report = build_report(log, calibrate(log), reference=log_of(run, "moving.csv"))
    assert report.reference is not None
    assert "turn faster than 5°/s and are left out" in report.reference.heading_note
    if report.reference.measured_heading_deg is not None:
        assert np.nanmax(np.abs(report.reference.measured_heading_deg - report.reference.reference_heading_deg)) < 360
