"""The pipeline's --compensate (rumbo.pipeline.interference) and the report of the motors'
field (rumbo.assess.interference): every method, the settings it refuses, judging a
stored calibration, and the numbers as compassmot grades them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rumbo.assess.interference import interference_report
from rumbo.errors import DegenerateDataError, InputError
from rumbo.fit.known_orientations import attitudes_from_euler
from rumbo.io import SensorLog
from rumbo.model import Calibration
from rumbo.pipeline import EarthField, Settings, calibrate, judge
from rumbo.sim import SEED_TABLE_POSES_DEG, Accelerometer, Magnetometer, Motors, simulate_recording

PER_AMPERE = np.array([0.4, -0.2, 0.6])
SENSOR = Magnetometer(hard_iron=(30.0, -12.0, 4.0), scale=(1.06, 0.95, 1.0), noise=0.2)


@pytest.fixture(scope="module")
def log():
    rec = simulate_recording(
        SENSOR, n=3000, attitude="tumble", accelerometer=Accelerometer(), motors=Motors(field_per_ampere=PER_AMPERE)
    )
    return SensorLog(
        rec.magnetometer, accelerometer=rec.accelerometer, time=rec.time, current=rec.current, source="simulated"
    )


@pytest.mark.parametrize("method", ["ellipsoid", "diagonal", "auto"])
def test_every_model_carries_the_motors_field(log, method):
    result = calibrate(log, Settings(method=method, compensate="current"))
    calibration = result.calibration
    std = result.quality.interference.per_unit_std
    np.testing.assert_array_less(np.abs(calibration.interference - PER_AMPERE), 4 * std)
    assert calibration.interference_source == "current" and calibration.method.endswith("+interference-current")
    document = result.to_dict()
    assert document["schema_version"] == 2 and document["quality"]["interference"]["percent"] > 30.0
    # The quality is judged on the compensated samples: the noise alone (0.2 of a 23-unit field).
    assert result.quality.radial_spread_percent == pytest.approx(100 * 0.2 / 23.06, rel=0.15)


def test_robust_refits_jointly_on_the_samples_it_kept(log):
    disturbed = log.magnetometer.copy()
    disturbed[1000:1100] += 8.0  # a magnet for 2 s
    result = calibrate(
        dataclasses.replace(log, magnetometer=disturbed), Settings(robust="biweight", compensate="current")
    )
    kept = result.calibrator.inlier_mask_
    # A radial fit sees only the radial part of the magnet's field: most, not all, of its samples go.
    assert np.count_nonzero(~kept[1000:1100]) > 80 and np.count_nonzero(~np.delete(kept, range(1000, 1100))) < 30
    std = result.quality.interference.per_unit_std
    np.testing.assert_array_less(np.abs(result.calibration.interference - PER_AMPERE), 4 * std)


def test_known_orientations_with_the_motors_field():
    poses = np.repeat(np.array(SEED_TABLE_POSES_DEG), 12, axis=0)
    current = np.tile(np.linspace(0.0, 30.0, 12), 18)
    field = np.array([17.44, -3.02, -14.79])
    rec = simulate_recording(SENSOR, attitude=attitudes_from_euler(poses), field_ned=field, seed=2)
    names = ("yaw_deg", "pitch_deg", "roll_deg")
    table = SensorLog(
        rec.magnetometer + current[:, None] * PER_AMPERE,
        current=current,
        extra={name: poses[:, k] for k, name in enumerate(names)},
        source="table",
    )
    result = calibrate(table, Settings(method="orientations", earth_field=EarthField(field), compensate="current"))
    bound = 4 * 0.2 / np.sqrt(np.sum((current - current.mean()) ** 2))
    np.testing.assert_array_less(np.abs(result.calibration.interference - PER_AMPERE), bound)
    assert result.orientations["field_error"]["angle_rms_deg"] < 1.0
    assert result.quality.interference.per_unit_std is not None
    assert result.to_dict()["orientations"]["interference"]["per_unit"] == result.calibration.interference.tolist()


def test_settings_it_cannot_go_with_are_refused():
    with pytest.raises(InputError, match="compensate must be one of current, throttle"):
        Settings(compensate="voltage").check()
    with pytest.raises(InputError, match="removes the motors' field from the magnetometer"):
        Settings(sensor="accelerometer", compensate="current").check()
    assert Settings().plain and not Settings(compensate="current").plain


def test_a_log_without_the_source_is_one_clear_error(log):
    with pytest.raises(InputError, match=r"simulated has no throttle: .*CTUN\.ThO"):
        calibrate(log, Settings(compensate="throttle"))


def test_a_constant_current_is_refused_not_fitted(log):
    steady = dataclasses.replace(log, current=np.full(len(log), 15.0))
    with pytest.raises(DegenerateDataError, match="never varies"):
        calibrate(steady, Settings(compensate="current"))


def test_samples_without_a_known_current_are_left_out_with_a_note(log):
    current = log.current.copy()
    current[:300] = np.nan
    result = calibrate(dataclasses.replace(log, current=current), Settings(compensate="current"))
    assert any(
        "300 of 3000 samples have no known battery current" in note and "left out" in note for note in result.notes
    )
    assert result.quality.n_samples == 2700


def test_judge_removes_the_field_with_the_logs_current(log):
    fitted = calibrate(log, Settings(compensate="current")).calibration
    judged = judge(log, fitted)
    assert judged.calibration is fitted and judged.quality.interference.per_unit_std is None
    assert judged.quality.radial_spread_percent == pytest.approx(100 * 0.2 / 23.06, rel=0.15)
    with pytest.raises(InputError, match="has no battery current"):
        judge(dataclasses.replace(log, current=None), fitted)


@pytest.mark.parametrize(
    "per_ampere, grade, words",
    [(0.1, "good", None), (0.25, "marginal", "marginal"), (0.5, "poor", "bad (above 60%")],
)
def test_the_interference_is_graded_as_compassmot_grades_it(per_ampere, grade, words):
    """|K d| · I_max / F: 23 µT of field, K = I/23, d along x, 40 A."""
    calibration = Calibration(
        np.zeros(3),
        np.eye(3) / 23.0,
        field_strength=1.0,
        interference=[per_ampere, 0, 0],
        interference_source="current",
    )
    report = interference_report(calibration, np.linspace(0.0, 40.0, 50))
    assert report.percent == pytest.approx(100 * per_ampere * 40 / 23)
    warning = report.warning()
    assert (warning is None) == (grade == "good")
    if warning is not None:
        assert warning[0] == {"marginal": 1, "poor": 2}[grade] and words in warning[1]
        assert "move the compass away from the power leads" in warning[1] and "twist" in warning[1]


def test_an_interference_within_its_noise_is_said_to_change_little():
    rec = simulate_recording(SENSOR, n=2000, attitude="tumble", motors=Motors(field_per_ampere=[0.0, 0.0, 0.0]), seed=3)
    log = SensorLog(rec.magnetometer, current=rec.current, source="quiet")
    result = calibrate(log, Settings(compensate="current"))
    report = result.quality.interference
    assert not report.significant and report.percent < 2 * report.std_percent < 1.0
    assert any("not distinguishable from zero" in note for note in result.notes)
