"""A vehicle that cannot be tumbled, flying at Montevideo in 2012 with a known magnetometer,
and what its autopilot logged: an attitude with noise, a yaw bias and a lag, GPS and the
IMU (``tests/support/flight_support.Flight``, which the log writers of ``tests/`` write).

The truth is the simulator's: the sensor (:data:`SENSOR`), the Earth's field (WMM2010 at
Montevideo on 2012-07-01, :data:`rumbo.sim.MONTEVIDEO_2012_FIELD_NED_UT`) and the attitude
the vehicle really had. :func:`heading_error_deg` is the test of a calibration: the
tilt-compensated heading of static poses in the vehicle's envelope against the truth.
"""

from __future__ import annotations

import dataclasses
import datetime

import numpy as np
from scipy.spatial.transform import Rotation

from rumbo.io import SensorLog
from rumbo.model import Calibration
from rumbo.orientation.heading import tilt_compensated
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, Accelerometer, Gyroscope, Magnetometer, simulate_recording
from rumbo.sim.simulator import tilt_limited

from support.flight_support import BASE_HZ, BOOT_US, METRES_PER_DEGREE, Flight
from support.ulog_writer import flight_topics

#: The field in gauss (the flight's magnetometer unit; DataFlash logs it in milligauss).
FIELD_GAUSS = np.array(MONTEVIDEO_2012_FIELD_NED_UT) / 100.0
#: Where and when: the WMM2010 field above is Montevideo's at sea level on 2012-07-01.
SITE = (-34.90, -56.16, 0.0)
UTC_AT_BOOT = datetime.datetime(2012, 7, 1, 12, 0, 0, tzinfo=datetime.timezone.utc)
#: GPS time ran 16 s ahead of UTC from 2012-07-01.
GPS_MINUS_UTC = 16
#: A compass on a vehicle: offsets of a few times the field, a few per cent of scale error and
#: skew, mounted 2° off the body; 2 mG of noise (the DataFlash log rounds to 1 mG).
SENSOR = Magnetometer(
    hard_iron=(0.21, -0.12, 0.35),
    scale=(1.0, 1.04, 0.95),
    nonorthogonality_deg=(0.8, -0.5, 0.6),
    misalignment_deg=(1.0, -1.5, 2.0),
    soft_iron=((1.02, 0.03, -0.01), (0.03, 0.98, 0.02), (-0.01, 0.02, 1.01)),
    noise=0.002,
)


@dataclasses.dataclass(frozen=True)
class VehicleFlight:
    """A flight's log contents (``flight``, with the attitude as logged) and its truth."""

    flight: Flight
    true_attitude: np.ndarray  # w, x, y, z on the base grid
    yaw_bias_deg: float
    lag_s: float


def _wxyz(rotation: Rotation) -> np.ndarray:
    quaternions = rotation.as_quat()[:, [3, 0, 1, 2]]
    return quaternions * np.where(quaternions[:, :1] < 0, -1.0, 1.0)


def _flight(recording, logged: Rotation, north: np.ndarray, east: np.ndarray) -> Flight:
    """The log contents: the recording's sensors, the ``logged`` attitude, GPS at ``north``,
    ``east`` metres from :data:`SITE`."""
    n = len(recording.magnetometer)
    latitude = SITE[0] + north / METRES_PER_DEGREE
    longitude = SITE[1] + east / (METRES_PER_DEGREE * np.cos(np.radians(SITE[0])))
    return Flight(
        stamps_us=BOOT_US + np.arange(n, dtype=np.int64) * int(1e6 / BASE_HZ),
        magnetometer_gauss=recording.magnetometer,
        accelerometer_mps2=recording.accelerometer,
        gyroscope=recording.gyroscope,
        attitude=_wxyz(logged),
        position=np.column_stack([latitude, longitude, np.full(n, SITE[2])]),
        current=np.full(n, 5.0),
        throttle=np.full(n, 0.3),
        utc_at_boot=UTC_AT_BOOT,
    )


