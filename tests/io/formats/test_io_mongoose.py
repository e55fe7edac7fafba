"""The seed's own board (issue 14, item 1): every PRINT_* combination of the Mongoose firmware.

``printdata`` below writes what ``ckdevices_Mongoose9DOF_Base_AHRS_1_1/Output.pde`` prints,
from the sensor registers of a simulated board, with the firmware's own corrections
(``mongooseCalibrate``'s offsets, the accelerometer's sign flip, the gyroscope gain) and
Arduino's ``Serial.print`` formatting (two decimals for floats, ints as ints).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from rumbo.errors import FileFormatError
from rumbo.io import read_log, write_delimited
from rumbo.io.formats import detect_format
from rumbo.io.formats.mongoose import parse_mongoose_line
from rumbo.io.formats.uquad import GYROSCOPE_LSB_PER_DPS
from rumbo.pipeline import calibrate
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording

#: mongooseCalibrate()'s offsets in the firmware (counts; the gyroscope's in deg/s).
ACCEL_OFFSET = np.array([-2.0, -27.0, -15.0])
GYRO_OFFSET = np.array([1.0, 0.0, -0.5])
MAG_OFFSET = np.array([-7.5, -116.0, 15.5])
SWITCHES = ("PRINT_EULER", "PRINT_SENSOR_DATA", "PRINT_SENSOR_DATA_RAW", "PRINT_DCM")


def _float(value: float) -> str:
    return f"{value:.2f}"  # Serial.print(float): two decimals


def printdata(switches: dict[str, bool], accel_raw, gyro_raw, mag_raw, angles_rad, dcm) -> str:
    """One line of the firmware's printdata() for these sensor registers."""
    accel = -(accel_raw - ACCEL_OFFSET)  # Read_Accel: subtract the offset, *= -1 * SENSOR_SIGN
    gyro = gyro_raw / GYROSCOPE_LSB_PER_DPS - GYRO_OFFSET
    mag = mag_raw - MAG_OFFSET  # getValues (x_scale = 1) minus the hard-iron offset
    line = "!"
    if switches["PRINT_EULER"]:
        line += "ANG:," + ",".join(_float(math.degrees(a)) for a in angles_rad)
    if switches["PRINT_SENSOR_DATA"]:
        line += ",SEN:," + ",".join(_float(v) for v in accel) + "," + ",".join(_float(v) for v in gyro)
        line += "," + ",".join(str(int(v)) for v in mag)  # (int)sen_data.magnetom_x
        line += f",{_float(2.15)},215,101325"
    if switches["PRINT_SENSOR_DATA_RAW"]:
        line += ",RAW:," + ",".join(str(int(v)) for v in (*accel_raw, *gyro_raw, *mag_raw))
    if switches["PRINT_DCM"]:
        line += ",DCM:" + ",".join(str(int(v * 10_000_000)) for v in dcm.ravel())
    return line


@pytest.fixture(scope="module")
def board():
    """Registers of a hand-turned board: HMC5883L counts with hard and soft iron, ADXL345 at 256 counts/g."""
    recording = simulate_recording(
        Magnetometer(hard_iron=[-120.0, 60.0, 35.0], scale=[1.05, 0.97, 1.0], gain=390.0, noise=2.0, quantise=True),
        n=600,
        attitude="tumble",
        accelerometer=Accelerometer(gravity=256.0, noise=2.0),
        seed=14,
    )
    rng = np.random.default_rng(5)
    gyro = np.round(rng.normal(0.0, 300.0, size=(600, 3)))
    accel = np.round(recording.accelerometer)
    matrices = recording.attitude.as_matrix()
    angles = recording.attitude.as_euler("ZYX")[:, ::-1]  # roll, pitch, yaw
    return recording.magnetometer, accel, gyro, angles, matrices


def _write(path, board, switches):
    mag, accel, gyro, angles, matrices = board
    lines = [printdata(switches, a, g, m, e, d) for m, a, g, e, d in zip(mag, accel, gyro, angles, matrices)]
    path.write_text("ckdevices Mongoose Base AHRS firmware v1.1\r\n" + "\r\n".join(lines) + "\r\n")


COMBINATIONS = [dict(zip(SWITCHES, values)) for values in itertools.product((False, True), repeat=4)]


