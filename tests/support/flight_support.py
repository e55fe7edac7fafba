"""A simulated flight with known truth for every signal a log can carry, and the bounds
of interpolating it, for the log writers and the reader tests.

Everything is sampled on one base grid of :data:`BASE_HZ` (400 Hz): the gyroscope and
accelerometer at every base sample, the magnetometer at every 8th (50 Hz, offset by 3
so its stamps fall between those of the slow signals), the attitude and throttle at 10 Hz,
the position at 5 Hz and the battery at 10 Hz. The truth at the magnetometer's stamps is
the simulated value at those base samples.
"""

from __future__ import annotations

import dataclasses
import datetime

import numpy as np
from scipy.spatial.transform import Rotation

from rumbo.sim import Accelerometer, Gyroscope, Magnetometer, Motors, simulate_recording

BASE_HZ = 400.0
MAG_EVERY, MAG_OFFSET = 8, 3
#: Base samples between two samples of each slow signal (10 Hz, 5 Hz).
EVERY = {"attitude": 40, "position": 80, "current": 40, "throttle": 40}
#: The boot time in microseconds of the first base sample.
BOOT_US = 12_345_000
#: UTC at boot (the log's clock zero); GPS was 18 s ahead of UTC then (since 2017).
UTC_AT_BOOT = datetime.datetime(2024, 3, 10, 13, 59, 48, 500_000, tzinfo=datetime.timezone.utc)
#: The flight circles a point near Montevideo (34.9° S, 56.16° W) at 5 m/s, radius 50 m.
CENTRE = (-34.9, -56.16)
RADIUS_M, SPEED_MS = 50.0, 5.0
METRES_PER_DEGREE = 111_320.0  # of latitude (and of longitude times cos(latitude))
#: The angular-acceleration bound of rumbo.sim.flight_attitude (rad/s²), its documented one.
ANGULAR_ACCELERATION = 0.5


@dataclasses.dataclass(frozen=True)
class Flight:
    """The base-grid truth of a flight (every array one row per base sample)."""

    stamps_us: np.ndarray
    magnetometer_gauss: np.ndarray
    accelerometer_mps2: np.ndarray
    gyroscope: np.ndarray
    attitude: np.ndarray  # w, x, y, z body FRD → NED
    position: np.ndarray  # lat, lon (deg), alt (m)
    current: np.ndarray
    throttle: np.ndarray
    utc_at_boot: datetime.datetime = UTC_AT_BOOT

    def every(self, name: str) -> np.ndarray:
        """Indices of the base samples a signal is logged at."""
        if name == "magnetometer":
            return np.arange(MAG_OFFSET, len(self.stamps_us), MAG_EVERY)
        return np.arange(0, len(self.stamps_us), EVERY.get(name, 1))

    def at_magnetometer(self, name: str) -> np.ndarray:
        """The truth of signal ``name`` at the magnetometer's stamps."""
        return getattr(self, name)[self.every("magnetometer")]

    def utc(self, index: np.ndarray) -> list[datetime.datetime]:
        return [self.utc_at_boot + datetime.timedelta(microseconds=int(self.stamps_us[i])) for i in index]

    def start_utc(self) -> datetime.datetime:
        """UTC of the first magnetometer sample."""
        return self.utc(self.every("magnetometer")[:1])[0]


def simulate_flight(seconds: float = 12.0, seed: int = 7, utc_at_boot: datetime.datetime = UTC_AT_BOOT) -> Flight:
    """A flight of ``seconds``: a smooth turning path, a smooth throttle, gyro bias and noise."""
    n = int(seconds * BASE_HZ)
    t = np.arange(n) / BASE_HZ
    throttle = 0.45 + 0.2 * np.sin(2 * np.pi * t / 5.0)  # smooth, so interpolation bounds are closed forms
    recording = simulate_recording(
        Magnetometer(hard_iron=(0.05, -0.1, 0.02), noise=0.002),
        n=n,
        attitude="flight",
        field_ned=(0.17, -0.03, -0.15),  # gauss
        accelerometer=Accelerometer(noise=0.05, gravity=9.80665),
        gyroscope=Gyroscope(bias=(0.01, -0.02, 0.005), noise=0.003),
        motors=Motors(field_per_ampere=(0.002, -0.001, 0.004)),
        throttle=throttle,
        rate_hz=BASE_HZ,
        seed=seed,
    )
    angle = SPEED_MS * t / RADIUS_M
    north, east = RADIUS_M * np.cos(angle), RADIUS_M * np.sin(angle)
    latitude = CENTRE[0] + north / METRES_PER_DEGREE
    longitude = CENTRE[1] + east / (METRES_PER_DEGREE * np.cos(np.radians(CENTRE[0])))
    altitude = 100.0 + 2.0 * np.sin(2 * np.pi * t / 10.0)
    quaternions = recording.attitude.as_quat()[:, [3, 0, 1, 2]]
    quaternions *= np.where(quaternions[:, :1] < 0, -1.0, 1.0)
    return Flight(
        stamps_us=BOOT_US + np.arange(n, dtype=np.int64) * int(1e6 / BASE_HZ),
        magnetometer_gauss=recording.magnetometer,
        accelerometer_mps2=recording.accelerometer,
        gyroscope=recording.gyroscope,
        attitude=quaternions,
        position=np.column_stack([latitude, longitude, altitude]),
        current=recording.current,
        throttle=recording.throttle,
        utc_at_boot=utc_at_boot,
    )


