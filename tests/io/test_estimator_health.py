"""The estimator's health beside the attitude: ArduPilot's XKF4 and PX4's estimator_status as the
extra column ``estimator_healthy`` on the magnetometer's clock."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.io import read_log
from rumbo.io.resample import ESTIMATOR_HEALTH

pytest.importorskip("pymavlink")
pytest.importorskip("pyulog")
from support.dataflash_writer import flight_messages, write_bin, write_text  # noqa: E402
from support.flight_support import simulate_flight  # noqa: E402
from support.ulog_writer import INFO, flight_topics, write_ulog  # noqa: E402
from support.vehicle_flight import ESTIMATOR_STATUS  # noqa: E402


@pytest.fixture(scope="module")
def flight():
    return simulate_flight(seconds=8.0)


def unhealthy_between(flight, start_s: float, stop_s: float):
    """The 10 Hz stamps and healthy flags of an EKF that faults from ``start_s`` to ``stop_s``."""
    index = flight.every("attitude")
    seconds = (flight.stamps_us[index] - flight.stamps_us[0]) * 1e-6
    return index, ~((seconds >= start_s) & (seconds < stop_s))


def expected(log, flight, start_s: float, stop_s: float) -> np.ndarray:
    """At the magnetometer's stamps: 0 inside the fault, 1 more than one 10 Hz step from it."""
    t = (flight.stamps_us[flight.every("magnetometer")] - flight.stamps_us[0]) * 1e-6
    return t, (t >= start_s) & (t < stop_s - 0.1), (t < start_s - 0.1) | (t >= stop_s)


@pytest.mark.parametrize("write", [write_bin, write_text], ids=["bin", "log"])
def test_dataflash_xkf4(tmp_path, flight, write):
    index, healthy = unhealthy_between(flight, 3.0, 4.5)
    xkf4 = [
        ("XKF4", [int(flight.stamps_us[i]), 0, 0.1, 0 if ok else 8, 0, 0x1F if ok else 0x1E])
        for i, ok in zip(index, healthy)
    ]
    path = tmp_path / ("flight.bin" if write is write_bin else "flight.log")
    write(path, flight_messages(flight) + xkf4)
    log = read_log(path)
    health = log.extra[ESTIMATOR_HEALTH]
    _, inside, outside = expected(log, flight, 3.0, 4.5)
    assert np.all(health[inside] == 0.0) and np.all(health[outside] == 1.0)
    assert any(note.startswith("estimator health from XKF4.SS/FS: unhealthy at or near") for note in log.notes)


def test_ulog_estimator_status(tmp_path, flight):
    index, healthy = unhealthy_between(flight, 3.0, 4.5)
    stamps = flight.stamps_us[index].astype(np.uint64)
    status = {
        "timestamp": stamps,
        "timestamp_sample": stamps,
        "solution_status_flags": np.where(healthy, 0x3FF, 0x3FE).astype(np.uint16),  # bit 0: attitude
        "filter_fault_flags": np.zeros(len(index), np.uint32),
    }
    path = tmp_path / "flight.ulg"
    write_ulog(path, [*flight_topics(flight), ("estimator_status", 0, ESTIMATOR_STATUS, status)], info=INFO)
    log = read_log(path)
    _, inside, outside = expected(log, flight, 3.0, 4.5)
    health = log.extra[ESTIMATOR_HEALTH]
    assert np.all(health[inside] == 0.0) and np.all(health[outside] == 1.0)


def test_a_log_without_health_has_no_column(tmp_path, flight):
    path = tmp_path / "flight.ulg"
    write_ulog(path, flight_topics(flight), info=INFO)
    assert ESTIMATOR_HEALTH not in read_log(path).extra
