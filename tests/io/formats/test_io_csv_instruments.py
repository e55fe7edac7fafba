"""CSV files as instruments write them (issue 14, item 3), the new column roles, and text-log
body frames (item 4): each file below has the shape a real logger gives."""

from __future__ import annotations

import io
import math
import sys
import warnings

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import DataWarning, FileFormatError, InputError
from rumbo.io import read_log, write_delimited
from rumbo.io.formats.delimited import parse_delimited
from rumbo.io.sensitivity import parse_units, part_sensitivity


def _rows(rng, n=40):
    return np.round(rng.normal(0.0, 30.0, size=(n, 3)), 3)


def test_grouped_headings_over_axis_names(tmp_path, rng):
    """A motion-capture export: 'Time (s);Vicon Orientation;;;;IMU Acceleration;;;...' over ';w;x;y;z;x;y;z...'."""
    mag, acc = _rows(rng), _rows(rng)
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (len(mag), 1))
    lines = [
        "Time (s);Vicon Orientation;;;;IMU Acceleration;;;IMU Magnetometer;;",
        ";w;x;y;z;x;y;z;x;y;z",
    ]
    lines += [";".join(f"{v:g}" for v in (0.01 * k, *quat[k], *acc[k], *mag[k])) for k in range(len(mag))]
    path = tmp_path / "vicon.csv"
    path.write_text("\n".join(lines) + "\n")
    log = read_log(path)
    np.testing.assert_array_equal(log.magnetometer, mag)
    np.testing.assert_array_equal(log.accelerometer, acc)
    np.testing.assert_allclose(log.time, 0.01 * np.arange(len(mag)))
    # The orientation is the motion capture's, in its own world frame: a column, not an attitude.
    assert log.attitude is None and "Vicon Orientation w" in log.extra


def test_units_row_trailing_delimiter_comments_and_a_title(tmp_path, rng):
    mag = _rows(rng)
    lines = ["Magnetometer logger v2.1 export", "% exported 2024-05-01", "t,mx,my,mz,", "ms,nT,nT,nT,"]
    lines += [f"{10 * k},{mag[k, 0]},{mag[k, 1]},{mag[k, 2]}," for k in range(len(mag))]
    lines.insert(8, "# a comment in the middle")
    path = tmp_path / "logger.csv"
    path.write_text("\n".join(lines) + "\n")
    log = read_log(path)
    np.testing.assert_array_equal(log.magnetometer, mag)
    assert log.magnetometer_units == "nT"  # the units row names the magnetometer's unit
    np.testing.assert_allclose(log.time, 0.01 * np.arange(len(mag)))  # ms read as seconds
    assert any("skipped 1 line before the header" in note for note in log.notes)
    assert read_log(path, units="uT").magnetometer[0, 0] == pytest.approx(mag[0, 0] / 1000.0)  # converted


def test_units_in_the_header_and_rumbo_units(tmp_path, rng):
    mag, acc, gyro = _rows(rng), _rows(rng) / 30.0, _rows(rng)
    path = tmp_path / "phone.csv"
    columns = {"Time [ms]": 5.0 * np.arange(len(mag))}
    columns.update({f"Mag{axis} (uT)": mag[:, k] for k, axis in enumerate("XYZ")})
    columns.update({f"Acc {axis} (m/s^2)": acc[:, k] * 9.80665 for k, axis in enumerate("xyz")})
    columns.update({f"Gyro {axis} (deg/s)": gyro[:, k] for k, axis in enumerate("XYZ")})
    write_delimited(path, columns)
    log = read_log(path)
    assert log.magnetometer_units == "uT" and log.accelerometer_units == "g"
    np.testing.assert_allclose(log.accelerometer, acc, rtol=1e-9)
    np.testing.assert_allclose(log.gyroscope, np.radians(gyro), rtol=1e-9)
    np.testing.assert_allclose(log.time, 0.005 * np.arange(len(mag)))


def test_skip_rows_and_header_rows_for_what_cannot_be_told(tmp_path, rng):
    mag = _rows(rng)
    body = "\n".join(",".join(f"{v:g}" for v in row) for row in mag)
    path = tmp_path / "bare.txt"
    path.write_text("recorded with Magneto, three axes\n" + body + "\n")
    with pytest.raises(FileFormatError, match="--skip-rows 1"):
        read_log(path)
    np.testing.assert_array_equal(read_log(path, skip_rows=1).magnetometer, mag)
    four = tmp_path / "four.csv"
    names = "Sensor,Magnetometer,Magnetometer,Magnetometer\naxis,x,y,z\nunit,uT,uT,uT\nfilter,raw,raw,raw\n"
    four.write_text(names + "\n".join(f"{k}," + ",".join(f"{v:g}" for v in row) for k, row in enumerate(mag)) + "\n")
    with pytest.raises(FileFormatError, match="4 text rows before the data; give --header-rows"):
        read_log(four)
    log = read_log(four, header_rows=4)  # names over names over units over names: joined, the units row kept
    np.testing.assert_array_equal(log.magnetometer, mag)
    assert log.magnetometer_units == "uT"


