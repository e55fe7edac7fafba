"""Heading: speed of the vectorised functions, and the seed's experiment redone in simulation.

1. Speed, side by side in one process (ratios, not absolute times): rumbo's vectorised
   ``tilt_compensated`` and ``triad`` against a per-sample Python loop of the same
   formula and against scipy's ``Rotation.align_vectors`` (a TRIAD-equivalent attitude
   with gravity as the primary vector), per sample.
2. The seed's experiment (``rumbo.sim.simulator.seed_experiment``: a 60 s tumbled sweep and the
   18 table positions, HMC5883-like sensor, accelerometer noise 0.004 g): fit the
   ellipsoid on the sweep, then report yaw errors on the table as the seed's tables do,
   for the magnetometer alone (its tables 1.1/1.2) and with the accelerometer (1.3/1.4).

Run: ``.venv/bin/python benchmarks/heading.py`` (``--check``: 2 000 samples, 2 rounds; ``--write``: into
BENCHMARKS.md). The speed ratios are per round of 5 interleaved rounds: median (min–max).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo.assess.angle_errors import angle_error_stats
from rumbo.fit import EllipsoidCalibrator
from rumbo.orientation.attitude import euler_zyx, magnetometer_only, triad
from rumbo.orientation.heading import tilt_compensated
from rumbo.orientation.per_sample import orient
from rumbo.sim import seed_experiment, tilt_limited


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


def speed(check: bool) -> None:
    n = 2_000 if check else 100_000
    rounds = 2 if check else 5
    attitudes = tilt_limited(n, 60.0, seed=1)
    field = np.array([17.44, 0.0, -14.79])
    accelerometer = attitudes.inv().apply([0.0, 0.0, -1.0])
    magnetometer = attitudes.inv().apply(field)
    small, few = min(n, 5_000), min(n, 2_000)  # the per-sample loops run on a part, scaled to n
    times = _harness.interleaved(
        {
            "tilt_compensated": lambda: tilt_compensated(accelerometer, magnetometer),
            "loop": lambda: loop_heading(accelerometer[:small], magnetometer[:small]),
            "triad": lambda: triad(accelerometer, magnetometer),
            "scipy": lambda: scipy_attitudes(accelerometer[:few], magnetometer[:few], field),
        },
        rounds,
    )
    loop = _harness.spread(_harness.ratios(times, "loop", "tilt_compensated", n / small), 2)
    scipy = _harness.spread(_harness.ratios(times, "scipy", "triad", n / few), 2)
    print(f"Speed, {n:,} samples, side by side in one process ({rounds} interleaved rounds; the per-sample loops "
          f"timed on {small:,} and {few:,} samples and scaled):\n")  # fmt: skip
    print("| operation | compared with | rumbo is faster by: median (min–max, rounds) |\n| --- | --- | ---: |")
    print(f"| `tilt_compensated` (vectorised) | the same formula in a per-sample Python loop | {loop} |")
    print(
        f"| `triad` (vectorised) | scipy `Rotation.align_vectors` per sample (gravity with infinite weight) | {scipy} |"
    )
    q = triad(accelerometer[:few], magnetometer[:few])
    reference = Rotation.concatenate(scipy_attitudes(accelerometer[:few], magnetometer[:few], field))
    xyzw = np.column_stack([q[:, 1:], q[:, :1]])
    worst = np.degrees((Rotation.from_quat(xyzw).inv() * reference).magnitude().max())
    print(f"\nTRIAD and scipy's attitude agree to {worst:.1e}°.\n")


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
        f"The seed's experiment simulated: {len(sweep.magnetometer)} sweep samples, {len(table.magnetometer)} table "
        "samples; yaw errors in degrees (the seed measured table 1.4: mean −7.10, std 3.28):\n"
    )
    alone = euler_zyx(magnetometer_only(calibrated, field))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = orient(table.accelerometer, calibrated, declination)
    rows = {
        "magnetometer only (tables 1.1/1.2)": (np.where(alone.gimbal_lock, np.nan, alone.yaw_deg), alone.pitch_deg),
        "with accelerometer (tables 1.3/1.4)": (result.yaw_deg(), result.pitch_deg),
    }
    print("| method | yaw mean | yaw std | yaw max | pitch std |\n| --- | ---: | ---: | ---: | ---: |")
    for label, (yaw, pitch) in rows.items():
        y = angle_error_stats(truth[:, 0], yaw)
        p = angle_error_stats(truth[:, 1], pitch)
        print(f"| {label} | {y.mean_deg:.2f} | {y.std_deg:.2f} | {y.max_abs_deg:.2f} | {p.std_deg:.2f} |")


def main() -> None:
    args = _harness.parser(__doc__).parse_args()
    with _harness.section(args, __file__, packages=("scipy",)):
        speed(args.check)
        seed_tables()


if __name__ == "__main__":
    main()
