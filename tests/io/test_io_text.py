"""Text readers: CSV with units, the Mongoose and uQuad board formats, format detection, CLI options."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import FileFormatError, InputError
from rumbo.io import read_log, with_units
from rumbo.io.formats import detect_format
from rumbo.io.log import SensorLog


def _samples(rng, n=50):
    """Integer-valued counts like an ADC gives (exact in text, so round trips compare exactly)."""
    return rng.integers(-2000, 2000, size=(n, 9)).astype(float)


def test_csv_units_declared_not_converted(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("mx,my,mz,ax,ay,az\n0.2,0.0,0.4,0,0,-9.80665\n")
    log = read_log(path, units="gauss", accelerometer_units="m/s2")
    np.testing.assert_array_equal(log.magnetometer, [[0.2, 0.0, 0.4]])
    assert log.magnetometer_units == "gauss"
    # m/s² is converted to g at the reader boundary: 9.80665 m/s² is exactly 1 g.
    np.testing.assert_allclose(log.accelerometer, [[0.0, 0.0, -1.0]], rtol=0, atol=1e-15)
    assert log.accelerometer_units == "g"


def test_known_units_are_converted():
    log = SensorLog(np.array([[1e-5, -2e-5, 4e-5]]), magnetometer_units="T")
    # 1 T = 1e6 µT: 1e-5 T is 10 µT.
    np.testing.assert_allclose(with_units(log, "uT").magnetometer, [[10.0, -20.0, 40.0]], rtol=1e-12)
    with pytest.raises(InputError, match="cannot be turned back into counts"):
        with_units(log, "counts")
    with pytest.raises(InputError, match="unknown magnetometer unit"):
        with_units(log, "furlongs")


def test_headerless_three_columns(tmp_path, rng):
    values = _samples(rng)[:, :3]
    path = tmp_path / "raw.txt"
    path.write_text("\n".join(" ".join(f"{v:.0f}" for v in row) for row in values) + "\n")
    np.testing.assert_array_equal(read_log(path).magnetometer, values)


def _mongoose_line(row):
    raw = ",".join(f"{v:.0f}" for v in row)
    return f"!ANG:1.50,-2.25,181.00,RAW:,{raw},***"


def test_mongoose_round_trip_with_garbage(tmp_path, rng):
    rows = _samples(rng)
    lines = ["Mongoose IMU v1 starting", "RAW:,1,2", *(_mongoose_line(row) for row in rows)]
    lines.insert(10, "!ANG:1,2,3,RAW:,4,5")  # a line cut short
    path = tmp_path / "capture.log"
    path.write_text("\r\n".join(lines) + "\r\n!ANG:1,2")  # CRLF endings and a partial last line
    assert detect_format(path) == "mongoose"
    log = read_log(path)
    np.testing.assert_array_equal(log.accelerometer, rows[:, 0:3])
    np.testing.assert_allclose(log.gyroscope, np.radians(rows[:, 3:6] / 14.375), rtol=1e-15)  # ITG-3200 counts
    np.testing.assert_array_equal(log.magnetometer, rows[:, 6:9])
    np.testing.assert_array_equal(log.extra["board_yaw_deg"], np.full(len(rows), 181.0))
    assert any("skipped 4 malformed lines" in note for note in log.notes)


def test_uquad_round_trip(tmp_path, rng):
    rows = _samples(rng)
    dt_us = rng.integers(9000, 11000, size=len(rows))
    lines = [
        "\t".join(["A", str(dt), *(f"{v:.0f}" for v in row), "215", "101325", "Z"]) for dt, row in zip(dt_us, rows)
    ]
    path = tmp_path / "uquad.log"
    path.write_text("garbage\n" + "\n".join(lines) + "\n")
    assert detect_format(path) == "uquad"
    log = read_log(path, units="mgauss")
    np.testing.assert_array_equal(log.magnetometer, rows[:, 6:9])
    np.testing.assert_array_equal(log.accelerometer, rows[:, 0:3])
    # time is the running sum of dt_us from 0; float sums of integers below 2^53 are exact.
    np.testing.assert_allclose(log.time, (np.cumsum(dt_us) - dt_us[0]) * 1e-6, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(log.extra["pressure"], np.full(len(rows), 101325.0))
    np.testing.assert_allclose(log.gyroscope, np.radians(rows[:, 3:6] / 14.375), rtol=1e-15)  # ITG-3200 counts
    assert log.magnetometer_units == "mgauss"


def test_format_given_overrides_and_mismatch_is_one_clear_error(tmp_path):
    path = tmp_path / "data.csv"
    path.write_text("mx,my,mz\n1,2,3\n")
    with pytest.raises(FileFormatError, match="no line is a Mongoose sample"):
        read_log(path, format="mongoose")
    with pytest.raises(FileFormatError, match="unknown log format"):
        read_log(path, format="wav")


def test_cli_fit_reads_mongoose_with_units(tmp_path, rng, capsys):
    directions = rng.normal(size=(400, 3))
    field = 500.0 * directions / np.linalg.norm(directions, axis=1, keepdims=True) + [30.0, -120.0, 5.0]
    rows = np.hstack([np.zeros((400, 3)), np.zeros((400, 3)), np.round(field)])
    path = tmp_path / "board.txt"
    path.write_text("\n".join(_mongoose_line(row) for row in rows) + "\n")
    out = tmp_path / "cal.json"
    assert main(["fit", str(path), "--format", "mongoose", "--units", "mgauss", "-o", str(out), "--json"]) == 0
    document = __import__("json").loads(out.read_text())
    assert document["raw_units"] == "mgauss"
    # rounding to whole counts adds ±0.5 counts of noise, so the centre is found to well under 1 count.
    np.testing.assert_allclose(document["hard_iron_offset"], [30.0, -120.0, 5.0], atol=1.0)


def test_cli_text_column_is_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text("mx,my,mz\n1,2,3\n4,five,6\n")
    assert main(["fit", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("rumbo: error:") and "'five' is not a number" in err


def test_columns_only_for_csv(tmp_path):
    path = tmp_path / "board.txt"
    path.write_text(_mongoose_line(np.arange(9.0)) + "\n")
    with pytest.raises(FileFormatError, match="--columns applies to CSV and MATLAB logs only"):
        read_log(path, {"mx": "1"})


def test_every_log_command_honours_the_log_options(tmp_path, rng):
    """fit and apply read the LOG options from their command line (load_logs defaults to them)."""
    # random counts in a ±300 cube: read as mGauss (30 µT), a field strength the result checks accept
    rows = np.hstack([np.zeros((60, 6)), rng.integers(-300, 300, size=(60, 3))])
    path = tmp_path / "board.dat"
    path.write_text("\n".join(_mongoose_line(row) for row in rows) + "\n")
    cal = tmp_path / "cal.json"
    assert (
        main(
            [
                "fit",
                str(path),
                "--format",
                "mongoose",
                "--units",
                "mgauss",
                "--estimator",
                "li-griffiths",
                "-o",
                str(cal),
            ]
        )
        == 0
    )
    out = tmp_path / "calibrated.csv"
    assert main(["apply", str(cal), str(path), "--format", "mongoose", "--units", "mgauss", "-o", str(out)]) == 0
    from rumbo.model import Calibration

    np.testing.assert_allclose(read_log(out).magnetometer, Calibration.load(cal).apply(rows[:, 6:9]), rtol=1e-9)
    assert main(["apply", str(cal), str(path), "--format", "csv", "-o", str(tmp_path / "x.csv")]) == 2  # not CSV


@pytest.mark.parametrize("delimiter", [",", "\t", ";", " "])
def test_fast_and_careful_csv_paths_agree(monkeypatch, rng, delimiter):
    from rumbo.io.formats import delimited

    n = 500
    values = rng.normal(0, 300, size=(n, 7))
    values[::7, 6] = np.nan  # an extra column may hold NaN
    cells = [[repr(float(v)) if k % 3 else f"{v:.6e}" for k, v in enumerate(row)] for row in values]
    cells[3][1] = f'"{cells[3][1]}"'  # quoted numbers
    header = delimiter.join(["t", "mx", "my", "mz", "u", "v", "extra"])
    text = "# a comment\n" + header + "\n" + "\n".join(delimiter.join(row) for row in cells) + "\n\n"
    results = []
    original = delimited._fast_table
    monkeypatch.setattr(delimited, "_fast_table", lambda *a: results.append(original(*a)) or results[-1])
    fast = delimited.parse_delimited(text)
    assert results[0] is not None  # the fast path took this file
    monkeypatch.setattr(delimited, "_FAST", False)
    careful = delimited.parse_delimited(text)
    for name in ("magnetometer", "time"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(careful, name))  # both correctly rounded
    assert fast.extra.keys() == careful.extra.keys() == {"u", "v", "extra"}
    for name in fast.extra:
        np.testing.assert_array_equal(fast.extra[name], careful.extra[name])


def test_fast_path_falls_back_to_the_careful_messages(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("mx,my,mz,label\n1,2,3,a\n4,5,x,b\n")
    with pytest.raises(FileFormatError, match="line 3, column 3: 'x' is not a number"):
        read_log(path)
    path.write_text("mx,my,mz,label\n1,2,3,a\n4,5,6,b\n")
    log = read_log(path)
    assert log.magnetometer.shape == (2, 3) and "label" not in log.extra
