"""One simulated recording written as two files with their own clocks (issue 26): the
magnetometer at one rate on the true clock, the accelerometer and gyroscope at another on a
clock that starts elsewhere and drifts."""

from __future__ import annotations

import dataclasses

import numpy as np

from rumbo.io import write_delimited

from support.reference_writer import recording

BASE_HZ = 300.0


@dataclasses.dataclass
class TwoClocks:
    recording: object
    mag_rows: np.ndarray  # indices into the recording
    imu_rows: np.ndarray
    offset_s: float  # true: t_mag = t_imu + offset + drift (t_imu - t_imu,0)
    drift: float


def write_two_clocks(
    folder,
    *,
    seconds=60.0,
    mag_hz=75.0,
    imu_hz=100.0,
    start_s=-3.7,
    ppm=400.0,
    seed=4,
    mag_start_s=0.0,
    reference: str | None = None,
) -> TwoClocks:
    """``reference``: also write the true attitude into the IMU's file, in that convention (a
    motion-capture system logging beside the IMU)."""
    n = int(seconds * BASE_HZ)
    rec = recording(n, seed, BASE_HZ, hard_iron=(25.0, -12.0, 6.0), noise=0.05, gyro_noise=0.002)
    t = rec.time
    mag_rows = np.arange(0, n, int(BASE_HZ / mag_hz))
    imu_rows = np.arange(0, n, int(BASE_HZ / imu_hz))
    scale = 1.0 + ppm * 1e-6
    imu_clock = (t[imu_rows] - t[imu_rows[0]]) * scale + start_s  # the IMU's own stamps
    mag_clock = t[mag_rows] + mag_start_s
    write_delimited(
        folder / "mag.csv",
        {"t": mag_clock, **{f"m{a}": rec.magnetometer[mag_rows, k] for k, a in enumerate("xyz")}},
    )
    write_delimited(
        folder / "imu.csv",
        {
            "time": imu_clock,
            **{f"a{a}": rec.accelerometer[imu_rows, k] for k, a in enumerate("xyz")},
            **{f"g{a}": rec.gyroscope[imu_rows, k] for k, a in enumerate("xyz")},
            **(_reference_columns(rec, imu_rows, reference) if reference else {}),
        },
    )
    # t_mag = t_true + mag_start; t_true = (t_imu - start) / scale  (+ t_imu,0 = start)
    drift = 1.0 / scale - 1.0
    offset = mag_start_s - start_s  # at the IMU's first sample (t_true = 0)
    return TwoClocks(rec, mag_rows, imu_rows, offset, drift)


def _reference_columns(rec, rows, convention):
    from rumbo.conventions import ReferenceConvention

    from support.reference_writer import encode

    q = encode(rec.attitude[rows], ReferenceConvention.parse(convention).with_body("frd"))
    return {f"reference_q{axis}": q[:, k] for k, axis in enumerate("wxyz")}
