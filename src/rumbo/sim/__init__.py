"""The simulator: sensors with known distortions, attitude sequences and faults, so every
fit and check has a known truth (:mod:`rumbo.sim.simulator`, :mod:`rumbo.sim.faults`,
the gyroscope :mod:`rumbo.sim.gyroscope`, a flight's motors :mod:`rumbo.sim.flight`)."""

from .flight import Motors, flight_attitude, flight_throttle
from .gyroscope import Gyroscope, body_rates, integrate_rates
from .simulator import (
    MONTEVIDEO_2012_FIELD_NED_UT,
    SEED_MAGNETOMETER,
    SEED_TABLE_POSES_DEG,
    Accelerometer,
    Magnetometer,
    Recording,
    recording_columns,
    seed_experiment,
    seed_table_positions,
    simulate_recording,
    tilt_limited,
    tumbling,
)

__all__ = [
    "Magnetometer",
    "Accelerometer",
    "Gyroscope",
    "Motors",
    "body_rates",
    "integrate_rates",
    "flight_attitude",
    "flight_throttle",
    "Recording",
    "simulate_recording",
    "tilt_limited",
    "tumbling",
    "seed_table_positions",
    "recording_columns",
    "seed_experiment",
    "SEED_MAGNETOMETER",
    "MONTEVIDEO_2012_FIELD_NED_UT",
    "SEED_TABLE_POSES_DEG",
]
