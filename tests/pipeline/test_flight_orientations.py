"""``rumbo fit LOG --method orientations`` on a vehicle's own log (issue 16): the logged attitude
as the known orientations, the WMM field at the logged position and date, a yaw bias, a lag.

The flight (``tests/support/vehicle_flight.py``) tilts within ±30° at Montevideo on 2012-07-01; its
logged attitude has 0.5° of noise about each axis, a 2° yaw bias and a 20 ms lag. The test
of a calibration is the issue's: the tilt-compensated heading of 2000 static poses in that
envelope against the truth.
"""

from __future__ import annotations

import dataclasses
import datetime
import json

import numpy as np
import pytest

from rumbo.assess.world_field import world_field
from rumbo.cli import main
from rumbo.earth.geomag import field as geomagnetic_field
from rumbo.errors import InputError, MirrorImageError
from rumbo.fit.known_orientations import OrientationCalibrator
from rumbo.io import SensorLog, read_log
from rumbo.model import Calibration
from rumbo.pipeline import EarthField, Settings, calibrate
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT

pytest.importorskip("pymavlink")
pytest.importorskip("pyulog")
pytest.importorskip("rosbags")
from support.dataflash_writer import flight_messages, write_text  # noqa: E402
from support.ros2_writer import write_flight_bag  # noqa: E402
from support.ulog_writer import INFO, flight_topics, write_ulog  # noqa: E402
from support.vehicle_flight import (  # noqa: E402
    GPS_MINUS_UTC,
    accelerating_log,
    glitch_topics,
    heading_error_deg,
    simulate_vehicle_flight,
)

#: The issue's bar: heading on static poses in the envelope within 0.2° RMS of the truth.
HEADING_RMS_DEG = 0.2
YAW_BIAS_DEG, LAG_S = 2.0, 0.02
#: Each format's magnetometer unit, in gauss (the simulation's): milligauss, gauss, microtesla.
RAW_SCALE = {"dataflash": 1000.0, "ulog": 1.0, "ros2": 100.0}


@pytest.fixture(scope="module")
def flight():
    return simulate_vehicle_flight(60.0, yaw_bias_deg=YAW_BIAS_DEG, lag_s=LAG_S)


@pytest.fixture(scope="module")
def logs(flight, tmp_path_factory):
    """The flight as an ArduPilot text log, a PX4 ULog and a ROS 2 bag."""
    folder = tmp_path_factory.mktemp("flight")
    paths = {"dataflash": folder / "flight.log", "ulog": folder / "flight.ulg", "ros2": folder / "bag"}
    write_text(paths["dataflash"], flight_messages(flight.flight, gps_minus_utc=GPS_MINUS_UTC))
    write_ulog(paths["ulog"], flight_topics(flight.flight), info=INFO)
    write_flight_bag(paths["ros2"], flight.flight)
    return paths


def rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


@pytest.mark.parametrize("kind", ["dataflash", "ulog", "ros2"])
def test_done_when_the_log_alone_gives_the_heading(kind, logs, tmp_path, capsys):
    output = tmp_path / "cal.json"
    assert main(["fit", str(logs[kind]), "--method", "orientations", "--heading-offset", "-o", str(output)]) == 0
    captured = capsys.readouterr()
    assert "WMM-2010's at the log's median GPS position" in captured.err
    error = heading_error_deg(Calibration.load(output), raw_scale=RAW_SCALE[kind])
    assert rms(error) < HEADING_RMS_DEG, (kind, rms(error))
    document = json.loads(output.read_text())
    # The WMM at the logged position and date is the simulation's field (WMM2010, Montevideo, 2012-07-01).
    field = document["reference_field"]
    assert field["model"] == "WMM-2010" and field["units"] == "uT"
    np.testing.assert_allclose([field["north"], field["east"], field["down"]], MONTEVIDEO_2012_FIELD_NED_UT, atol=0.005)
    # The yaw bias: true yaw = logged yaw + offset, to within 4 standard deviations (and 0.2°: the
    # attitude noise and the lag's yaw share, 20 ms at the path's mean yaw rate of 9°/s).
    orientations = document["orientations"]
    offset, std = orientations["heading_offset_deg"], orientations["heading_offset_std_deg"]
    assert abs(offset + YAW_BIAS_DEG) < max(4 * std, 0.2), (offset, std)
    attitude = orientations["attitude"]
    assert attitude["logged"] and not attitude["reference"] and attitude["rows"] == 3000
    assert attitude["lag_assumed_s"] == 0.0
    # How far the attitudes are trusted: their 0.5° of noise about each axis shows as about
    # 0.5·√2 = 0.71° across the field, with the magnetometer's 2 mG (0.5°) on top: 0.87°.
    assert 0.7 < attitude["residual_angle_rms_deg"] < 1.2
    # The residuals find the 20 ms lag the log has (within 4 jackknife standard errors).
    assert abs(attitude["lag_estimate_s"] - LAG_S) < 4 * attitude["lag_std_s"] + 0.002
    assert "attitude trust" in captured.out and "lag assumed none" in captured.out


