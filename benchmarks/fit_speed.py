"""Ellipsoid-fit speed, side by side in one process: rumbo vs a plain numpy baseline.

The baseline is the textbook Li–Griffiths implementation most ports use (Magneto's
Python port, jremington's calibrate script): build the N×10 design matrix of the raw
samples, form D^T D, solve the 6×6 eigenproblem. The memory floor is numpy summing the
same N×3 array. Times are medians of repeated runs; the ratios are what to read, since
absolute times depend on the machine and its load.

Run: ``make bench`` or ``python benchmarks/fit_speed.py``.
"""

from __future__ import annotations

import platform
import time

import numpy as np

from rumbo import EllipsoidCalibrator
from rumbo.simulate import Magnetometer, simulate_recording


def baseline_fit(x: np.ndarray) -> np.ndarray:
    """Plain Li–Griffiths on raw samples (no centring); returns the offset."""
    d = np.column_stack(
        [x[:, 0] ** 2, x[:, 1] ** 2, x[:, 2] ** 2, 2 * x[:, 1] * x[:, 2], 2 * x[:, 0] * x[:, 2], 2 * x[:, 0] * x[:, 1],
         2 * x[:, 0], 2 * x[:, 1], 2 * x[:, 2], np.ones(len(x))]
    )
    s = d.T @ d
    s11, s12, s22 = s[:6, :6], s[:6, 6:], s[6:, 6:]
    c = np.array([[-1, 1, 1, 0, 0, 0], [1, -1, 1, 0, 0, 0], [1, 1, -1, 0, 0, 0], [0, 0, 0, -4, 0, 0], [0, 0, 0, 0, -4, 0], [0, 0, 0, 0, 0, -4]], float)
    e = np.linalg.inv(c) @ (s11 - s12 @ np.linalg.solve(s22, s12.T))
    w, v = np.linalg.eig(e)
    v1 = np.real(v[:, np.argmax(np.real(w))])
    v2 = -np.linalg.solve(s22, s12.T) @ v1
    a, b, cc, f, g, h = v1
    q = np.array([[a, h, g], [h, b, f], [g, f, cc]])
    return -np.linalg.solve(q, v2[:3])


def median_time(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main() -> None:
    sensor = Magnetometer(hard_iron=(33.0, -120.0, 5.0), scale=(1.0, 1.04, 0.885), gain=9.2, noise=2.0, quantise=True)
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, python {platform.python_version()}, numpy {np.__version__}")
    print(f"{'N':>9}  {'sum [ms]':>9}  {'numpy LG [ms]':>13}  {'rumbo [ms]':>10}  {'rumbo/sum':>9}  {'rumbo/numpy':>11}  {'offset err':>10}")
    for n in (10**3, 10**4, 10**5, 10**6):
        x = simulate_recording(sensor, n=n, seed=1).magnetometer
        repeat = 20 if n <= 10**5 else 5
        t_sum = median_time(lambda: x.sum(), repeat)
        t_base = median_time(lambda: baseline_fit(x), repeat)
        t_rumbo = median_time(lambda: EllipsoidCalibrator().fit(x), repeat)
        error = np.abs(EllipsoidCalibrator().fit(x).calibration_.hard_iron_offset - sensor.hard_iron).max()
        print(f"{n:>9}  {1e3 * t_sum:>9.3f}  {1e3 * t_base:>13.2f}  {1e3 * t_rumbo:>10.2f}  {t_rumbo / t_sum:>9.1f}  {t_rumbo / t_base:>11.2f}  {error:>10.3f}")


if __name__ == "__main__":
    main()
