"""Files of one recording with their own clocks, merged on time (issue 26), against the simulator's truth."""

from __future__ import annotations

import datetime

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import InputError
from rumbo.io import SensorLog, read_log, write_delimited
from rumbo.io.merge import ClockFit, clock_fit, merge_on_time, parse_clock

from support.clock_writer import write_two_clocks


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    folder = tmp_path_factory.mktemp("clocks")
    return folder, write_two_clocks(folder, seconds=90.0, mag_hz=75.0, imu_hz=100.0, start_s=-3.7, ppm=400.0)


def logs(folder):
    mag = read_log(folder / "mag.csv")
    imu = read_log(folder / "imu.csv", sensor="accelerometer", accelerometer_units="g")
    return mag, imu


def gyro_error(merged, truth):
    expected = truth.recording.gyroscope[truth.mag_rows]
    return float(np.median(np.linalg.norm(merged.gyroscope - expected, axis=1)))


def test_the_motion_finds_the_offset_and_the_drift_of_clocks_at_different_rates(two):
    folder, truth = two
    mag, imu = logs(folder)
    fit = clock_fit(mag, imu)
    assert fit.method == "motion" and fit.correlation > 0.5 and fit.windows >= 3
    # the simulated gyroscope reads the rate of the interval after its sample: 1.7 ms (half a 300 Hz step) late
    assert abs(fit.offset_s - truth.offset_s) < 0.004  # on a 5 ms grid
    assert abs(fit.drift - truth.drift) < 30e-6  # 400 ppm, found to 30 ppm
    assert fit.bound_s < 0.05
    merged = merge_on_time(mag, [imu])
    assert len(merged) == len(mag) and merged.gyroscope.shape == (len(mag), 3) and merged.accelerometer_units == "g"
    exact = merge_on_time(mag, [imu], ClockFit(truth.offset_s, truth.drift))  # the same merge on the true clocks
    assert gyro_error(merged, truth) < 1.05 * gyro_error(exact, truth) + 0.005
    assert any("drift" in note and "from the motion" in note for note in merged.notes)


def test_without_drift_the_offset_alone(tmp_path):
    truth = write_two_clocks(tmp_path, seconds=40.0, mag_hz=50.0, imu_hz=150.0, start_s=12.25, ppm=0.0, seed=9)
    fit = clock_fit(*logs(tmp_path))
    assert abs(fit.offset_s - truth.offset_s) < 0.004 and abs(fit.drift) < 30e-6


def test_absolute_times_are_one_epoch(tmp_path):
    truth = write_two_clocks(tmp_path, seconds=20.0, start_s=1.7e9 + 5.0, mag_start_s=1.7e9 + 8.5, ppm=0.0)
    fit = clock_fit(*logs(tmp_path))
    assert fit.method == "epoch" and fit.offset_s == pytest.approx(0.0)
    assert truth.offset_s == pytest.approx(3.5)  # the written clocks: LOG starts 3.5 s after the IMU


def test_a_utc_start_is_an_epoch_too():
    t = np.arange(100) * 0.1
    start = datetime.datetime(2026, 1, 1, tzinfo=datetime.timezone.utc)
    mag = SensorLog(np.ones((100, 3)), time=t, start_utc=start)
    imu = SensorLog(
        np.ones((100, 3)), time=t, start_utc=start - datetime.timedelta(seconds=2), gyroscope=np.zeros((100, 3))
    )
    fit = clock_fit(mag, imu)
    assert fit.method == "epoch" and fit.offset_s == pytest.approx(-2.0)
    merged = merge_on_time(mag, [imu])
    assert merged.start_utc == start


def test_shared_and_given_clocks():
    t = np.arange(50) * 0.1
    mag = SensorLog(np.ones((50, 3)), time=t, source="mag.csv")
    imu = SensorLog(np.ones((50, 3)), time=t + 0.05, gyroscope=np.arange(150.0).reshape(50, 3), source="imu.csv")
    assert clock_fit(mag, imu, "shared").offset_s == 0.0
    merged = merge_on_time(mag, [imu], -0.05)
    assert np.allclose(merged.gyroscope[:-1], imu.gyroscope[:-1])
    assert parse_clock("1.5s") == 1.5 and parse_clock(None) == "auto"
    with pytest.raises(InputError, match="--with-clock takes auto, shared"):
        parse_clock("soon")


def test_files_that_cannot_be_merged_are_refused_in_one_line(tmp_path):
    t = np.arange(50) * 0.1
    mag = SensorLog(np.ones((50, 3)), time=t, source="mag.csv")
    imu = SensorLog(np.ones((50, 3)), time=t + 100.0, gyroscope=np.zeros((50, 3)), source="imu.csv")
    with pytest.raises(InputError, match=r"imu.csv \(--with\) covers 0% of mag.csv's time"):
        merge_on_time(mag, [imu], "shared")
    with pytest.raises(InputError, match=r"imu.csv \(--with\) has no time column"):
        merge_on_time(mag, [SensorLog(np.ones((50, 3)), gyroscope=np.zeros((50, 3)), source="imu.csv")])
    with pytest.raises(InputError, match="mag.csv has no time column"):
        merge_on_time(SensorLog(np.ones((50, 3)), source="mag.csv"), [imu])
    still = SensorLog(np.ones((5000, 3)), time=np.arange(5000) * 0.01, gyroscope=np.zeros((5000, 3)), source="imu.csv")
    with pytest.raises(InputError, match="cannot find the clock offset from the motion"):
        merge_on_time(SensorLog(np.ones((5000, 3)), time=np.arange(5000) * 0.01, source="mag.csv"), [still])


