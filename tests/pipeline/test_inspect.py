"""rumbo.pipeline.inspect and rumbo inspect: how a file was read and what it holds, on logs
written here with known rates, gaps, repeats, units and places."""

from __future__ import annotations

import datetime
import json
import re
from pathlib import Path

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.io import SensorLog, read_log, write_delimited
from rumbo.pipeline.inspect import inspect_log

ROOT = Path(__file__).resolve().parents[2]


def directions(n: int, seed: int = 0) -> np.ndarray:
    x = np.random.default_rng(seed).normal(size=(n, 3))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def test_the_header_gives_the_units_and_the_size_is_judged_against_the_earths_field(tmp_path):
    path = tmp_path / "log.csv"
    field = 45.0 * directions(200)
    write_delimited(
        path, {"t (ms)": np.arange(200) * 10.0, "mx (uT)": field[:, 0], "my (uT)": field[:, 1], "mz (uT)": field[:, 2]}
    )
    found = inspect_log(read_log(path))
    assert found.reading["magnetometer_units"] == "uT" and found.reading["magnetometer_units_by"] == "the header (uT)"
    assert found.reading["format_by"] == "its extension .csv"
    assert found.sensors["magnetometer"]["verdict"] == "as expected"
    assert found.samples["rate_hz"] == pytest.approx(100.0)
    strong = inspect_log(SensorLog(field * 10.0, magnetometer_units="uT"))  # 450 µT: not the Earth's
    assert strong.sensors["magnetometer"]["verdict"] == "not the Earth's field"
    assert "check --units" in strong.sensors["magnetometer"]["text"]


def test_rate_jitter_gaps_time_order_and_repeats_are_counted():
    time = np.arange(1000) * 0.01
    time[500:] += 0.5  # one gap of 0.51 s
    time[700] = time[699] - 0.001  # one step back
    magnetometer = 30.0 * directions(1000)
    magnetometer[1::4] = magnetometer[0::4][: len(magnetometer[1::4])]  # every fourth sample repeats the one before
    found = inspect_log(SensorLog(magnetometer, time=time, magnetometer_units="uT"))
    samples = found.samples
    assert samples["rate_hz"] == pytest.approx(100.0)
    assert samples["gaps"] == 1 and samples["longest_gap_s"] == pytest.approx(0.51)
    assert samples["backward_steps"] == 1
    assert samples["repeated_percent"] == pytest.approx(100.0 * 250 / 999)


def test_the_world_magnetic_model_at_the_logs_place_sets_the_expected_size():
    from rumbo.earth.geomag import field

    wmm = field(-34.9, -56.16, 0.0, datetime.date(2012, 7, 1)).total_nT / 1000.0
    where = {
        "position": np.tile([-34.9, -56.16, 0.0], (100, 1)),
        "start_utc": datetime.datetime(2012, 7, 1, tzinfo=datetime.timezone.utc),
    }
    right = inspect_log(SensorLog(wmm * directions(100), magnetometer_units="uT", **where))
    assert right.sensors["magnetometer"]["expected_uT"] == pytest.approx(wmm)
    assert right.sensors["magnetometer"]["verdict"] == "as expected"
    wrong = inspect_log(
        SensorLog(1.5 * wmm * directions(100), magnetometer_units="uT", **where)
    )  # in range, but not here
    assert wrong.sensors["magnetometer"]["verdict"] == "not the Earth's field"


@pytest.mark.parametrize(("size", "looks"), [(1.0, "g"), (9.81, "m/s2"), (1000.0, "mg"), (300.0, None)])
def test_an_accelerometer_of_unknown_unit_is_named_by_its_size(size, looks):
    log = SensorLog(30.0 * directions(50), accelerometer=size * directions(50, 1), magnetometer_units="uT")
    assert inspect_log(log).sensors["accelerometer"]["looks_like"] == looks


def test_a_serial_line_log_is_recognised_by_its_first_bytes(tmp_path):
    path = tmp_path / "board.dat"
    path.write_text("".join(f"!ANG:0,0,0,RAW:,0,0,-256,0,0,0,{100 + i},{-50 + i},{300 - i}\n" for i in range(20)))
    found = inspect_log(read_log(path))
    assert found.reading["format"] == "mongoose"
    assert found.reading["format_by"] == "its first bytes, mongoose's signature"
    assert found.reading["body_frame_by"] == "the default for text logs"


def test_rumbo_inspect_prints_text_and_json(tmp_path, capsys):
    path = tmp_path / "log.csv"
    field = 0.45 * directions(100)
    write_delimited(path, {"mx": field[:, 0], "my": field[:, 1], "mz": field[:, 2]})
    assert main(["inspect", str(path)]) == 0
    out = capsys.readouterr().out
    assert "field unit      counts (not known) [--units]" in out
    assert "its size is the Earth's field in gauss (--units gauss if it is)" in out
    assert main(["inspect", str(path), "--units", "gauss", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["reading"]["magnetometer_units_by"] == "given, --units gauss"
    assert document["sensors"]["magnetometer"]["verdict"] == "as expected"


def test_the_readmes_example_is_todays_output(capsys):
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"```\n\$ (rumbo inspect [^\n]+)\n(.*?)```", readme, re.S)
    assert block is not None
    command, shown = block.group(1).split()[1:], block.group(2)
    assert main(command) == 0
    assert capsys.readouterr().out == shown
