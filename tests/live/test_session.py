"""The session: its CSV (read back by rumbo fit's reader), segments, and the moments of every sample."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.fit.moments import DesignMoments
from rumbo.io import read_log
from rumbo.io.lines import Sample
from rumbo.live.session import KEEP_ROWS, Session
from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, simulate_recording


def _timed(recording, start=0, stop=None):
    acc = recording.accelerometer
    return [
        (float(recording.time[i]), Sample(tuple(recording.magnetometer[i]), None if acc is None else tuple(acc[i])))
        for i in range(start, len(recording.magnetometer) if stop is None else stop)
    ]


@pytest.fixture(scope="module")
def recording():
    return simulate_recording(
        SEED_MAGNETOMETER, n=3000, attitude="tumble", accelerometer=Accelerometer(noise=0.004), rate_hz=100.0, seed=4
    )


def test_every_sample_is_in_the_csv_as_it_arrives_and_reads_back(tmp_path, recording):
    session = Session(tmp_path / "s")
    samples = _timed(recording)
    for start in range(0, len(samples), 37):  # batches of odd sizes, as a source delivers them
        session.add(samples[start : start + 37])
        rows = session.csv_path.read_text().count("\n") - 1
        assert rows == min(start + 37, len(samples))  # flushed: on disk before the next batch
    log = read_log(session.csv_path)
    np.testing.assert_array_equal(log.magnetometer, recording.magnetometer)  # integer counts: exact
    np.testing.assert_allclose(log.accelerometer, recording.accelerometer, rtol=1e-9)
    np.testing.assert_allclose(log.time, recording.time, atol=1e-9)


def test_a_sample_of_another_layout_is_refused_and_counted(tmp_path):
    session = Session(tmp_path)
    kept = session.add([(0.0, Sample((1.0, 2.0, 3.0), (0.0, 0.0, -1.0))), (0.1, Sample((1.0, 2.0, 3.0)))])
    assert (kept, session.rejected, session.count) == (1, 1, 1)


def test_reset_keeps_the_segment_and_starts_a_new_file(tmp_path, recording):
    session = Session(tmp_path)
    session.add(_timed(recording, 0, 100))
    first = session.csv_path
    second = session.reset()
    session.add(_timed(recording, 100, 150))
    assert (first.name, second.name, session.count) == ("session.csv", "session-2.csv", 50)
    assert len(read_log(first)) == 100 and len(read_log(second)) == 50
    # a session started again in the same folder never overwrites a recording
    assert Session(tmp_path).csv_path.name == "session-3.csv"


def test_the_moments_are_those_of_every_sample_even_after_a_still_start(tmp_path, recording):
    """A board that lies still first frames the moments on its noise; they are rebuilt once it turns."""
    session = Session(tmp_path)
    noise = np.round(np.random.default_rng(1).normal(0.0, 1.0, (300, 3)))  # a quantised sensor at rest
    at_rest = tuple(recording.accelerometer[0])
    still = [(i / 100.0, Sample(tuple(recording.magnetometer[0] + noise[i]), at_rest)) for i in range(300)]
    session.add(still)
    moving = _timed(recording)
    for start in range(0, len(moving), 50):
        session.add(moving[start : start + 50])
    every = np.vstack([[s.magnetometer for _, s in still], recording.magnetometer])
    expected = DesignMoments.from_samples(every).centred()
    got = session.snapshot().moments
    assert session.rejected == 0
    np.testing.assert_allclose(got.scatter, expected.scatter, rtol=1e-9, atol=1e-9 * expected.count)
    assert got.count == len(every)


def test_the_snapshot_thins_to_at_most_keep_rows(tmp_path):
    session = Session(tmp_path, keep_rows=1000)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4500, 3)) * 100
    session.add([(i * 0.01, Sample(tuple(v))) for i, v in enumerate(x)])
    snapshot = session.snapshot()
    assert (snapshot.stride, len(snapshot.log), snapshot.count, snapshot.moments.count) == (8, 563, 4500, 4500)
    np.testing.assert_array_equal(snapshot.log.magnetometer, x[::8])
    assert KEEP_ROWS >= 1000
