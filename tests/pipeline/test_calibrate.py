"""rumbo.pipeline.calibrate and judge, the one way from a log to a trusted calibration: each
path (a model, --method auto, known orientations, the motors' field, a streamed log, an
earlier calibration judged) against the simulator's truth, with tolerances from the fit's
own standard errors; and the pipeline never prints."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from rumbo.errors import InputError
from rumbo.io import SensorLog, write_delimited
from rumbo.pipeline import EarthField, Settings, calibrate, judge, load_logs
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, Magnetometer, Motors, simulate_recording

NOISE = 0.2  # µT
SENSOR = Magnetometer(hard_iron=[30.0, -12.0, 4.0], scale=[1.08, 0.94, 1.01], noise=NOISE)


@pytest.fixture(scope="module")
def sweep():
    return simulate_recording(SENSOR, n=3000, attitude="tumble", seed=11)


def within_standard_errors(result, truth, k: float = 4.0) -> bool:
    """The offset within ``k`` of its own standard errors of the truth (k = 4: a 1-in-16 000
    chance per axis for a Gaussian estimate), and the errors themselves far below the offset."""
    std = result.quality.trust.uncertainty.offset_std
    error = np.abs(result.calibration.hard_iron_offset - truth.hard_iron_offset)
    return bool(np.all(error <= k * std) and np.all(std < 0.05))


@pytest.mark.parametrize("method", ["ellipsoid", "auto"])
def test_a_fit_recovers_the_offset_within_its_standard_errors(sweep, method, capsys):
    result = calibrate(SensorLog(sweep.magnetometer, time=sweep.time, source="sweep"), Settings(method=method))
    assert result.verdict == "good" and result.source == "sweep"
    assert within_standard_errors(result, sweep.truth)
    assert capsys.readouterr() == ("", "")  # notes are returned, never printed


def test_known_orientations_need_the_earths_field_and_recover_k(sweep):
    table = simulate_recording(SENSOR, n=18 * 20, attitude="table", seed=12)
    with warnings.catch_warnings():  # the table stands the board on end: ZYX's gimbal lock, exact all the same
        warnings.simplefilter("ignore", UserWarning)
        poses = table.attitude.as_euler("ZYX", degrees=True)
    extra = {"yaw_deg": poses[:, 0], "pitch_deg": poses[:, 1], "roll_deg": poses[:, 2]}
    log = SensorLog(table.magnetometer, extra=extra, source="table")
    with pytest.raises(InputError, match="needs the Earth's field"):
        calibrate(log, Settings(method="orientations"))
    field = EarthField(np.array(MONTEVIDEO_2012_FIELD_NED_UT))
    result = calibrate(log, Settings(method="orientations", earth_field=field))
    calibrated = result.calibration.apply(table.magnetometer)
    expected = table.attitude.inv().apply(MONTEVIDEO_2012_FIELD_NED_UT)
    # 360 samples of 0.2 µT noise: the fitted field is off by a few hundredths of a µT, not tenths
    assert np.sqrt(np.mean(np.sum((calibrated - expected) ** 2, axis=1))) < 3 * NOISE


def test_the_motors_field_is_fitted_with_the_calibration():
    per_ampere = np.array([0.4, -0.2, 0.6])
    throttle = 0.5 + 0.4 * np.sin(np.linspace(0.0, 40.0, 4000))
    run = simulate_recording(
        SENSOR, n=4000, attitude="tumble", seed=13, motors=Motors(field_per_ampere=per_ampere), throttle=throttle
    )
    log = SensorLog(run.magnetometer, time=run.time, current=run.current, source="flight")
    result = calibrate(log, Settings(compensate="current"))
    assert result.calibration.interference_source == "current"
    assert np.abs(result.calibration.interference - per_ampere).max() < 0.02  # raw units per A, ~5 % of the smallest
    plain = calibrate(log, Settings())
    assert (
        plain.quality.sphere.radius_error_std > 3 * result.quality.sphere.radius_error_std
    )  # left in, it spreads the sphere


def test_a_streamed_log_gives_the_fit_of_the_whole_log(sweep, tmp_path, monkeypatch):
    path = tmp_path / "sweep.csv"
    write_delimited(
        path, {"mx": sweep.magnetometer[:, 0], "my": sweep.magnetometer[:, 1], "mz": sweep.magnetometer[:, 2]}
    )
    whole = calibrate(load_logs([str(path)]))
    monkeypatch.setattr("rumbo.pipeline.load.STREAM_BYTES", 1)  # every log streams
    streamed = calibrate(load_logs([str(path)]))
    assert streamed.streamed is not None and whole.streamed is None
    np.testing.assert_allclose(
        streamed.calibration.hard_iron_offset, whole.calibration.hard_iron_offset, rtol=0, atol=1e-9
    )


def test_a_calibration_is_judged_on_a_new_log(sweep):
    fitted = calibrate(SensorLog(sweep.magnetometer)).calibration
    fresh = simulate_recording(SENSOR, n=2000, attitude="tumble", seed=14)
    good = judge(SensorLog(fresh.magnetometer), fitted)
    shifted = dataclasses.replace(fitted, hard_iron_offset=fitted.hard_iron_offset + [3.0, 0.0, 0.0])
    bad = judge(SensorLog(fresh.magnetometer), shifted)
    assert good.calibrator is None and good.verdict == "good"
    # 3 µT of a 23 µT field moves the calibrated sphere's centre by about 0.13; noise, by ~2e-4
    assert np.linalg.norm(good.quality.sphere.centre) < 0.01 < 0.1 < np.linalg.norm(bad.quality.sphere.centre)


def test_a_deviation_card_is_not_a_calibration():
    with pytest.raises(InputError, match="makes a deviation card"):
        calibrate(SensorLog(np.ones((10, 3))), Settings(method="deviation"))
