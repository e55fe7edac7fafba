"""Compass health: steps beyond the calibrations' uncertainty, drift, status; merged moments."""

from __future__ import annotations

import datetime
import os

import numpy as np
import pytest

from rumbo.batch import Plan, compass_health, find_logs, merged_calibration, run_batch
from rumbo.batch.health import steps_of
from rumbo.batch.moments import merge_moments, pack_moments, unpack_moments
from rumbo.earth.geomag import field
from rumbo.errors import InputError
from rumbo.fit.accumulate import MomentAccumulator
from rumbo.fit.moments import DesignMoments
from rumbo.io import SensorLog, join_logs, read_log
from rumbo.pipeline import Settings, calibrate

from support.fleet_writer import write_csv_flights

RADIUS = 200.0


def _row(name, offset, sigma=0.1, radius=RADIUS, radius_std=0.05, **extra):
    row = {"name": name, "path": f"/fleet/{name}", "vehicle": "uav-1", "instance": 0, "n_samples": 300}
    row.update({f"hard_iron_offset_{a}": float(v) for a, v in zip("xyz", offset)})
    row.update({f"uncertainty_offset_std_{a}": sigma for a in "xyz"})
    row.update(field_radius=radius, field_radius_std=radius_std, raw_units="counts", verdict="good", error=None)
    row.update(extra)
    return row


def test_a_step_is_beyond_k_sigma_and_the_floor():
    sigma = 0.1  # per log and axis: the pair's combined σ is 0.1·√2
    combined = sigma * np.sqrt(2)
    rows = [
        _row("a", [10, 0, 0], sigma),
        _row("b", [10 + 4.9 * combined, 0, 0], sigma),  # 4.9 σ: noise
        _row("c", [10 + 4.9 * combined + 5.1 * combined, 0, 0], sigma),  # 5.1 σ, but under 1 % of the field
    ]
    steps = steps_of(rows, sigmas=5.0, floor_percent=0.0)
    assert [s.offset_step for s in steps] == [False, True]
    assert steps[1].offset_sigmas == pytest.approx(5.1)
    assert [s.offset_step for s in steps_of(rows, sigmas=5.0, floor_percent=1.0)] == [False, False]
    before = rows[-1]["hard_iron_offset_x"]
    jump = [*rows, _row("d", [before + 0.02 * RADIUS, 0, 0], sigma)]  # 2 % of the field and far beyond σ
    last = steps_of(jump)[-1]
    assert last.offset_step and last.step and last.offset_change_percent == pytest.approx(2.0)


def test_a_change_within_a_poorly_determined_offset_is_no_step():
    rows = [_row("a", [0, 0, 0], sigma=2.0), _row("b", [0, 0, 10.0], sigma=2.0)]  # 5 % of the field, 3.5 σ
    (step,) = steps_of(rows)
    assert step.offset_change_percent == pytest.approx(5.0) and not step.offset_step


def test_field_strength_steps_against_the_wmm_when_the_sites_are_known():
    a = _row("a", [0, 0, 0], radius=200.0, radius_std=0.05, field_ratio=1.00)
    moved = _row(
        "b", [0, 0, 0], radius=220.0, radius_std=0.05, field_ratio=1.001
    )  # flew where the field is 10 % stronger
    (step,) = steps_of([a, moved])
    assert step.radius_basis == "wmm" and not step.radius_step
    assert step.radius_change_percent == pytest.approx(0.1)
    raw = steps_of([_row("a", [0, 0, 0], radius=200.0), _row("b", [0, 0, 0], radius=206.0)])[0]
    assert raw.radius_basis == "raw" and raw.radius_step and raw.radius_change_percent == pytest.approx(3.0)


