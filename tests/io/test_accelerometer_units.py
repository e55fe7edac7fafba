"""An accelerometer's unit told by its magnitude at rest (issue 26, item 3b): about 1 is g,
about 9.8 m/s², about 1000 mg, anything else stays counts."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.io import read_log, write_delimited
from rumbo.io.units import REST_MAGNITUDES, accelerometer_units_at_rest


def _turned_board(n=300, seed=4, scale=1.0, shaking=0.0, pause=30, turn=10):
    """Gravity in many orientations: pauses of ``pause`` samples, each followed by ``turn``
    samples of a fast turn (``shaking``: a jerk of that many g on them)."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n // (pause + turn)):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        rows += [d + rng.normal(0.0, 0.003, 3) for _ in range(pause)]
        rows += [rng.normal(size=3) * shaking + d for _ in range(turn)]
    return scale * np.array(rows)


def _write(path, acc, rng=None):
    rng = np.random.default_rng(0) if rng is None else rng
    mag = rng.normal(0.0, 30.0, (len(acc), 3))
    columns = {"mx": mag[:, 0], "my": mag[:, 1], "mz": mag[:, 2]}
    columns.update({"ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2]})
    write_delimited(path, columns)


@pytest.mark.parametrize(
    ("scale", "unit", "noted"),
    [(1.0, "g", False), (9.79, "m/s2", True), (9.80665, "m/s2", True), (1000.0, "mg", True), (980.0, "mg", True)],
)
def test_the_unit_from_the_magnitude_at_rest(tmp_path, scale, unit, noted):
    acc = _turned_board(scale=scale, shaking=0.8)
    path = tmp_path / "imu.csv"
    _write(path, acc)
    log = read_log(path)
    assert log.accelerometer_units == "g"
    expected = {"g": 1.0, "m/s2": 9.80665, "mg": 1000.0}[unit]
    np.testing.assert_allclose(log.accelerometer, acc / expected, rtol=1e-9)
    notes = [note for note in log.notes if "accelerometer read as" in note]
    assert bool(notes) == noted
    if noted:
        assert f"read as {unit}, converted to g" in notes[0] and "quasi-static samples" in notes[0]


@pytest.mark.parametrize("scale", [256.0, 1024.0, 16384.0, 4.0, 0.5])
def test_other_magnitudes_stay_counts(tmp_path, scale):
    acc = _turned_board(scale=scale)
    path = tmp_path / "raw.csv"
    _write(path, acc)
    log = read_log(path)
    assert log.accelerometer_units == "counts"
    np.testing.assert_allclose(log.accelerometer, acc, rtol=1e-8)


def test_rest_is_what_counts_not_the_shaking():
    """Shaken hard between pauses, the median |a| of all samples is off by more than the
    tolerance; the quasi-static samples' median is still 9.8."""
    acc = _turned_board(scale=9.81, shaking=3.0, n=400, pause=12, turn=28)
    assert abs(np.median(np.linalg.norm(acc, axis=1)) / 9.80665 - 1) > REST_MAGNITUDES["m/s2"][1]
    unit, note = accelerometer_units_at_rest(acc)
    assert unit == "m/s2" and "quasi-static" in note


def test_without_rest_the_median_of_all_samples():
    rng = np.random.default_rng(2)
    d = rng.normal(size=(200, 3))
    acc = 9.8 * d / np.linalg.norm(d, axis=1, keepdims=True)  # every sample a new orientation
    unit, note = accelerometer_units_at_rest(acc)
    assert unit == "m/s2" and "none found at rest" in note
    assert accelerometer_units_at_rest(np.full((5, 3), np.nan)) == ("counts", "")
    assert accelerometer_units_at_rest(None) == ("counts", "")


def test_a_declared_unit_wins(tmp_path):
    acc = _turned_board(scale=9.79)
    path = tmp_path / "imu.csv"
    _write(path, acc)
    kept = read_log(path, accelerometer_units="counts")
    assert kept.accelerometer_units == "counts"
    np.testing.assert_allclose(kept.accelerometer, acc, rtol=1e-8)
    assert read_log(path, accelerometer_units="g").accelerometer[0, 0] == pytest.approx(acc[0, 0])


def test_the_streamed_reader_takes_one_unit_for_every_chunk(tmp_path):
    from rumbo.fit.accumulate import MomentAccumulator
    from rumbo.io.stream import stream_csv

    acc = _turned_board(n=4000, scale=9.79)
    path = tmp_path / "long.csv"
    _write(path, acc)
    streamed = stream_csv([str(path)], summary=MomentAccumulator, block_bytes=20_000)
    assert streamed.thinned.accelerometer_units == "g"
    np.testing.assert_allclose(streamed.thinned.accelerometer, acc[:: streamed.stride] / 9.80665, rtol=1e-6)
