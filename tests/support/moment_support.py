"""The simulated samples of the moment and fit tests (tests/fit/test_accumulate.py, tests/test_implementations.py)."""

from __future__ import annotations

import numpy as np

from rumbo.sim import Magnetometer, simulate_recording

SENSOR = Magnetometer(hard_iron=(33.0, -120.0, 5.0), scale=(1.0, 1.04, 0.885), gain=9.2, noise=2.0)


def samples(n: int, seed: int = 1) -> np.ndarray:
    return simulate_recording(SENSOR, n=n, seed=seed).magnetometer