def test_order_status_and_compass_changes():
    day = datetime.datetime(2024, 5, 1, tzinfo=datetime.timezone.utc)
    later = [day + datetime.timedelta(days=k) for k in range(4)]
    rows = [  # names out of time order: the start times decide
        _row("z", [0, 0, 0], start_utc=later[0], compass="1"),
        _row("a", [0.05, 0, 0], start_utc=later[1], compass="1"),
        _row("m", [10, 0, 0], start_utc=later[2], compass="1"),
        _row("b", [10.05, 0, 0], start_utc=later[3], compass="2"),
    ]
    (health,) = compass_health(rows)
    assert [(s.previous, s.current) for s in health.steps] == [("z", "a"), ("a", "m"), ("m", "b")]
    assert [s.step for s in health.steps] == [False, True, True]
    assert health.steps[-1].compass_changed and not health.steps[-1].offset_step
    assert health.status == "step" and health.since == "b" and health.compass == "2"
    (stable,) = compass_health(rows[:3] + [_row("b", [10.05, 0, 0], start_utc=later[3], compass="1")])
    assert stable.status == "stable" and stable.since == "m" and stable.drift_percent == pytest.approx(0.025)
    poor = compass_health([*rows[:3], _row("b", [10, 0, 0], start_utc=later[3], compass="1", verdict="poor")])
    assert poor[0].status == "failing"
    unreadable = {"name": "zz", "path": "/fleet/zz", "vehicle": "uav-1", "instance": 0, "error": "damaged"}
    (ignored,) = compass_health([*rows[:3], unreadable])  # no start time: ordered by name, and not judged
    assert ignored.status == "step" and ignored.failed == 1 and ignored.logs == 4


def test_drift_without_a_single_step():
    rows = [_row(f"f{k}", [0.9 * k, 0, 0], sigma=0.1) for k in range(5)]  # 0.45 % of the field a log, 3.6 % in all
    (health,) = compass_health(rows)
    assert not any(s.step for s in health.steps)
    assert health.status == "drifting" and health.drift_percent == pytest.approx(1.8)


def test_packed_moments_rebuild_the_scatter(rng):
    x = rng.normal(size=(500, 3)) * 40 + [300.0, -120.0, 55.0]
    moments = MomentAccumulator().add(x).moments
    again = unpack_moments(pack_moments(moments))
    whole = DesignMoments.from_samples(x).centred()
    np.testing.assert_allclose(again.scatter, whole.scatter, rtol=1e-9, atol=1e-9 * whole.count)
    halves = merge_moments([MomentAccumulator().add(x[:200]).moments, MomentAccumulator().add(x[200:]).moments])
    np.testing.assert_allclose(halves.scatter, whole.scatter, rtol=1e-9, atol=1e-9 * whole.count)
    np.testing.assert_allclose(halves.shift, whole.shift, rtol=1e-12)
    with pytest.raises(ValueError, match="40 floats"):
        unpack_moments([1.0, 2.0])


def test_merged_moments_equal_one_fit_over_the_concatenated_logs(tmp_path):
    paths = write_csv_flights(tmp_path, [(30.0, -12.0, 4.0)] * 4)
    report = run_batch(
        find_logs([str(tmp_path)], vehicle_from="folder"), Plan(Settings()), tmp_path / "f.parquet", workers=0
    )
    rows = report.table.to_pylist()
    merged, count = merged_calibration(rows, Settings())
    assert count == 4
    whole = calibrate(join_logs([read_log(path) for path in paths]), Settings())
    np.testing.assert_allclose(
        merged.calibration.hard_iron_offset, whole.calibration.hard_iron_offset, rtol=0, atol=1e-8
    )
    np.testing.assert_allclose(merged.calibration.soft_iron_matrix, whole.calibration.soft_iron_matrix, rtol=1e-9)
    assert "moments of all 1,200 samples of 4 logs" in merged.notes[-1]
    (health,) = compass_health(rows, merge=Settings())
    assert health.merged_logs == 4 and health.status == "stable"
    np.testing.assert_allclose(
        health.merged.calibration.hard_iron_offset, whole.calibration.hard_iron_offset, atol=1e-8
    )
    with pytest.raises(InputError, match="only a plain fit"):
        merged_calibration(rows, Settings(method="auto"))


