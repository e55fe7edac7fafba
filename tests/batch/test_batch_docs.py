"""docs/batch.md's DuckDB queries run on a batch's output and say what the health check says."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

duckdb = pytest.importorskip("duckdb")
pytest.importorskip("pyarrow")

from rumbo.batch import Plan, compass_health, find_logs, run_batch
from rumbo.pipeline import Settings

from support.fleet_writer import write_csv_flights

DOC = Path(__file__).resolve().parents[2] / "docs" / "batch.md"


def _queries() -> list[str]:
    return re.findall(r"```sql\n(.*?)```", DOC.read_text(), flags=re.S)


@pytest.fixture(scope="module")
def output(tmp_path_factory):
    folder = tmp_path_factory.mktemp("docs")
    offsets = [(30.0, -12.0, 4.0)] * 3 + [(75.0, -12.0, 4.0)] * 2  # the offset jumps before flight 3
    write_csv_flights(folder / "logs", offsets)
    (folder / "logs" / "uav-1" / "zz-broken.csv").write_text("time,speed\n1,2\n")
    path = folder / "fleet.parquet"
    run_batch(find_logs([str(folder / "logs")], vehicle_from="folder"), Plan(Settings()), path, workers=0)
    return path


def _run(query: str, output: Path) -> list[tuple]:
    return duckdb.sql(query.replace("'fleet.parquet'", f"'{output}'")).fetchall()


def test_the_doc_has_its_three_queries():
    assert len(_queries()) == 3


def test_latest_calibration_of_every_compass(output):
    (row,) = _run(_queries()[0], output)
    assert row[:4] == ("uav-1", None, "flight-04.csv", "good")
    assert abs(row[4] - 75.0) < 1.0


def test_the_steps_query_agrees_with_the_health_check(output):
    rows = _run(_queries()[1], output)
    import pyarrow.parquet as pq

    (health,) = compass_health(pq.read_table(output).to_pylist())
    flagged = [(s.vehicle, s.instance, s.previous, s.current) for s in health.steps if s.offset_step]
    assert [row[:4] for row in rows] == flagged == [("uav-1", None, "flight-02.csv", "flight-03.csv")]
    step = next(s for s in health.steps if s.offset_step)
    assert rows[0][4] == pytest.approx(step.offset_change_percent, abs=0.05)
    assert rows[0][5] == pytest.approx(step.offset_sigmas, abs=0.5)


def test_what_went_wrong(output):
    (row,) = _run(_queries()[2], output)
    assert row[:4] == ("uav-1", 6, 1, 0) and 0 < row[4] < 1
