"""Heading: speed of the vectorised functions, and the seed's experiment redone in simulation.

1. Speed, side by side in one process (ratios, not absolute times): rumbo's vectorised
   ``tilt_compensated`` and ``triad`` against a per-sample Python loop of the same
   formula and against scipy's ``Rotation.align_vectors`` (a TRIAD-equivalent attitude
   with gravity as the primary vector), per sample.
2. The seed's experiment (``rumbo.sim.simulator.seed_experiment``: a 60 s tumbled sweep and the
   18 table positions, HMC5883-like sensor, accelerometer noise 0.004 g): fit the
   ellipsoid on the sweep, then report yaw errors on the table as the seed's tables do,
   for the magnetometer alone (its tables 1.1/1.2) and with the accelerometer (1.3/1.4).

Run: ``.venv/bin/python benchmarks/heading.py``.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from rumbo.assess.angle_errors import angle_error_stats
from rumbo.fit import EllipsoidCalibrator
from rumbo.orientation.attitude import euler_zyx, magnetometer_only, triad
from rumbo.orientation.heading import tilt_compensated
from rumbo.orientation.per_sample import orient
from rumbo.sim import seed_experiment, tilt_limited


def best_of(function, repeats=5):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def loop_heading(accelerometer, magnetometer):
    out = np.empty(len(accelerometer))
    for i, (a, m) in enumerate(zip(accelerometer, magnetometer)):
        d = -a / np.linalg.norm(a)
        e = np.cross(d, m)
        e /= np.linalg.norm(e)
        n = np.cross(e, d)
        out[i] = np.degrees(np.arctan2(e[0], n[0])) % 360.0
    return out


def scipy_attitudes(accelerometer, magnetometer, field):
    down = np.array([0.0, 0.0, 1.0])
    return [
        Rotation.align_vectors([down, field], [-a, m], weights=[np.inf, 1.0])[0]
        for a, m in zip(accelerometer, magnetometer)
    ]


def speed() -> None:
    n = 100_000
    attitudes = tilt_limited(n, 60.0, seed=1)
    field = np.array([17.44, 0.0, -14.79])
    accelerometer = attitudes.inv().apply([0.0, 0.0, -1.0])
    magnetometer = attitudes.inv().apply(field)
    vectorised = best_of(lambda: tilt_compensated(accelerometer, magnetometer))
    small = 5_000
    looped = best_of(lambda: loop_heading(accelerometer[:small], magnetometer[:small]), 3) * n / small
    print(f"tilt_compensated, {n} samples: vectorised is {looped / vectorised:.0f}x faster than a per-sample loop")
    q_vectorised = best_of(lambda: triad(accelerometer, magnetometer))
    few = 2_000
    scipy_time = best_of(lambda: scipy_attitudes(accelerometer[:few], magnetometer[:few], field), 3) * n / few
    print(f"triad, {n} samples: {scipy_time / q_vectorised:.0f}x faster than scipy Rotation.align_vectors per sample")
    q = triad(accelerometer[:few], magnetometer[:few])
    reference = Rotation.concatenate(scipy_attitudes(accelerometer[:few], magnetometer[:few], field))
    xyzw = np.column_stack([q[:, 1:], q[:, :1]])
    worst = np.degrees((Rotation.from_quat(xyzw).inv() * reference).magnitude().max())
    print(f"  (largest difference from scipy's attitude: {worst:.1e} deg)")


def seed_tables() -> None:
    sweep, table = seed_experiment()
    calibration = EllipsoidCalibrator().fit(sweep.magnetometer).calibration_
    field = table.field_ned
    declination = float(np.degrees(np.arctan2(field[1], field[0])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        truth = np.atleast_2d(table.attitude.as_euler("ZYX", degrees=True))
    calibrated = calibration.apply(table.magnetometer)
    print(
        f"seed experiment simulated: {len(sweep.magnetometer)} sweep samples, {len(table.magnetometer)} table samples"
    )
    alone = euler_zyx(magnetometer_only(calibrated, field))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = orient(table.accelerometer, calibrated, declination)
    rows = {
        "magnetometer only (tables 1.1/1.2)": (np.where(alone.gimbal_lock, np.nan, alone.yaw_deg), alone.pitch_deg),
        "with accelerometer (tables 1.3/1.4)": (result.yaw_deg(), result.pitch_deg),
    }
    print(
        f"{'method':<38}{'yaw mean':>9}{'yaw std':>9}{'yaw max':>9}{'pitch std':>10}   (degrees; the seed: 1.4 mean -7.10, std 3.28)"
    )
    for label, (yaw, pitch) in rows.items():
        y = angle_error_stats(truth[:, 0], yaw)
        p = angle_error_stats(truth[:, 1], pitch)
        print(f"{label:<38}{y.mean_deg:>9.2f}{y.std_deg:>9.2f}{y.max_abs_deg:>9.2f}{p.std_deg:>10.2f}")


if __name__ == "__main__":
    speed()
    seed_tables()
