"""The simulated flights of the --compensate tests, written once per session as an ArduPilot
DataFlash log and a PX4 ULog (tests/support/motor_flight.py)."""

from __future__ import annotations

import pytest

from support.motor_flight import motor_flight


@pytest.fixture(scope="session")
def acro_flight():
    """Rolls and flips for 60 s while the current sweeps 0-40 A: every direction, the full ellipsoid."""
    return motor_flight()


@pytest.fixture(scope="session")
def level_flight():
    """120 s of level turning (pitch ±8°, roll ±12°) with the same current, a sphere-like sensor."""
    return motor_flight(120.0, attitude="flight", scale=(1.0, 1.0, 1.0), seed=12)


def _written(flight, folder, targets=("ardupilot", "px4")):
    pytest.importorskip("pymavlink")
    pytest.importorskip("pyulog")
    from support.dataflash_writer import flight_messages, write_bin
    from support.ulog_writer import INFO, flight_topics, write_ulog

    paths = {}
    if "ardupilot" in targets:
        paths["ardupilot"] = folder / "flight.bin"
        write_bin(paths["ardupilot"], flight_messages(flight[0]))
    if "px4" in targets:
        paths["px4"] = folder / "flight.ulg"
        write_ulog(paths["px4"], flight_topics(flight[0]), info=INFO)
    return paths


@pytest.fixture(scope="session")
def acro_logs(acro_flight, tmp_path_factory):
    return _written(acro_flight, tmp_path_factory.mktemp("acro"))


@pytest.fixture(scope="session")
def level_logs(level_flight, tmp_path_factory):
    return _written(level_flight, tmp_path_factory.mktemp("level"), targets=("ardupilot",))