def test_done_when_verbatim_on_an_unbiased_ardupilot_text_log(tmp_path, capsys):
    # The command as it stands, on a flight whose logged yaw has noise and the lag but no bias.
    flight = simulate_vehicle_flight(60.0, lag_s=LAG_S, seed=12)
    path, output = tmp_path / "flight.log", tmp_path / "cal.json"
    write_text(path, flight_messages(flight.flight, gps_minus_utc=GPS_MINUS_UTC))
    assert main(["fit", str(path), "--method", "orientations", "-o", str(output)]) == 0
    assert rms(heading_error_deg(Calibration.load(output), raw_scale=1000.0)) < HEADING_RMS_DEG
    assert "written" in capsys.readouterr().out


@pytest.fixture(scope="module")
def ulog(logs):
    return read_log(logs["ulog"])


def test_without_the_heading_offset_the_yaw_bias_stays_in_the_heading(ulog):
    result = calibrate(ulog, Settings(method="orientations"))
    error = heading_error_deg(result.calibration)
    # A logged yaw 2° east of the truth turns the calibrated frame back: the heading errs by most
    # of the bias (a turn about the world's vertical is a body-fixed turn only when level, so K
    # absorbs a part of it at the tilts of the flight).
    assert YAW_BIAS_DEG / 2 < np.mean(error) < YAW_BIAS_DEG and rms(error) > 5 * HEADING_RMS_DEG


def test_an_explicit_field_overrides_the_log_and_a_wrong_one_is_refused(ulog):
    moved = EarthField.from_model(geomagnetic_field(-36.0, -57.0, 0.0, "2012-07-01"))  # 1° from Montevideo
    result = calibrate(ulog, Settings(method="orientations", heading_offset=True, earth_field=moved))
    assert result.earth_field is moved
    assert result.orientations["field_ned"] == pytest.approx(list(moved.ned))
    assert not any("the log's median GPS position" in note for note in result.notes)
    # Berlin's field (dip +68°, not -40°): a full K absorbs it only by mirroring the frame, which
    # no sensor does, so the result is refused, naming the field as what to check.
    berlin = EarthField.from_model(geomagnetic_field(52.51, 13.32, 0.0, "2012-07-01"))
    with pytest.raises(MirrorImageError, match="check the field"):
        calibrate(ulog, Settings(method="orientations", heading_offset=True, earth_field=berlin))


def error_line(argv: list[str], capsys) -> str:
    """The one error line of a run that exits 2 (after the reader's notes)."""
    assert main(argv) == 2
    lines = capsys.readouterr().err.splitlines()
    errors = [line for line in lines if line.startswith("rumbo: error: ")]
    assert len(errors) == 1 and lines[-1] == errors[0], lines
    return errors[0]


def test_a_log_without_gps_gets_one_line_and_exit_2(flight, tmp_path, capsys):
    path = tmp_path / "no_gps.log"
    write_text(path, [message for message in flight_messages(flight.flight) if message[0] != "GPS"])
    error = error_line(["fit", str(path), "--method", "orientations"], capsys)
    assert "has no GPS position or date" in error and "--field N,E,D" in error and "--location" in error


