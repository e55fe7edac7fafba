"""ROS 2 bags (a rosbag2 folder, or a single ``.mcap`` / ``.db3`` file), through ``rosbags``
(``pip install 'rumbo[ros]'``).

The magnetometer is ``sensor_msgs/msg/MagneticField`` (tesla, read as µT; ``--units``
converts further), the accelerometer ``sensor_msgs/msg/Imu`` ``linear_acceleration``
(m/s², to g), interpolated to the magnetometer's stamps. Times come from each message's
``header.stamp`` (the bag's receive time when the stamp is zero). ROS body frames are
x forward, y left, z up (REP 103); they are turned into rumbo's FRD (y and z negated).

``topic`` picks the magnetometer topic when the bag has several; ``imu_topic`` the
accelerometer's.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._optional import require
from ..conventions import flu_to_frd, unit_scale
from ..errors import FileFormatError, one_line
from .log import SensorLog
from .resample import timed_log

__all__ = ["read_ros2", "MAGNETIC_FIELD", "IMU"]

MAGNETIC_FIELD = "sensor_msgs/msg/MagneticField"
IMU = "sensor_msgs/msg/Imu"


def _choose(connections, msgtype: str, topic: str | None, source: str, required: bool):
    matching = [c for c in connections if c.msgtype == msgtype]
    if topic is not None:
        chosen = [c for c in connections if c.topic == topic]
        if not chosen:
            listed = ", ".join(f"{c.topic} ({c.msgtype})" for c in connections) or "none"
            raise FileFormatError(f"{source}: no topic {topic}; the bag has {listed}")
        if chosen[0].msgtype != msgtype:
            raise FileFormatError(f"{source}: topic {topic} holds {chosen[0].msgtype}, not {msgtype}")
        return chosen
    topics = sorted({c.topic for c in matching})
    if len(topics) > 1 and not required:
        return []  # several accelerometers and none chosen: leave it out rather than guess
    if len(topics) > 1:
        raise FileFormatError(f"{source}: several {msgtype} topics ({', '.join(topics)}); choose one with --topic")
    if not matching and required:
        listed = ", ".join(sorted({f"{c.topic} ({c.msgtype})" for c in connections})) or "no topics"
        raise FileFormatError(f"{source}: no {msgtype} topic (the bag has {listed})")
    return matching


def _stamp(message, bag_time_ns: int) -> float:
    stamp = message.header.stamp
    seconds = stamp.sec + stamp.nanosec * 1e-9
    return seconds if seconds > 0 else bag_time_ns * 1e-9


def _vectors(reader, connections, attribute: str) -> tuple[np.ndarray, np.ndarray]:
    stamps, values = [], []
    for connection, bag_time, raw in reader.messages(connections=connections):
        message = reader.deserialize(raw, connection.msgtype)
        vector = getattr(message, attribute)
        stamps.append(_stamp(message, bag_time))
        values.append((vector.x, vector.y, vector.z))
    return np.array(stamps, dtype=float), np.array(values, dtype=float).reshape(-1, 3)


def read_ros2(path: str | os.PathLike[str], *, topic: str | None = None, imu_topic: str | None = None) -> SensorLog:
    """Read a ROS 2 bag's MagneticField (µT) and Imu (g) messages, in FRD."""
    require("rosbags", "ros", "reading ROS 2 bags")
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    source = str(path)
    if not Path(path).exists():
        raise FileFormatError(f"log {source} does not exist; check the path")
    try:
        with AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            magnetometer_connections = _choose(reader.connections, MAGNETIC_FIELD, topic, source, True)
            imu_connections = _choose(reader.connections, IMU, imu_topic, source, False)
            imu_left_out = not imu_connections and any(c.msgtype == IMU for c in reader.connections)
            stamps, field = _vectors(reader, magnetometer_connections, "magnetic_field")
            acc_stamps, acc = (
                _vectors(reader, imu_connections, "linear_acceleration") if imu_connections else (None, None)
            )
    except FileFormatError:
        raise
    except Exception as exc:  # rosbags raises its own error types for damaged bags
        raise FileFormatError(
            f"{source} is not a readable ROS 2 bag ({type(exc).__name__}: {one_line(exc)}); check the file"
        ) from None
    if field.shape[0] == 0:
        raise FileFormatError(f"{source}: the {MAGNETIC_FIELD} topic has no messages")
    order = np.argsort(stamps, kind="stable")
    with np.errstate(over="ignore"):  # a value beyond float range in µT is caught just below
        field_ut = flu_to_frd(field[order]) * unit_scale("T", "uT")
    if not np.isfinite(field_ut).all():
        raise FileFormatError(
            f"{source}: some MagneticField messages are NaN, infinite or beyond any field; remove them"
        )
    notes = ["ROS body frame (x forward, y left, z up) converted to FRD (y and z negated)"]
    if imu_left_out:  # (the reader's connections are gone once it is closed)
        notes.append("several Imu topics and none chosen (--imu-topic): the accelerometer was left out")
    return timed_log(
        field_ut,
        stamps[order],
        "uT",
        accelerometer_stamps=acc_stamps,
        accelerometer_mps2=flu_to_frd(acc),
        source=source,
        notes=notes,
    )
