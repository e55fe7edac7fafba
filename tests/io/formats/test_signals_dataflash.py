"""ArduPilot DataFlash: IMU gyroscope, ATT/XKQ attitude, GPS position and UTC, BAT/CURR current,
CTUN/RCOU throttle and metadata of a simulated flight written by tests/support/dataflash_writer.py."""

from __future__ import annotations

import datetime

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.io import read_log

pytest.importorskip("pymavlink")
from support.dataflash_writer import FLIGHT_PARAMETERS, flight_messages, write_bin, write_text  # noqa: E402
from support.flight_support import check_signals, simulate_flight  # noqa: E402

F32 = np.finfo(np.float32).eps
UTC = datetime.timezone.utc


@pytest.fixture(scope="module")
def flight():
    return simulate_flight(seconds=8.0)


def _quantum(attitude="ATT"):
    # float32 IMU and BAT; ATT in float32 degrees (yaw up to 360°: 360·eps/2 degrees) or
    # centidegrees (ATT_OLD: 0.005°); GPS in 1e-7 degrees and centimetres; CURR in centiamperes.
    attitude_quantum = {"ATT": np.radians(360 * F32), "ATT_OLD": np.radians(0.005 * np.sqrt(3)), "XKQ": 4 * F32}
    return {
        "gyroscope": F32,
        "accelerometer": 12 * F32 / 9.80665,
        "attitude": attitude_quantum[attitude],
        "position": (0.5e-7, 0.5e-7, 0.005),
        "current": 40 * F32,
        "throttle": F32,
    }


@pytest.mark.parametrize("write", [write_bin, write_text], ids=["bin", "log"])
def test_every_signal_matches_the_flight(tmp_path, flight, write):
    path = tmp_path / ("flight.bin" if write is write_bin else "flight.log")
    write(path, flight_messages(flight))
    log = read_log(path)
    quantum = _quantum()
    if write is write_text:  # the text log holds 9 significant digits of each value
        quantum.update(
            gyroscope=5e-9, accelerometer=5e-9, attitude=np.radians(360 * 5e-9), current=40 * 5e-9, throttle=5e-9
        )
    check_signals(log, flight, attitude_every=40, quantum=quantum)
    np.testing.assert_allclose(log.magnetometer, np.round(flight.at_magnetometer("magnetometer_gauss") * 1000), atol=0)
    assert log.attitude_source == "ArduPilot ATT"
    assert abs((log.start_utc - flight.start_utc()).total_seconds()) < 1e-3  # GPS time is in milliseconds
    assert log.metadata["vehicle"] == "003A0021 3331510A 39363430" and log.metadata["system_id"] == "7"
    assert log.metadata["compass"] == "97539" and log.metadata["firmware"].startswith("ArduCopter V4.5.7")
    assert log.metadata["hardware"] == "CubeOrange" and log.metadata["format"] == "dataflash"


@pytest.mark.parametrize(
    ("options", "source"),
    [
        ({"attitude": "XKQ", "throttle": "RCOU"}, "ArduPilot XKQ"),
        ({"attitude": "ATT_OLD", "current": "CURR"}, "ArduPilot ATT"),
    ],
)
def test_older_and_other_messages(tmp_path, flight, options, source):
    path = tmp_path / "flight.bin"
    write_bin(path, flight_messages(flight, **options))
    log = read_log(path)
    quantum = _quantum(options["attitude"])
    if options.get("current") == "CURR":
        quantum["current"] = 0.005  # centiamperes
        assert any("centiamperes" in note for note in log.notes)
    if options.get("throttle") == "RCOU":
        # PWM in whole microseconds over MOT_PWM_MIN..MAX = 1100..1900: half a step of 1/800.
        quantum["throttle"] = 0.5 / 800
        assert "RCOU (mean of C1, C2, C3, C4)" in " ".join(log.notes)
    check_signals(log, flight, attitude_every=40, quantum=quantum)
    assert log.attitude_source == source