def test_a_periodic_motion_is_too_regular(tmp_path):
    t = np.arange(6000) * 0.01
    rate = 1.0 + np.sin(2 * np.pi * 0.5 * t)  # the same every 2 s
    mag = SensorLog(
        np.column_stack([np.cos(np.cumsum(rate) * 0.01), np.sin(np.cumsum(rate) * 0.01), np.full(6000, 0.3)]), time=t
    )
    imu = SensorLog(
        np.full((6000, 3), np.nan), time=t, gyroscope=np.column_stack([0 * t, 0 * t, rate]), source="imu.csv"
    )
    with pytest.raises(InputError, match="too regular"):
        clock_fit(mag, imu)


def test_the_command_line_merges_and_refuses(two, tmp_path, capsys):
    folder, _ = two
    assert main(["fit", str(folder / "mag.csv"), "--with", str(folder / "imu.csv"), "--accelerometer-units", "g",
                 "--json"]) == 0  # fmt: skip
    err = capsys.readouterr().err
    assert "imu.csv (--with) on the magnetometer clock" in err and "drift" in err
    write_delimited(tmp_path / "notime.csv", {"ax": np.zeros(10), "ay": np.zeros(10), "az": np.ones(10)})
    cases = [
        (["--with", str(tmp_path / "notime.csv")], "notime.csv (--with) has no time column"),
        (["--with", str(folder / "imu.csv"), "--with-clock", "1000"], "cannot be merged"),
        (["--with", str(folder / "imu.csv"), "--with-clock", "later"], "--with-clock takes"),
        ([str(folder / "mag.csv"), "--with", str(folder / "imu.csv")], "give one LOG"),
    ]
    assert main(["batch", str(folder), "--with", str(folder / "imu.csv"), "-o", str(tmp_path / "b.parquet")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "rumbo batch reads many recordings" in lines[0]
    for extra, message in cases:
        assert main(["fit", str(folder / "mag.csv"), *extra]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and message in lines[0] and "Traceback" not in lines[0], (extra, lines)


def test_an_accelerometer_alone_gives_a_rougher_offset_within_its_bound(tmp_path):
    import dataclasses

    truth = write_two_clocks(tmp_path, seconds=60.0, ppm=0.0, seed=4)
    mag, imu = logs(tmp_path)
    fit = clock_fit(mag, dataclasses.replace(imu, gyroscope=None))  # tilt changes only: the accelerometer's direction
    assert fit.method == "motion" and abs(fit.offset_s - truth.offset_s) < max(fit.bound_s, 0.005)


def test_evaluate_a_magnetometer_against_a_z_up_reference_logged_on_another_clock(tmp_path, capsys):
    import json

    truth = write_two_clocks(tmp_path, seconds=40.0, reference="enu-flu-wxyz-body2world", ppm=200.0, seed=5)
    truth.recording.truth.save(tmp_path / "cal.json")
    command = ["evaluate", str(tmp_path / "mag.csv"), "--with", str(tmp_path / "imu.csv"), "--calibration",
               str(tmp_path / "cal.json"), "--accelerometer-units", "g", "--filter", "none", "--json"]  # fmt: skip
    assert main([*command, "--reference-convention", "enu-flu"]) == 0
    captured = capsys.readouterr()
    assert "warning" not in captured.err and "imu.csv (--with) on the magnetometer clock" in captured.err
    errors = json.loads(captured.out)["orientation_errors"]
    raw = errors["errors"]["none"]["calibrated"]
    assert raw["heading_rms_deg"] < 2.0 and raw["inclination_rms_deg"] < 1.0
    assert main(command) == 0  # read as NED/FRD: warned of, and the alignment still recovers the errors
    captured = capsys.readouterr()
    assert "give --reference-convention enu-flu-wxyz-body2world" in captured.err
    aligned = json.loads(captured.out)["orientation_errors"]["aligned_errors"]["none"]["calibrated"]
    assert aligned["heading_rms_deg"] < 2.0 and aligned["inclination_rms_deg"] < 1.0


def test_a_reference_beside_the_magnetometer_is_checked_against_the_merged_imu(tmp_path):
    import warnings

    from rumbo.errors import DataWarning
    from rumbo.io import read_delimited
    from rumbo.pipeline import load_logs

    from support.reference_writer import write_reference_log

    write_reference_log(tmp_path / "all.csv", "enu-flu-wxyz-body2world")
    table = read_delimited(tmp_path / "all.csv")
    columns = {"t": table.time, **{f"m{a}": table.magnetometer[:, k] for k, a in enumerate("xyz")}}
    columns.update({name: table.extra[name] for name in table.extra if name.startswith("reference_q")})
    write_delimited(tmp_path / "mag.csv", columns)
    imu = {"t": table.time, **{f"a{a}": table.accelerometer[:, k] for k, a in enumerate("xyz")}}
    imu.update({f"g{a}": table.gyroscope[:, k] for k, a in enumerate("xyz")})
    write_delimited(tmp_path / "imu.csv", imu)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        load_logs([str(tmp_path / "mag.csv")], {"with": [str(tmp_path / "imu.csv")], "with_clock": "shared",
                                               "accelerometer_units": "g"})  # fmt: skip
    messages = [str(w.message) for w in caught if issubclass(w.category, DataWarning)]
    assert len(messages) == 1 and "give --reference-convention enu-flu-wxyz-body2world" in messages[0]
