"""``rumbo batch`` from the command line, in the plain loop (``--workers 0``): output, errors, resume options."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

pytest.importorskip("pyarrow")

import rumbo.batch.work as work
from rumbo.cli import main
from rumbo.model import Calibration

from support.fleet_writer import write_csv_flights


@pytest.fixture
def fleet(tmp_path):
    offsets = [(30.0, -12.0, 4.0)] * 3 + [(75.0, -12.0, 4.0)] * 2
    write_csv_flights(tmp_path / "logs", offsets)
    (tmp_path / "logs" / "uav-1" / "broken.csv").write_text("time,speed\n1,2\n")
    return tmp_path


def _batch(*arguments):
    return main(["batch", *map(str, arguments), "--workers", "0", "-q"])


def test_summary_health_and_merged_calibrations(fleet, capsys):
    calibrations = fleet / "cal"
    calibrations.mkdir()
    status = _batch(
        fleet / "logs", "-o", fleet / "fleet.parquet", "--vehicle-from", "folder", "--by", "vehicle", "--merge",
        "--calibrations", calibrations, "--health", fleet / "health.parquet",
    )  # fmt: skip
    captured = capsys.readouterr()
    assert status == 0 and captured.err == ""
    out = captured.out
    assert "6 logs: 6 processed (6 rows, 1 of them with an error)" in out and "in a plain loop" in out
    assert ["csv", "6", "5", "0", "0", "1"] in [line.split() for line in out.splitlines()]
    assert "broken.csv: " in out and "no magnetometer column" in out
    assert "uav-1: flight-02.csv -> flight-03.csv: offset +45." in out
    line = next(line for line in out.splitlines() if line.startswith("uav-1"))
    assert "stable  flight-03.csv" in line and line.endswith("2")  # two logs merged since the step
    (written,) = calibrations.iterdir()
    assert written.name == "uav-1-0.json"
    merged = Calibration.load(written)
    np.testing.assert_allclose(merged.hard_iron_offset, [75.0, -12.0, 4.0], atol=1.0)
    steps = pq.read_table(fleet / "health.parquet").to_pylist()
    assert [row["step"] for row in steps] == [False, False, True, False]


def test_usage_errors_are_one_line(fleet, capsys):
    logs, out = fleet / "logs", fleet / "fleet.parquet"
    cases = [
        ((logs, "-o", out, "--merge"), "--merge merges each vehicle's logs"),
        ((logs, "-o", fleet / "fleet.csv"), "the output is a Parquet file"),
        ((logs, "-o", out, "--by", "vehicle", "--merge", "--method", "auto"), "only a plain fit can"),
        ((logs, "-o", out, "--calibrations", fleet), "give it with --merge"),
        ((fleet / "nowhere", "-o", out), "does not exist"),
        ((logs, "-o", out, "--vehicle-from", "(bad"), "not a valid one"),
        ((logs, "-o", fleet / "missing" / "f.parquet"), "does not exist; create it first"),
    ]
    for arguments, message in cases:
        assert _batch(*arguments) == 2, arguments
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, (arguments, err)
    assert not out.exists()


def test_a_rerun_with_other_settings_is_refused(fleet, capsys):
    assert _batch(fleet / "logs", "-o", fleet / "f.parquet") == 0
    assert _batch(fleet / "logs", "-o", fleet / "f.parquet", "--method", "sphere") == 2
    assert "other settings" in capsys.readouterr().err


def test_retry_errors_replaces_the_error_rows(fleet, monkeypatch, capsys):
    real = work.calibrate
    monkeypatch.setattr(work, "calibrate", lambda *a, **k: (_ for _ in ()).throw(MemoryError()))
    assert _batch(fleet / "logs" / "uav-1" / "flight-00.csv", "-o", fleet / "f.parquet") == 0
    (row,) = pq.read_table(fleet / "f.parquet").to_pylist()
    assert row["error"] == "out of memory reading or fitting this log"
    monkeypatch.setattr(work, "calibrate", real)
    assert _batch(fleet / "logs" / "uav-1" / "flight-00.csv", "-o", fleet / "f.parquet") == 0
    assert "1 unchanged" in capsys.readouterr().out  # a plain re-run keeps the error
    assert _batch(fleet / "logs" / "uav-1" / "flight-00.csv", "-o", fleet / "f.parquet", "--retry-errors") == 0
    (row,) = pq.read_table(fleet / "f.parquet").to_pylist()
    assert row["error"] is None and row["verdict"] == "good"


def test_an_interrupted_batch_keeps_what_it_did(fleet, monkeypatch, capsys):
    real = work.process_log
    calls = []

    def interrupted(*arguments):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*arguments)

    monkeypatch.setattr(work, "process_log", interrupted)
    assert _batch(fleet / "logs", "-o", fleet / "f.parquet") == 130
    captured = capsys.readouterr()
    assert "interrupted: 2 logs of this run are in" in captured.err and "run the same command again" in captured.err
    assert pq.read_table(fleet / "f.parquet").num_rows == 2
    monkeypatch.setattr(work, "process_log", real)
    assert _batch(fleet / "logs", "-o", fleet / "f.parquet") == 0
    assert "4 processed" in capsys.readouterr().out
    rows = pq.read_table(fleet / "f.parquet").to_pylist()
    assert len(rows) == 6 and len({row["content_hash"] for row in rows}) == 6
    assert json.loads(rows[0]["settings"])["settings"]["method"] == "ellipsoid"


def test_an_unreachable_scheduler_is_one_line(fleet, monkeypatch, capsys):
    pytest.importorskip("distributed")
    import socket

    import rumbo.batch.run as run

    with socket.socket() as free:  # a port nothing listens on
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    monkeypatch.setattr(run, "SCHEDULER_TIMEOUT", "1s")
    assert (
        main(
            [
                "batch",
                str(fleet / "logs"),
                "-o",
                str(fleet / "f.parquet"),
                "--scheduler",
                f"tcp://127.0.0.1:{port}",
                "-q",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot reach the Dask scheduler" in err and "dask scheduler" in err
    assert not (fleet / "f.parquet").exists()