def vehicle_path(n: int, *, max_tilt_deg: float = 30.0, seed: int = 3) -> Rotation:
    """A smooth path on the base grid: one full turn every 40 s with a weave, pitch and roll
    each within ±max_tilt_deg/√2 (so the tilt stays within ±max_tilt_deg), at incommensurate periods."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / BASE_HZ
    start, p1, p2, p3 = rng.uniform(0.0, 2 * np.pi, 4)
    amplitude = np.radians(max_tilt_deg) / np.sqrt(2.0) * 0.99
    yaw = start + 2 * np.pi * t / 40.0 + np.radians(25.0) * np.sin(2 * np.pi * t / 9.0 + p3)
    pitch = amplitude * np.sin(2 * np.pi * t / 13.0 + p1)
    roll = amplitude * np.sin(2 * np.pi * t / 17.3 + p2)
    return Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]))


def simulate_vehicle_flight(
    seconds: float = 60.0,
    *,
    max_tilt_deg: float = 30.0,
    attitude_noise_deg: float = 0.5,
    yaw_bias_deg: float = 0.0,
    lag_s: float = 0.0,
    seed: int = 11,
    sensor: Magnetometer = SENSOR,
) -> VehicleFlight:
    """A flight whose logged attitude is the true one turned by ``yaw_bias_deg`` about the
    vertical (a yaw from GPS with a bias), ``lag_s`` late, with white noise of
    ``attitude_noise_deg`` RMS about each axis."""
    n = int(seconds * BASE_HZ)
    attitude = vehicle_path(n, max_tilt_deg=max_tilt_deg, seed=seed)
    recording = simulate_recording(
        sensor,
        attitude=attitude,
        field_ned=FIELD_GAUSS,
        accelerometer=Accelerometer(noise=0.02, gravity=9.80665),
        gyroscope=Gyroscope(bias=(0.002, -0.003, 0.001), noise=0.002),
        rate_hz=BASE_HZ,
        seed=seed,
    )
    rng = np.random.default_rng(seed + 1)
    late = int(round(lag_s * BASE_HZ))
    logged = attitude[np.maximum(np.arange(n) - late, 0)]
    noise = Rotation.from_rotvec(rng.normal(0.0, np.radians(attitude_noise_deg), (n, 3)))
    logged = Rotation.from_euler("z", np.radians(yaw_bias_deg)) * logged * noise
    t = np.arange(n) / BASE_HZ
    north, east = 3.0 * np.sin(2 * np.pi * t / 30.0), 2.0 * np.cos(2 * np.pi * t / 25.0)  # a hover's drift
    return VehicleFlight(_flight(recording, logged, north, east), _wxyz(attitude), yaw_bias_deg, lag_s)


def heading_error_deg(
    calibration: Calibration, *, raw_scale: float = 1.0, sensor: Magnetometer = SENSOR, max_tilt_deg: float = 30.0
) -> np.ndarray:
    """Tilt-compensated heading of ``calibration`` minus the true heading at 2000 static poses
    within ``max_tilt_deg`` of level (every yaw), noise-free; ``raw_scale`` converts the
    sensor's gauss into the unit the calibration takes (1000 for milligauss)."""
    poses = tilt_limited(2000, max_tilt_deg, seed=5)
    body_field = poses.inv().apply(FIELD_GAUSS)
    exact = Magnetometer(**{**sensor.__dict__, "noise": 0.0})
    raw = exact.read(body_field, np.random.default_rng(0)) * raw_scale
    gravity = poses.inv().apply(np.tile([0.0, 0.0, -1.0], (len(poses), 1)))
    measured = tilt_compensated(gravity, calibration.apply(raw))
    truth = tilt_compensated(gravity, body_field)
    return (measured - truth + 180.0) % 360.0 - 180.0


#: A rover's compass: hard iron of a third of the horizontal field, a few per cent of soft iron.
ROVER_SENSOR = Magnetometer(
    hard_iron=(0.05, -0.035, 0.25),
    scale=(1.0, 1.06, 0.97),
    misalignment_deg=(0.0, 0.0, 1.5),
    soft_iron=((1.0, 0.04, 0.02), (0.02, 0.96, -0.01), (0.0, 0.0, 1.0)),
    noise=0.001,
)


def simulate_rover(
    seconds: float = 120.0,
    *,
    speed: float = 3.0,
    tilt_deg: float = 2.0,
    gps_noise_m: float = 0.05,
    gps_wander_m: float = 1.0,
    seed: int = 21,
    sensor: Magnetometer = ROVER_SENSOR,
) -> VehicleFlight:
    """A rover driving one slow circle and a weave at ``speed`` (m/s), rolling and pitching
    ±``tilt_deg``, its course over ground its heading (no side slip); GPS with white noise
    and a slow wander (correlated over 30 s). The logged attitude is the truth."""
    n = int(seconds * BASE_HZ)
    t = np.arange(n) / BASE_HZ
    rng = np.random.default_rng(seed)
    start = rng.uniform(0.0, 2 * np.pi)
    yaw = start + 2 * np.pi * t / seconds + np.radians(20.0) * np.sin(2 * np.pi * t / 17.0)
    pitch = np.radians(tilt_deg) * np.sin(2 * np.pi * t / 3.1 + 1.0)
    roll = np.radians(tilt_deg) * np.sin(2 * np.pi * t / 4.3)
    attitude = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]))
    recording = simulate_recording(
        sensor,
        attitude=attitude,
        field_ned=FIELD_GAUSS,
        accelerometer=Accelerometer(noise=0.02, gravity=9.80665),
        gyroscope=Gyroscope(noise=0.002),
        rate_hz=BASE_HZ,
        seed=seed,
    )
    north = np.cumsum(speed * np.cos(yaw)) / BASE_HZ
    east = np.cumsum(speed * np.sin(yaw)) / BASE_HZ
    correlation = np.exp(-1.0 / (30.0 * BASE_HZ))
    wander = np.zeros((n, 2))
    draws = rng.normal(0.0, gps_wander_m * np.sqrt(1 - correlation**2), (n, 2))
    for i in range(1, n):
        wander[i] = correlation * wander[i - 1] + draws[i]
    north = north + wander[:, 0] + rng.normal(0.0, gps_noise_m, n)
    east = east + wander[:, 1] + rng.normal(0.0, gps_noise_m, n)
    return VehicleFlight(_flight(recording, attitude, north, east), _wxyz(attitude), 0.0, 0.0)