@pytest.mark.parametrize(
    ("utc", "offset"),
    [
        (datetime.datetime(2012, 3, 1, 10, 0, tzinfo=UTC), 15),
        (datetime.datetime(2015, 8, 1, 10, 0, tzinfo=UTC), 17),
        (datetime.datetime(2016, 12, 31, 23, 59, 30, tzinfo=UTC), 17),
    ],
)
def test_utc_from_gps_time_uses_the_leap_seconds_of_the_date(tmp_path, utc, offset):
    flight = simulate_flight(seconds=2.0, utc_at_boot=utc)
    path = tmp_path / "flight.bin"
    write_bin(path, flight_messages(flight, gps_minus_utc=offset))
    assert abs((read_log(path).start_utc - flight.start_utc()).total_seconds()) < 1e-3


def test_attitude_convention_against_a_closed_form(tmp_path):
    # ATT roll 10°, pitch 20°, yaw 30° is R = Rz(30) Ry(20) Rx(10), body FRD → NED: at rest the
    # accelerometer reads g·(sin θ, −sin φ cos θ, −cos φ cos θ) (specific force, up).
    messages = [("PARM", [0, "SYSID_THISMAV", 1.0])]
    for i in range(20):
        t = 1_000_000 + 20_000 * i
        messages.append(("ATT", [t, 0.0, 10.0, 0.0, 20.0, 0.0, 30.0, 3]))
        messages.append(("MAG", [t, 0, 200, 0, 400, 0, 0, 0, 0, 0, 0, 1, t]))
    path = tmp_path / "level.bin"
    write_bin(path, messages)
    attitude = Rotation.from_quat(read_log(path).attitude[:, [1, 2, 3, 0]])
    phi, theta = np.radians(10.0), np.radians(20.0)
    expected = 9.80665 * np.array([np.sin(theta), -np.sin(phi) * np.cos(theta), -np.cos(phi) * np.cos(theta)])
    np.testing.assert_allclose(attitude.inv().apply([0.0, 0.0, -9.80665]), np.tile(expected, (20, 1)), atol=1e-5)


def test_no_fix_damaged_attitude_and_unknown_motors_are_notes(tmp_path, flight):
    messages = flight_messages(flight, throttle="RCOU")
    damaged = []
    for name, values in messages:
        if name == "GPS":
            values = [*values[:2], 1, *values[3:]]  # Status 1: no fix
        if name == "PARM" and str(values[1]).startswith("SERVO"):
            continue  # no SERVOn_FUNCTION: which RCOU channels are motors is unknown
        damaged.append((name, values))
    path = tmp_path / "flight.bin"
    write_bin(path, damaged)
    raw = path.read_bytes().replace(b"QffffffB", b"QfnffffB", 1)  # ATT.Roll declared as 4 characters of text
    path.write_bytes(raw)
    log = read_log(path)
    notes = " ".join(log.notes)
    assert log.position is None and "position (GPS.Lat/Lng/Alt) has fewer than two usable samples" in notes
    assert log.throttle is None and "no SERVOn_FUNCTION parameter names a motor" in notes
    assert log.attitude is None and "ATT fields that should be numbers are not" in notes
    assert log.gyroscope is not None and log.start_utc is not None  # GPS time without a fix still counts
    assert "MOT_PWM_MIN" in FLIGHT_PARAMETERS


def test_rumbo_apply_writes_the_signals(tmp_path, flight):
    from rumbo.cli import main
    from rumbo.io import read_delimited
    from rumbo.model import Calibration

    path = tmp_path / "flight.bin"
    write_bin(path, flight_messages(flight))
    cal = tmp_path / "cal.json"
    Calibration(np.zeros(3), np.eye(3), 1.0, "mgauss", "mgauss", "identity").save(cal)
    out = tmp_path / "out.csv"
    assert main(["apply", str(cal), str(path), "-o", str(out)]) == 0
    table, log = read_delimited(out), read_log(path)
    header = out.read_text().splitlines()[0].split(",")
    assert {"gx", "attitude_qz", "latitude_deg", "current", "throttle"} <= set(header)
    # the CSV reader reads the columns back into the same signals (issue 14: CSV column roles)
    np.testing.assert_allclose(table.gyroscope, log.gyroscope, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(table.attitude, log.attitude, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(table.position, log.position, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(table.current, log.current, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(table.throttle, log.throttle, rtol=1e-9, atol=1e-12)
