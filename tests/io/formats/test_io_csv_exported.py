"""An instrument's CSV export as it comes (issue 26, item 3a): grouped headings over axis
names, both header rows ending in a delimiter the data rows lack; and ``--header-rows N``
that does not fit the file, refused in one sentence."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import FileFormatError
from rumbo.io import read_log


def _export(path, delimiter: str, n: int = 80, *, units: bool = False, seed: int = 3):
    """Write a motion-capture + IMU export: a Vicon-like quaternion group, IMU acceleration
    (m/s²), gyroscope (rad/s) and magnetometer (µT) groups; returns the columns written."""
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    acc = np.round(rng.normal(0.0, 0.3, (n, 3)) + [0.0, 0.0, -9.79], 5)
    gyro = np.round(rng.normal(0.0, 0.2, (n, 3)), 5)
    mag = np.round(rng.normal(0.0, 30.0, (n, 3)), 4)
    time = 0.01 * np.arange(n)
    groups = ["Vicon Orientation", "IMU Acceleration", "IMU Gyroscope", "IMU Magnetometer"]
    if units:
        groups[1:] = ["IMU Acceleration (m/s^2)", "IMU Gyroscope (rad/s)", "IMU Magnetometer (uT)"]
    d = delimiter
    headings = f"Time (s){d}{groups[0]}{d * 4}{groups[1]}{d * 3}{groups[2]}{d * 3}{groups[3]}{d * 3}"
    axes = d + d.join(["W", "X", "Y", "Z"] + ["X", "Y", "Z"] * 3) + d
    rows = [d.join(f"{v:.6g}" for v in (time[k], *quat[k], *acc[k], *gyro[k], *mag[k])) for k in range(n)]
    path.write_text("\n".join([headings, axes, *rows]) + "\n")
    return {"time": time, "quat": quat, "acc": acc, "gyro": gyro, "mag": mag}


@pytest.mark.parametrize("delimiter", [";", ","])
@pytest.mark.parametrize("units", [False, True])
def test_grouped_headings_ending_in_a_delimiter_the_data_lack(tmp_path, delimiter, units):
    path = tmp_path / "export.csv"
    written = _export(path, delimiter, units=units)
    log = read_log(path, accelerometer_units="m/s2" if not units else None)
    np.testing.assert_allclose(log.magnetometer, written["mag"], rtol=1e-5)
    np.testing.assert_allclose(log.accelerometer, written["acc"] / 9.80665, rtol=1e-5)
    np.testing.assert_allclose(log.gyroscope, written["gyro"], rtol=1e-5)
    np.testing.assert_allclose(log.time, written["time"], atol=1e-9)
    assert log.magnetometer_units == ("uT" if units else "counts")
    # The motion capture's orientation is in its own world frame: kept as named columns.
    assert log.attitude is None
    for k, axis in enumerate("WXYZ"):
        np.testing.assert_allclose(log.extra[f"Vicon Orientation {axis}"], written["quat"][:, k], rtol=1e-5)


def test_header_rows_given_reads_the_export_too(tmp_path):
    path = tmp_path / "export.csv"
    written = _export(path, ";", units=True)
    log = read_log(path, header_rows=2)
    np.testing.assert_allclose(log.magnetometer, written["mag"], rtol=1e-5)
    assert "Vicon Orientation W" in log.extra


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        (1, r"line 2 .* is not data, but --header-rows 1 makes it the first data row; .*give --header-rows 2"),
        (3, r"line 3 .* is data, but --header-rows 3 makes it a header row; give --header-rows 2"),
        (9, r"line 3 .* is data, but --header-rows 9 makes it a header row; give --header-rows 2"),
    ],
)
def test_header_rows_that_do_not_fit_are_one_sentence(tmp_path, capsys, rows, message):
    path = tmp_path / "export.csv"
    _export(path, ";", units=True)
    with pytest.raises(FileFormatError, match=message):
        read_log(path, header_rows=rows)
    assert main(["fit", str(path), "--header-rows", str(rows), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "--header-rows 2" in err
    assert "internal error" not in err and "Traceback" not in err


def test_a_header_row_wider_than_the_data_names_the_line(tmp_path, capsys):
    path = tmp_path / "wide.csv"
    path.write_text("t,mx,my,mz,label,more\nunit,uT,uT,uT\n0,1,2,3\n1,2,3,4\n")
    with pytest.raises(FileFormatError, match=r"header line 1 names 6 columns, but the data rows .* have 4 fields"):
        read_log(path, header_rows=2)
    assert main(["fit", str(path), "--header-rows", "2", "--quiet"]) == 2
    assert "--skip-rows 1" in capsys.readouterr().err