def attitude_bound(every: int) -> float:
    """Slerp's error (rad) between attitudes ``every`` base samples apart: |ω̇| Δt² / 8."""
    return ANGULAR_ACCELERATION * (every / BASE_HZ) ** 2 / 8


def second_difference_bound(values: np.ndarray, every: int) -> np.ndarray:
    """Linear interpolation's error between samples ``every`` base samples apart, per column:
    max |f''| Δt² / 8, with f'' from the base grid's second differences (the truth)."""
    values = np.asarray(values, dtype=float).reshape(len(values), -1)
    curvature = np.abs(np.diff(values, 2, axis=0)).max(axis=0) * BASE_HZ**2
    return 1.05 * curvature * (every / BASE_HZ) ** 2 / 8


def angle_between(a_wxyz: np.ndarray, b_wxyz: np.ndarray) -> np.ndarray:
    """Angles (rad) of the rotations between two sequences of quaternions."""
    a = Rotation.from_quat(np.asarray(a_wxyz)[:, [1, 2, 3, 0]])
    b = Rotation.from_quat(np.asarray(b_wxyz)[:, [1, 2, 3, 0]])
    return (a.inv() * b).magnitude()


def check_signals(
    log, flight, *, attitude_every: int, quantum: dict[str, float] | None = None, absent: tuple[str, ...] = ()
) -> None:
    """Every signal of ``log`` equals the flight's truth at the magnetometer's stamps within
    the interpolation bound of its rate plus the storage ``quantum`` of the format (absolute,
    per signal: float32 rounding, 1e-7 degrees, centimetres). Past a signal's last sample
    the reader holds that sample: there the truth is that sample's. Signals in ``absent``
    are not in the format."""
    quantum = {"gyroscope": 0.0, "accelerometer": 0.0, "attitude": 0.0, "position": (0, 0, 0), **(quantum or {})}
    quantum.setdefault("current", 0.0)
    quantum.setdefault("throttle", 0.0)
    index = flight.every("magnetometer")
    assert len(log) == len(index)
    np.testing.assert_allclose(log.time, (flight.stamps_us[index] - flight.stamps_us[index[0]]) * 1e-6, atol=1e-9)
    # The gyroscope and accelerometer are logged at every base sample: no interpolation error.
    np.testing.assert_allclose(log.gyroscope, flight.gyroscope[index], rtol=0, atol=quantum["gyroscope"] + 1e-12)
    acc_g = flight.accelerometer_mps2[index] / 9.80665
    np.testing.assert_allclose(log.accelerometer, acc_g, rtol=0, atol=quantum["accelerometer"] + 1e-12)

    def truth(name: str, every: int) -> np.ndarray:
        logged = np.arange(0, len(flight.stamps_us), every)
        return getattr(flight, name)[np.minimum(index, logged[-1])]  # held past the last sample

    bound = attitude_bound(attitude_every) if attitude_every > 1 else 0.0
    errors = angle_between(log.attitude, truth("attitude", attitude_every))
    assert errors.max() <= bound + quantum["attitude"] + 1e-12, (errors.max(), bound)
    for name in ("position", "current", "throttle"):
        if name in absent:
            assert getattr(log, name) is None
            continue
        tolerance = second_difference_bound(getattr(flight, name), EVERY[name]) + np.asarray(quantum[name])
        error = np.abs(np.asarray(getattr(log, name)) - truth(name, EVERY[name])).reshape(len(index), -1)
        assert (error.max(axis=0) <= tolerance.reshape(-1) + 1e-12).all(), (name, error.max(axis=0), tolerance)
