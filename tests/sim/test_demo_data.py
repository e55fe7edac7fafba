"""The bundled demo recording is exactly what the simulator writes (no mystery data)."""

from __future__ import annotations

import numpy as np

from rumbo.data import demo_path
from rumbo.io import read_log
from rumbo.sim import SEED_MAGNETOMETER, recording_columns, seed_experiment


def test_bundled_files_match_the_simulator():
    sweep, table = seed_experiment()
    for name, recording in (("sweep", sweep), ("table", table)):
        log = read_log(demo_path(name))
        expected = recording_columns(recording)
        # counts are integers: exact; accelerometer and angles were written with 10 digits
        np.testing.assert_array_equal(log.magnetometer, recording.magnetometer)
        np.testing.assert_allclose(log.accelerometer, recording.accelerometer, rtol=1e-9, atol=1e-12)
        for column in ("yaw_deg", "pitch_deg", "roll_deg"):
            np.testing.assert_allclose(log.extra[column], expected[column], rtol=1e-9, atol=1e-9)


def test_demo_sensor_matches_the_seed_setup():
    sweep, _ = seed_experiment()
    radius = np.linalg.norm(sweep.magnetometer - np.asarray(SEED_MAGNETOMETER.hard_iron), axis=1)
    assert 180 < radius.mean() < 240  # the seed's K gives 187–220 counts per axis
    assert np.all(np.abs(sweep.magnetometer) <= 2047)