def test_without_gps_the_field_or_the_site_is_enough(flight, tmp_path, capsys):
    path = tmp_path / "no_gps.ulg"
    write_ulog(path, [topic for topic in flight_topics(flight.flight) if topic[0] != "sensor_gps"], info=INFO)
    field = ",".join(f"{value:.4f}" for value in MONTEVIDEO_2012_FIELD_NED_UT)
    assert main(["fit", str(path), "--method", "orientations", "--heading-offset", "--field", field, "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["units"] == "uT" and "reference_field" not in document
    assert rms(heading_error_deg(Calibration.from_dict(document))) < HEADING_RMS_DEG
    site = ["--location", "-34.90,-56.16", "--date", "2012-07-01", "--heading-offset", "--json"]
    assert main(["fit", str(path), "--method", "orientations", *site]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["reference_field"]["model"] == "WMM-2010"
    assert rms(heading_error_deg(Calibration.from_dict(document))) < HEADING_RMS_DEG


def test_field_units_apply_to_the_field_from_the_log(ulog):
    result = calibrate(ulog, Settings(method="orientations", heading_offset=True, field_units="gauss"))
    assert result.calibration.units == "gauss"
    assert result.calibration.field_strength == pytest.approx(np.linalg.norm(MONTEVIDEO_2012_FIELD_NED_UT) / 100, 1e-4)


def test_an_accelerating_vehicle_is_down_weighted():
    log, logged, accelerating = accelerating_log()
    field = EarthField(np.array(MONTEVIDEO_2012_FIELD_NED_UT))
    result = calibrate(log, Settings(method="orientations", earth_field=field))
    weights = result.orientations["attitude"]["weights"]
    assert weights["halved_by_acceleration"] == int(accelerating.sum()) and weights["halved_by_turning"] == 0
    # The same fit without the weights (Huber only) keeps a third of the log's 3° tilt error.
    plain = OrientationCalibrator(field_ned=field.ned).fit(log.magnetometer, logged)
    steady = OrientationCalibrator(field_ned=field.ned).fit(log.magnetometer[~accelerating], logged[~accelerating])
    weighted, unweighted, ideal = (rms(heading_error_deg(c)) for c in (result.calibration, plain.calibration_,
                                                                         steady.calibration_))  # fmt: skip
    assert weighted < HEADING_RMS_DEG < unweighted
    # Each accelerating row keeps a weight of 0.25 / (0.25 + (5 x 0.45)^2) = 0.047: a residue of the error.
    assert ideal < weighted < unweighted / 4


def test_field_of_log_takes_the_median_position_and_the_first_date():
    from rumbo.pipeline.flight_log import field_of_log

    start = datetime.datetime(2020, 3, 1, 23, 59, 50, tzinfo=datetime.timezone.utc)
    position = np.array([[-16.5, 179.999, 10.0], [np.nan] * 3, [-16.5, -179.999, 30.0], [-16.5, 179.998, np.nan]])
    log = SensorLog(np.zeros((4, 3)), position=position, start_utc=start, source="fiji.bin")
    field, note = field_of_log(log, Settings(method="orientations"), "--method orientations")
    expected = geomagnetic_field(-16.5, 179.999, 20.0, start)
    assert field.geomagnetic.longitude_deg == pytest.approx(179.999)  # across the antimeridian, not 0
    np.testing.assert_allclose(field.ned, expected.vector("uT"))
    assert "2020-03-01" in note and "WMM-2020" in note
    dated = SensorLog(np.zeros((4, 3)), position=position, source="x.bin")
    with pytest.raises(InputError, match="x.bin has no date: give --field"):
        field_of_log(dated, Settings(method="orientations"), "--method orientations")


def test_broad_with_the_optical_reference_as_the_logged_attitude(shared_data):
    # BROAD (Berlin): opt_quat as the log's attitude, the WMM field at TU Berlin in 2020, the
    # optical frame's heading left to --heading-offset. The IMU's magnetometer is factory
    # calibrated, so the fit can only align it: it must not make the world-frame heading spread
    # worse than raw. The reference frame is aligned with magnetic north (within ±1.5°, BROAD's
    # README), so the offset is the declination there (+4.4°) within that. The magnetometer lags
    # the optical reference by about 14 ms (BROAD's README): the residuals show the attitude early.
    berlin = EarthField.from_model(geomagnetic_field(52.512, 13.327, 50.0, "2020-06-01"))
    for trial in ("02_undisturbed_slow_rotation_B", "05_undisturbed_slow_rotation_with_breaks_B"):
        log = read_log(shared_data("broad", f"{trial}.hdf5"))
        result = calibrate(log, Settings(method="orientations", earth_field=berlin, heading_offset=True))
        attitude = result.orientations["attitude"]
        assert attitude["reference"] and attitude["source"] == "optical reference (BROAD opt_quat)"
        known = np.isfinite(log.attitude).all(axis=1)
        raw = world_field(log.magnetometer[known], log.attitude[known])
        calibrated = world_field(result.calibration.apply(log.magnetometer[known]), log.attitude[known])
        assert calibrated.heading_spread_deg <= raw.heading_spread_deg, trial
        assert calibrated.dip_deg == pytest.approx(berlin.inclination_deg, abs=0.5)
        assert abs(result.orientations["heading_offset_deg"] - berlin.geomagnetic.declination_deg) < 1.5
        assert -0.020 < attitude["lag_estimate_s"] < -0.010 and attitude["lag_std_s"] < 0.002


def test_an_unhealthy_estimator_is_left_out(flight, tmp_path):
    # For 10 s of the flight the EKF's yaw is 10° off and its estimator_status says so (no
    # attitude solution); the tilt stays right, so only the flag can tell.
    path = tmp_path / "glitch.ulg"
    write_ulog(path, glitch_topics(flight.flight), info=INFO)
    log = read_log(path)
    settings = Settings(method="orientations", heading_offset=True)
    result = calibrate(log, settings)
    weights = result.orientations["attitude"]["weights"]
    assert weights["health_checked"] and 490 <= weights["left_out_unhealthy"] <= 510  # 10 s at 50 Hz, ± a step
    assert rms(heading_error_deg(result.calibration)) < HEADING_RMS_DEG
    blind = calibrate(dataclasses.replace(log, extra={}), settings)  # the same log without the flags
    assert rms(heading_error_deg(blind.calibration)) > 5 * rms(heading_error_deg(result.calibration))


def test_a_table_rumbo_apply_wrote_keeps_the_attitude(ulog, tmp_path, capsys):
    # rumbo apply writes the log's attitude as attitude_qw..qz beside the field: a fit on that table
    # uses it (a CSV has no GPS date, so the site is given).
    identity = tmp_path / "identity.json"
    Calibration(np.zeros(3), np.eye(3), units="gauss", raw_units="gauss").save(identity)
    table = tmp_path / "applied.csv"
    assert main(["apply", str(identity), str(ulog.source), "-o", str(table)]) == 0
    site = ["--location", "-34.90,-56.16", "--date", "2012-07-01", "--heading-offset", "--json"]
    capsys.readouterr()
    assert main(["fit", str(table), "--method", "orientations", *site]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["orientations"]["attitude"]["source"] == "columns qw,qx,qy,qz (body FRD to NED)"
    assert rms(heading_error_deg(Calibration.from_dict(document))) < HEADING_RMS_DEG


def test_a_log_whose_attitude_is_never_known():
    turned = np.random.default_rng(0).normal(size=(20, 3))  # a sensor that moved (one that did not is told so first)
    log = SensorLog(turned, attitude=np.full((20, 4), np.nan), attitude_source="ArduPilot ATT", source="x.bin")
    with pytest.raises(InputError, match="x.bin: its attitude .ArduPilot ATT. is unknown at every sample"):
        calibrate(log, Settings(method="orientations", earth_field=EarthField(np.array([17.0, -3.0, -15.0]))))