def test_standard_input(monkeypatch, rng, capsys):
    mag = _rows(rng, 60)
    text = "mx,my,mz\n" + "\n".join(",".join(f"{v:g}" for v in 200.0 * row / np.linalg.norm(row)) for row in mag)
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(text.encode())))
    log = read_log("-")
    assert log.source == "standard input" and len(log) == 60
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(text.encode())))
    assert main(["fit", "-", "--quiet"]) == 0
    assert "method" in capsys.readouterr().out
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(b"mx,my,mz\n")))
    with pytest.raises(FileFormatError, match="standard input has a header but no data"):
        read_log("-")


def test_gyroscope_current_throttle_attitude_position_columns(tmp_path, rng):
    n = 50
    mag, gyro = _rows(rng, n), rng.normal(0.0, 0.5, size=(n, 3))
    q = rng.normal(size=(n, 4))
    columns = {"t": np.arange(n) * 0.02, "mx": mag[:, 0], "my": mag[:, 1], "mz": mag[:, 2]}
    columns.update({"gyro_x": gyro[:, 0], "gyro_y": gyro[:, 1], "gyro_z": gyro[:, 2]})
    columns.update({"current": np.linspace(0, 20, n), "throttle": np.linspace(1100, 1900, n)})
    columns.update({"reference_qw": q[:, 0], "reference_qx": q[:, 1], "reference_qy": q[:, 2], "reference_qz": q[:, 3]})
    columns.update({"lat": np.full(n, -34.9), "lon": np.full(n, -56.2), "alt": np.full(n, 43.0)})
    columns.update({"yaw_deg": np.zeros(n)})
    path = tmp_path / "flight.csv"
    write_delimited(path, columns)
    # random quaternions beside a random gyroscope: the reference check rightly finds no convention that fits
    with pytest.warns(DataWarning, match="no common convention fits it"):
        log = read_log(path)
    np.testing.assert_allclose(log.gyroscope, gyro, rtol=1e-9)
    np.testing.assert_allclose(log.current, columns["current"])
    np.testing.assert_allclose(log.throttle, np.linspace(0.1, 0.9, n), atol=1e-12)  # PWM µs read as 0-1
    assert any("PWM" in note for note in log.notes)
    assert log.attitude_reference and np.allclose(np.linalg.norm(log.attitude, axis=1), 1.0)
    np.testing.assert_allclose(log.attitude, q / np.linalg.norm(q, axis=1, keepdims=True), rtol=1e-9)
    np.testing.assert_allclose(log.position, np.tile([-34.9, -56.2, 43.0], (n, 1)))
    assert "yaw_deg" in log.extra  # known-orientation fits read the Euler columns there


