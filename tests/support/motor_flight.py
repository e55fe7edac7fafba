"""A simulated multicopter whose motors disturb its compass, for the log writers
(``tests/support/dataflash_writer.py``, ``tests/support/ulog_writer.py``) and the ``--compensate`` tests.

The flight is a ``tests/support/flight_support.Flight`` on the same 400 Hz base grid: the vehicle
turns through every attitude (an acro flight of rolls and flips, or the level turning
path of :func:`rumbo.sim.flight_attitude`) while the throttle sweeps from 0 to 1 and back
every 20 s, so the battery current runs from 0 to 40 A. The magnetometer (in gauss) has
hard and soft iron, 2 mGauss of noise, and the motors add :data:`FIELD_PER_AMPERE_GAUSS`
per ampere, 39 % of the Earth's field at 40 A. ArduPilot's and PX4's own corrections, written
from their source, apply exported parameters to a log's samples (:data:`CORRECTIONS`); the
tests and ``benchmarks/motors_accuracy.py`` share them.
"""

from __future__ import annotations

import numpy as np

from rumbo.model import Calibration
from rumbo.sim import Accelerometer, Gyroscope, Magnetometer, Motors, simulate_recording

from support.flight_support import BASE_HZ, BOOT_US, CENTRE, Flight
from support.parameter_files import parameters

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


# --------------------------------------------------------------------------- the autopilots' corrections
def symmetric_matrix(diagonal, off_diagonal) -> np.ndarray:
    """The symmetric 3×3 of a diagonal and (01, 02, 12) off-diagonals, as both autopilots store it."""
    (a, b, c), (d, e, f) = diagonal, off_diagonal
    return np.array([[a, d, e], [d, b, f], [e, f, c]])


def ardupilot_correction(text: str, raw_mgauss: np.ndarray, current: np.ndarray) -> np.ndarray:
    """AP_Compass_Backend::correct_field: mag += offsets; mag *= scale; mag = mat * mag;
    motor_offset = mot * current (COMPASS_MOTCT 2) or * throttle (1); mag += motor_offset."""
    p = parameters(text, ",")
    offsets = np.array([p[f"COMPASS_OFS_{axis}"] for axis in "XYZ"])
    matrix = symmetric_matrix([p[f"COMPASS_DIA_{a}"] for a in "XYZ"], [p[f"COMPASS_ODI_{a}"] for a in "XYZ"])
    mag = p["COMPASS_SCALE"] * (raw_mgauss + offsets) @ matrix.T
    if p.get("COMPASS_MOTCT", 0) == 2:
        mag = mag + current[:, None] * np.array([p[f"COMPASS_MOT_{axis}"] for axis in "XYZ"])
    return mag


def px4_correction(text: str, raw_gauss: np.ndarray, current: np.ndarray) -> np.ndarray:
    """calibration::Magnetometer::Correct: S * ((data + power * power_compensation) - offset), with
    power = battery_status.current_a * 0.001 (kA) for CAL_MAG_COMP_TYP 2 (VehicleMagnetometer::Run)."""
    p = parameters(text, "\t")
    offset = np.array([p[f"CAL_MAG0_{axis}OFF"] for axis in "XYZ"])
    scale = symmetric_matrix([p[f"CAL_MAG0_{a}SCALE"] for a in "XYZ"], [p[f"CAL_MAG0_{a}ODIAG"] for a in "XYZ"])
    data = raw_gauss
    if p.get("CAL_MAG_COMP_TYP", 0) == 2:
        power = current * 0.001
        data = data + power[:, None] * np.array([p[f"CAL_MAG0_{axis}COMP"] for axis in "XYZ"])
    return (data - offset) @ scale.T


CORRECTIONS = {"ardupilot": ardupilot_correction, "px4": px4_correction}
#: The raw unit each log holds (DataFlash MAG: milligauss; ULog sensor_mag: gauss), per gauss.
PER_GAUSS = {"ardupilot": 1000.0, "px4": 1.0}


def radial_spread(field: np.ndarray) -> float:
    radius = np.linalg.norm(field, axis=1)
    return float(radius.std() / radius.mean())


def true_calibration(truth: Calibration, per_gauss: float, unit: str) -> Calibration:
    """The simulator's calibration in the log's unit, with the true motors' field."""
    return Calibration(
        truth.hard_iron_offset * per_gauss,
        truth.soft_iron_matrix / per_gauss,
        raw_units=unit,
        interference=np.array(FIELD_PER_AMPERE_GAUSS) * per_gauss,
        interference_source="current",
    )