def test_merging_stops_at_the_last_step(tmp_path):
    offsets = [(30.0, -12.0, 4.0)] * 2 + [(70.0, -12.0, 4.0)] * 3  # a new battery lead before flight 2
    paths = write_csv_flights(tmp_path, offsets)
    report = run_batch(
        find_logs([str(tmp_path)], vehicle_from="folder"), Plan(Settings()), tmp_path / "f.parquet", workers=0
    )
    (health,) = compass_health(report.table.to_pylist(), merge=Settings())
    assert [s.step for s in health.steps] == [False, True, False, False]
    assert health.since == "flight-02.csv" and health.merged_logs == 3 and health.status == "stable"
    after = calibrate(join_logs([read_log(path) for path in paths[2:]]), Settings())
    np.testing.assert_allclose(
        health.merged.calibration.hard_iron_offset, after.calibration.hard_iron_offset, atol=1e-8
    )
    # the jump is found where it is, and its size is the simulated one within the fits' noise
    jump = health.steps[1]
    sigma = np.asarray(jump.offset_sigma)
    assert np.all(np.abs(jump.offset_change - [40.0, 0.0, 0.0]) < 5 * sigma)


def test_metadata_from_the_log_decides_vehicle_order_and_site(tmp_path, monkeypatch):
    """A reader that records vehicle, compass, start time and position (as ULog/DataFlash readers will):
    the rows carry them, the vehicle of the log wins over the path's, time orders the logs."""
    import rumbo.batch.work as work
    from rumbo.pipeline import Loaded

    paths = write_csv_flights(tmp_path, [(30.0, -12.0, 4.0)] * 3)
    start = datetime.datetime(2024, 5, 1, 12, tzinfo=datetime.timezone.utc)
    starts = {
        paths[0].name: start + datetime.timedelta(days=2),
        paths[1].name: start,
        paths[2].name: start + datetime.timedelta(days=1),
    }

    def with_metadata(logs, reading, settings):
        (path,) = logs
        log = read_log(path)
        n = len(log)
        position = np.column_stack([np.full(n, -34.9), np.full(n, -56.16), np.full(n, 40.0)])
        position[: n // 3] = np.nan  # no fix at first
        log = SensorLog(
            log.magnetometer,
            accelerometer=log.accelerometer,
            time=log.time,
            source=str(path),
            position=position,
            start_utc=starts[os.path.basename(path)],
            metadata={"vehicle": "sysid-7", "compass": "396825", "format": "test"},
        )
        return Loaded(log=log)

    monkeypatch.setattr(work, "load_logs", with_metadata)
    report = run_batch(
        find_logs([str(tmp_path)], vehicle_from="folder"), Plan(Settings()), tmp_path / "f.parquet", workers=0
    )
    rows = report.table.to_pylist()
    assert [row["error"] for row in rows] == [None] * 3
    assert {row["vehicle"] for row in rows} == {"sysid-7"} and {row["vehicle_source"] for row in rows} == {"log"}
    row = next(r for r in rows if r["name"] == paths[1].name)
    assert row["compass"] == "396825" and row["start_utc"] == start
    assert row["latitude_deg"] == pytest.approx(-34.9) and row["altitude_m"] == pytest.approx(40.0)
    assert row["duration_s"] == pytest.approx(29.9)
    assert '"format": "test"' in row["metadata"]
    site = field(-34.9, -56.16, 40.0, start)
    assert row["wmm_field_ut"] == pytest.approx(site.total_nT / 1000) and row["wmm_inclination_deg"] == pytest.approx(
        site.inclination_deg
    )
    assert row.get("field_ratio") is None  # the log is in counts: no ratio to the Earth's field in µT
    (health,) = compass_health(rows)
    assert [(s.previous, s.current) for s in health.steps] == [
        (paths[1].name, paths[2].name),
        (paths[2].name, paths[0].name),
    ]