def test_gyroscope_units_declared_and_the_plausibility_warning(tmp_path, rng):
    n = 60
    dps = rng.normal(0.0, 200.0, size=(n, 3))  # a hand-turned board, in deg/s
    columns = {"mx": _rows(rng, n)[:, 0], "my": _rows(rng, n)[:, 1], "mz": _rows(rng, n)[:, 2]}
    columns.update({"gx": dps[:, 0], "gy": dps[:, 1], "gz": dps[:, 2]})
    path = tmp_path / "imu.csv"
    write_delimited(path, columns)
    with pytest.warns(DataWarning, match="look like deg/s; give --gyroscope-units deg/s"):
        read_log(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        log = read_log(path, gyroscope_units="deg/s")
    np.testing.assert_allclose(log.gyroscope, np.radians(dps), rtol=1e-9)
    with pytest.raises(FileFormatError, match="applies to CSV and MATLAB logs only"):
        read_log(tmp_path / "imu.csv", format="mongoose", gyroscope_units="deg/s")


def test_throttle_in_percent_and_out_of_range():
    log = parse_delimited("mx,my,mz,throttle\n1,2,3,0\n1,2,3,55\n")
    np.testing.assert_allclose(log.throttle, [0.0, 0.55])
    with pytest.raises(FileFormatError, match="throttle runs from 0 to 5000"):
        parse_delimited("mx,my,mz,throttle\n1,2,3,0\n1,2,3,5000\n")


def _level_log(path, z_up: bool, n=200, rng=None):
    """A board lying level and still: FRD reads (0, 0, -1 g); a z-up logger reads +1 g on z."""
    rng = np.random.default_rng(1) if rng is None else rng
    accelerometer = np.tile([0.0, 0.0, 1.0 if z_up else -1.0], (n, 1)) + rng.normal(0.0, 0.01, (n, 3))
    heading = np.linspace(0.0, 2 * np.pi, n)
    field = np.column_stack([20.0 * np.cos(heading), -20.0 * np.sin(heading), np.full(n, 40.0 * (-1 if z_up else 1))])
    columns = {"mx": field[:, 0], "my": field[:, 1], "mz": field[:, 2]}
    columns.update({"ax": accelerometer[:, 0], "ay": accelerometer[:, 1], "az": accelerometer[:, 2]})
    write_delimited(path, columns)


def test_a_z_up_log_warns_and_body_frame_flu_turns_it(tmp_path):
    path = tmp_path / "phone.csv"
    _level_log(path, z_up=True)
    with pytest.warns(DataWarning, match="reads \\+1 g on z.*--body-frame flu"):
        read_log(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        log = read_log(path, body_frame="flu")
    assert np.median(log.accelerometer[:, 2]) == pytest.approx(-1.0, abs=0.01)  # FRD: level reads -1 g
    assert np.median(log.magnetometer[:, 2]) == pytest.approx(40.0)  # every vector turned
    frd = tmp_path / "frd.csv"
    _level_log(frd, z_up=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        read_log(frd)  # a level FRD board: no warning


def test_body_frame_on_the_command_line_level_roll(tmp_path, capsys):
    """The issue's case: a z-up log taken as FRD gives roll near 180° for a level board."""
    path = tmp_path / "phone.csv"
    _level_log(path, z_up=True)
    cal = tmp_path / "cal.json"
    from rumbo.model import Calibration

    Calibration(np.zeros(3), np.eye(3), raw_units="counts").save(cal)
    assert main(["heading", str(path), "--calibration", str(cal), "-o", str(tmp_path / "as_frd.csv")]) == 0
    assert "rumbo: warning:" in capsys.readouterr().err
    assert (
        main(["heading", str(path), "--calibration", str(cal), "--body-frame", "flu", "-o", str(tmp_path / "flu.csv")])
        == 0
    )
    assert "warning" not in capsys.readouterr().err
    as_frd, flu = (
        np.genfromtxt(tmp_path / name, delimiter=",", names=True)["roll_deg"] for name in ("as_frd.csv", "flu.csv")
    )
    assert np.median(np.abs(as_frd)) > 170.0 and np.median(np.abs(flu)) < 2.0


def test_body_frames_refused_where_they_do_not_apply(tmp_path):
    path = tmp_path / "x.csv"
    _level_log(path, z_up=False)
    with pytest.raises(InputError, match="left-handed"):
        read_log(path, body_frame="fru")
    with pytest.raises(InputError, match="three letters"):
        read_log(path, body_frame="up")


def test_an_accelerometer_log_needs_no_magnetometer_columns(tmp_path, rng):
    acc = rng.normal(size=(30, 3))
    path = tmp_path / "acc.csv"
    write_delimited(path, {"ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2]})
    log = read_log(path, sensor="accelerometer")
    np.testing.assert_allclose(log.accelerometer, acc)
    assert np.isnan(log.magnetometer).all()
    with pytest.raises(FileFormatError, match="for an accelerometer calibration give --sensor accelerometer"):
        read_log(path)
    bare = tmp_path / "bare.csv"
    np.savetxt(bare, acc, delimiter=",")
    np.testing.assert_allclose(read_log(bare, sensor="accelerometer").accelerometer, acc)


def test_units_with_a_sensitivity():
    assert parse_units("counts:0.15uT")[1].scale_to("mgauss") == pytest.approx(1.5)
    assert parse_units("counts:1090/gauss")[1].per_count == pytest.approx(1 / 1090)
    hmc = part_sensitivity("HMC5883L")
    assert hmc.units == "gauss" and hmc.per_count == pytest.approx(1 / 1090)  # default ±1.3 Ga
    assert part_sensitivity("hmc5883l@0.88ga").per_count == pytest.approx(1 / 1370)  # the Mongoose's gain 0
    assert part_sensitivity("LSM9DS1").scale_to("mgauss") == pytest.approx(0.14)
    with pytest.raises(InputError, match="known parts"):
        parse_units("counts:XYZ123")
    with pytest.raises(InputError, match="applies to counts"):
        parse_units("uT:0.15uT")
    with pytest.raises(InputError, match="no range"):
        part_sensitivity("LSM9DS1@3gauss")
    assert math.isclose(parse_units("counts:2e-3gauss")[1].per_count, 2e-3)