@pytest.mark.parametrize("switches", COMBINATIONS, ids=lambda s: "+".join(k[6:] for k, v in s.items() if v) or "none")
def test_every_switch_combination_fits_as_the_same_samples_in_csv(tmp_path, board, switches):
    mag, accel, gyro, *_ = board
    path = tmp_path / "board.txt"
    _write(path, board, switches)
    if not (switches["PRINT_SENSOR_DATA"] or switches["PRINT_SENSOR_DATA_RAW"]):
        if switches["PRINT_EULER"] or switches["PRINT_DCM"]:
            with pytest.raises(FileFormatError, match="PRINT_SENSOR_DATA_RAW"):
                read_log(path, format="mongoose")
        return
    assert detect_format(path) == "mongoose"
    log = read_log(path, format="mongoose")
    if switches["PRINT_SENSOR_DATA_RAW"]:  # preferred: the registers before the firmware's corrections
        same_mag, same_accel = mag, accel
        same_gyro = np.radians(gyro / GYROSCOPE_LSB_PER_DPS)
        assert "RAW: words" in log.notes[0]
    else:  # SEN: the firmware's corrected values, the accelerometer's sign turned back to specific force
        same_mag = np.trunc(mag - MAG_OFFSET)
        same_accel = np.round(accel - ACCEL_OFFSET, 2)
        same_gyro = np.radians(np.round(gyro / GYROSCOPE_LSB_PER_DPS - GYRO_OFFSET, 2))
        assert "SEN: words" in log.notes[0] and "mongooseCalibrate" in log.notes[0]
    np.testing.assert_array_equal(log.magnetometer, same_mag)
    np.testing.assert_allclose(log.accelerometer, same_accel, rtol=0, atol=1e-9)
    np.testing.assert_allclose(log.gyroscope, same_gyro, rtol=0, atol=1e-12)
    if switches["PRINT_EULER"] or switches["PRINT_DCM"]:
        assert {"board_roll_deg", "board_pitch_deg", "board_yaw_deg"} <= set(log.extra)

    csv = tmp_path / "same.csv"
    columns = {"mx": same_mag[:, 0], "my": same_mag[:, 1], "mz": same_mag[:, 2]}
    columns.update({"ax": same_accel[:, 0], "ay": same_accel[:, 1], "az": same_accel[:, 2]})
    write_delimited(csv, columns)
    from_board = calibrate(log).calibration
    from_csv = calibrate(read_log(csv)).calibration
    assert from_board.allclose(from_csv, rtol=1e-9, atol=1e-9)


def test_the_angles_come_from_dcm_without_ang(tmp_path, board):
    path = tmp_path / "board.txt"
    _write(
        path,
        board,
        {"PRINT_EULER": False, "PRINT_SENSOR_DATA": False, "PRINT_SENSOR_DATA_RAW": True, "PRINT_DCM": True},
    )
    log = read_log(path)
    angles = np.degrees(board[3])
    # DCM entries are printed as integers x 1e7: the angles agree to about 1e-5 degrees.
    np.testing.assert_allclose(log.extra["board_roll_deg"], angles[:, 0], atol=1e-4)
    np.testing.assert_allclose(log.extra["board_pitch_deg"], angles[:, 1], atol=1e-4)
    np.testing.assert_allclose(log.extra["board_yaw_deg"], angles[:, 2], atol=1e-4)


def test_a_level_board_reads_specific_force_from_raw_and_from_sen():
    """Level and at rest, the ADXL345's RAW z is about -256 (specific force, rumbo's convention);
    SEN prints the DCM's gravity direction, +256 after the offset: the reader turns it back."""
    accel_raw = np.array([-2.0, -27.0, -271.0])  # (0, 0, -256) counts plus the firmware's offsets
    line = printdata(
        dict.fromkeys(SWITCHES, True), accel_raw, np.zeros(3), np.array([200.0, 0.0, 300.0]), np.zeros(3), np.eye(3)
    )
    assert ",SEN:,-0.00,-0.00,256.00," in line or ",SEN:,0.00,0.00,256.00," in line
    raw = parse_mongoose_line(line)
    sen = parse_mongoose_line(line.split(",RAW:")[0])
    assert raw.words == "RAW" and raw.accelerometer[2] == -271.0
    assert sen.words == "SEN" and sen.accelerometer == pytest.approx((0.0, 0.0, -256.0))


def test_razor_style_an_lines_and_the_older_ang_form():
    razor = parse_mongoose_line("!ANG:1.25,-0.50,123.40,AN:380,375,372,12,-3,250,-120,33,410")
    assert razor.words == "AN" and razor.magnetometer == (-120.0, 33.0, 410.0)
    assert razor.accelerometer == (12.0, -3.0, 250.0) and razor.gyroscope is None
    assert dict(razor.extra)["gyro_x_counts"] == 380.0 and dict(razor.extra)["board_roll_deg"] == 1.25
    older = parse_mongoose_line("!ANG:1.50,-2.25,181.00,RAW:,1,2,3,4,5,6,7,8,9,***")
    assert older.magnetometer == (7.0, 8.0, 9.0) and dict(older.extra)["board_yaw_deg"] == 181.0


def test_a_mixed_capture_keeps_the_raw_lines(tmp_path):
    path = tmp_path / "mixed.txt"
    raw = "!ANG:,0.00,0.00,0.00,RAW:,0,0,-256,0,0,0,{},{},{}"
    sen = "!ANG:,0.00,0.00,0.00,SEN:,0,0,256,0,0,0,{},{},{},0,0,0"
    rng = np.random.default_rng(0)
    lines = [(raw if k % 4 else sen).format(*rng.integers(-300, 300, 3)) for k in range(40)]
    path.write_text("\n".join(["!ERR: Error reading accelerometer info!", *lines]) + "\n")
    log = read_log(path)
    assert len(log) == 30
    assert any("skipped 10 lines without RAW: words" in note for note in log.notes)
    assert any("skipped 1 malformed line" in note for note in log.notes)
