"""A simulated multicopter whose motors disturb its compass, for the log writers
(``tests/dataflash_writer.py``, ``tests/ulog_writer.py``) and the ``--compensate`` tests.

The flight is a ``tests/flight_support.Flight`` on the same 400 Hz base grid: the vehicle
turns through every attitude (an acro flight of rolls and flips, or the level turning
path of :func:`rumbo.sim.flight_attitude`) while the throttle sweeps from 0 to 1 and back
every 20 s, so the battery current runs from 0 to 40 A. The magnetometer (in gauss) has
hard and soft iron, 2 mGauss of noise, and the motors add :data:`FIELD_PER_AMPERE_GAUSS`
per ampere, 39 % of the Earth's field at 40 A.
"""

from __future__ import annotations

import numpy as np
from flight_support import BASE_HZ, BOOT_US, CENTRE, Flight

from rumbo.model import Calibration
from rumbo.sim import Accelerometer, Gyroscope, Magnetometer, Motors, simulate_recording

#: The Earth's field of the flight (gauss, NED): 0.23 gauss, declination −10.0°, inclination −40.7°.
FIELD_NED_GAUSS = (0.17, -0.03, -0.15)
#: The motors' field per ampere at the magnetometer (gauss per A, raw axes).
FIELD_PER_AMPERE_GAUSS = (0.0012, -0.0006, 0.0018)
#: The magnetometer's noise per axis (gauss).
NOISE_GAUSS = 0.002
SENSOR = Magnetometer(hard_iron=(0.08, -0.12, 0.05), scale=(1.06, 0.96, 1.0), noise=NOISE_GAUSS)
MOTORS = Motors(field_per_ampere=FIELD_PER_AMPERE_GAUSS, idle_current=0.0, max_current=40.0)


def sweep_throttle(n: int, period_s: float = 20.0) -> np.ndarray:
    """Throttle from 0 to 1 and back every ``period_s`` (a smooth cosine)."""
    t = np.arange(n) / BASE_HZ
    return 0.5 - 0.5 * np.cos(2 * np.pi * t / period_s)


def motor_flight(
    seconds: float = 60.0,
    *,
    seed: int = 11,
    attitude: str = "tumble",
    throttle: np.ndarray | None = None,
    motors: Motors = MOTORS,
    noise: float = NOISE_GAUSS,
    scale: tuple[float, float, float] = SENSOR.scale,
) -> tuple[Flight, Calibration]:
    """The flight and the magnetometer's true calibration at zero current (raw gauss in,
    unit field out); the true motors' field is ``motors.field_per_ampere``. ``scale``
    (1, 1, 1) makes the sensor a sphere, which a level flight's few directions can fit."""
    n = int(seconds * BASE_HZ)
    sensor = Magnetometer(hard_iron=SENSOR.hard_iron, scale=scale, noise=noise)
    recording = simulate_recording(
        sensor,
        n=n,
        attitude=attitude,
        field_ned=FIELD_NED_GAUSS,
        accelerometer=Accelerometer(noise=0.05, gravity=9.80665),
        gyroscope=Gyroscope(noise=0.003),
        motors=motors,
        throttle=sweep_throttle(n) if throttle is None else throttle,
        rate_hz=BASE_HZ,
        seed=seed,
    )
    quaternions = recording.attitude.as_quat()[:, [3, 0, 1, 2]]
    quaternions *= np.where(quaternions[:, :1] < 0, -1.0, 1.0)
    flight = Flight(
        stamps_us=BOOT_US + np.arange(n, dtype=np.int64) * int(1e6 / BASE_HZ),
        magnetometer_gauss=recording.magnetometer,
        accelerometer_mps2=recording.accelerometer,
        gyroscope=recording.gyroscope,
        attitude=quaternions,
        position=np.tile([CENTRE[0], CENTRE[1], 100.0], (n, 1)),
        current=recording.current,
        throttle=recording.throttle,
    )
    return flight, recording.truth