def true_deviation_deg(compass_heading_deg: np.ndarray, sensor: Magnetometer = ROVER_SENSOR) -> np.ndarray:
    """The deviation of ``sensor`` held level, at the compass headings given (from a dense
    level swing of the noise-free sensor, interpolated on the circle)."""
    from rumbo.orientation.heading import level_heading

    yaw = np.arange(0.0, 360.0, 0.05)
    level = Rotation.from_euler("z", yaw[:, None], degrees=True)
    exact = Magnetometer(**{**sensor.__dict__, "noise": 0.0})
    shown = level_heading(exact.read(level.inv().apply(FIELD_GAUSS), np.random.default_rng(0)))
    declination = np.degrees(np.arctan2(FIELD_GAUSS[1], FIELD_GAUSS[0]))
    deviation = (yaw - declination - shown + 180.0) % 360.0 - 180.0
    order = np.argsort(shown)
    return np.interp(np.mod(compass_heading_deg, 360.0), shown[order], deviation[order], period=360.0)


def accelerating_log(seed: int = 3):
    """A flight at 50 Hz whose vehicle accelerates at 0.5 g a third of the time, while its
    estimator takes a part of that for tilt (3° nose up); 0.5° of attitude noise elsewhere."""
    rate, n = 50.0, 3000
    t = np.arange(n) / rate
    rng = np.random.default_rng(seed)
    attitude = vehicle_path(int(60 * 400))[::8]
    accelerating = np.sin(2 * np.pi * t / 15.0) > 0.5
    forward = attitude.apply([1.0, 0.0, 0.0]) * [1.0, 1.0, 0.0]
    linear = 0.5 * forward / np.linalg.norm(forward, axis=1)[:, None] * accelerating[:, None]
    recording = simulate_recording(
        SENSOR, attitude=attitude, field_ned=FIELD_GAUSS, gyroscope=Gyroscope(noise=0.002), rate_hz=rate, seed=seed
    )
    specific_force = Accelerometer(noise=0.01).read(attitude, rng, linear_acceleration=linear)
    fooled = Rotation.from_rotvec(np.outer(np.where(accelerating, np.radians(3.0), 0.0), [0.0, 1.0, 0.0]))
    logged = attitude * fooled * Rotation.from_rotvec(rng.normal(0.0, np.radians(0.5), (n, 3)))
    log = SensorLog(
        recording.magnetometer,
        accelerometer=specific_force,
        accelerometer_units="g",
        gyroscope=recording.gyroscope,
        time=t,
        attitude=logged.as_quat()[:, [3, 0, 1, 2]],
        attitude_source="a simple AHRS",
        magnetometer_units="gauss",
    )
    return log, logged, accelerating


#: PX4's estimator_status fields rumbo reads (msg/EstimatorStatus.msg).
ESTIMATOR_STATUS = [
    ("uint64_t", "timestamp"),
    ("uint64_t", "timestamp_sample"),
    ("uint16_t", "solution_status_flags"),
    ("uint32_t", "filter_fault_flags"),
]


def glitch_topics(flight: Flight, start_s: float = 20.0, stop_s: float = 30.0, yaw_error_deg: float = 10.0) -> list:
    """The PX4 topics of ``flight`` with the EKF's yaw ``yaw_error_deg`` off from ``start_s`` to
    ``stop_s`` and its ``estimator_status`` saying so there (no attitude solution); the tilt stays right."""
    seconds = (flight.stamps_us - flight.stamps_us[0]) * 1e-6
    wrong = (seconds >= start_s) & (seconds < stop_s)
    turn = Rotation.from_euler("z", np.where(wrong, np.radians(yaw_error_deg), 0.0)[:, None])
    turned = turn * Rotation.from_quat(flight.attitude[:, [1, 2, 3, 0]])
    bad = dataclasses.replace(flight, attitude=_wxyz(turned))
    index = bad.every("attitude")
    stamps = bad.stamps_us[index].astype(np.uint64)
    status = {
        "timestamp": stamps,
        "timestamp_sample": stamps,
        "solution_status_flags": np.where(wrong[index], 0x3FE, 0x3FF).astype(np.uint16),  # bit 0: attitude
        "filter_fault_flags": np.zeros(len(index), np.uint32),
    }
    return [*flight_topics(bad), ("estimator_status", 0, ESTIMATOR_STATUS, status)]
