"""The simulator: sensors with known distortions, attitude sequences and faults, so every
fit and check has a known truth (:mod:`rumbo.sim.simulator`, :mod:`rumbo.sim.faults`)."""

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
