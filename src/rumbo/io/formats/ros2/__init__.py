"""ROS 2 bags (a rosbag2 folder, or a single ``.mcap`` / ``.db3`` file), through ``rosbags``
(``pip install 'rumbo[ros]'``).

The magnetometer is ``sensor_msgs/msg/MagneticField`` (tesla, read as µT; ``--units``
converts further). Beside it (:mod:`rumbo.io.formats.ros2.messages`):
``sensor_msgs/msg/Imu`` (accelerometer in m/s² to g, gyroscope in rad/s, and its
orientation when it has one), ``nav_msgs/msg/Odometry`` (the attitude when no Imu has an
orientation), ``sensor_msgs/msg/NavSatFix`` (position) and
``sensor_msgs/msg/BatteryState`` (current), resampled onto the magnetometer's stamps
(:mod:`rumbo.io.resample`). Times come from each message's ``header.stamp`` (the bag's
receive time when the stamp is zero); stamps on the wall clock (after 2001) give the log's
UTC start. ROS body frames are x forward, y left, z up (REP 103); they are turned into
rumbo's FRD (y and z negated), and ENU orientations into NED.

``topic`` picks the magnetometer topic when the bag has several; ``imu_topic`` the
Imu's. With several topics of another type and none chosen, that signal is left out
with a note.
"""

from __future__ import annotations

import datetime
import os
from pathlib import Path

import numpy as np

from ...._optional import require
from ....conventions import unit_scale
from ....errors import FileFormatError, one_line
from ...log import SensorLog
from ...resample import Stream, timed_log
from . import messages
from .messages import BATTERY_STATE, IMU, MAGNETIC_FIELD, NAV_SAT_FIX, ODOMETRY
from .types import typestore_for

__all__ = ["read_ros2", "MAGNETIC_FIELD", "IMU", "ODOMETRY", "NAV_SAT_FIX", "BATTERY_STATE"]

#: Stamps after this (2001-09-09, Unix time 1e9 s, in ns) are taken for wall-clock (UTC) time.
_WALL_CLOCK_NS = 10**18
_EPOCH = datetime.datetime(1970, 1, 1, tzinfo=datetime.timezone.utc)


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
        return []  # several of a kind and none chosen: leave it out rather than guess
    if len(topics) > 1:
        raise FileFormatError(f"{source}: several {msgtype} topics ({', '.join(topics)}); choose one with --topic")
    if not matching and required:
        listed = ", ".join(sorted({f"{c.topic} ({c.msgtype})" for c in connections})) or "no topics"
        raise FileFormatError(f"{source}: no {msgtype} topic (the bag has {listed})")
    return matching


class _Rows:
    """The rows of one message type: stamps, values, and the first message's frame ids."""

    def __init__(self) -> None:
        self.stamps: list[int] = []
        self.values: list[tuple] = []
        self.frames: tuple[str, str] | None = None
        self.topic = ""


def _read(reader, chosen: dict) -> dict[str, _Rows]:
    rows = {msgtype: _Rows() for msgtype in chosen}
    connections = [connection for group in chosen.values() for connection in group]
    store = typestore_for(connections)
    for connection, bag_time, raw in reader.messages(connections=connections):
        message = store.deserialize_cdr(raw, connection.msgtype)
        found = rows[connection.msgtype]
        found.stamps.append(messages.stamp(message, bag_time))
        found.values.append(messages.VALUES[connection.msgtype](message))
        if found.frames is None:
            found.frames = (str(message.header.frame_id), str(getattr(message, "child_frame_id", "")))
            found.topic = connection.topic
    return rows


def _arrays(found: _Rows, width: int, zero_ns: int) -> tuple[np.ndarray, np.ndarray]:
    """Seconds from ``zero_ns`` (exact integer differences first) and the values."""
    with np.errstate(invalid="ignore", over="ignore"):
        seconds = np.array([(stamp - zero_ns) * 1e-9 for stamp in found.stamps], dtype=float)
        return seconds, np.array(found.values, dtype=float).reshape(-1, width)


def _streams(rows: dict[str, _Rows], notes: list[str], zero_ns: int) -> tuple[dict[str, Stream | None], str]:
    """The signals beside the magnetometer, and the attitude's source; stamps in seconds
    from ``zero_ns``."""
    found: dict[str, Stream | None] = {}
    attitude_source = ""
    imu = rows.get(IMU)
    if imu is not None and imu.values:
        stamps, values = _arrays(imu, 10, zero_ns)
        ned = messages.is_ned(imu.frames[0])
        for name, columns in (("accelerometer", slice(0, 3)), ("gyroscope", slice(3, 6))):
            if np.isfinite(values[:, columns]).all(axis=1).any():  # Imu without a rate estimate: no gyroscope
                found[name] = Stream(stamps, messages.body_vectors(values[:, columns], ned), imu.topic)
        orientation = messages.attitudes(values[:, 6:10], ned)
        if np.isfinite(orientation).all(axis=1).any():
            found["attitude"] = Stream(stamps, orientation, f"{imu.topic} orientation")
            attitude_source = f"ROS {imu.topic} (Imu.orientation)"
    odometry = rows.get(ODOMETRY)
    if "attitude" not in found and odometry is not None and odometry.values:
        world, body = (messages.is_ned(frame) for frame in odometry.frames)
        if world != body:
            notes.append(f"{odometry.topic}: one of its frames is NED and the other is not: its attitude is left out")
        else:
            stamps, values = _arrays(odometry, 4, zero_ns)
            found["attitude"] = Stream(stamps, messages.attitudes(values, world), f"{odometry.topic} pose")
            attitude_source = f"ROS {odometry.topic} (Odometry.pose)"
            notes.append(
                f"attitude from {odometry.topic} (Odometry): its world frame {odometry.frames[0]!r} is taken as ENU "
                "(REP 103); an odometry frame's yaw origin may be arbitrary"
            )
    fix = rows.get(NAV_SAT_FIX)
    if fix is not None and fix.values:
        stamps, values = _arrays(fix, 3, zero_ns)
        found["position"] = Stream(stamps, values, f"{fix.topic} (NavSatFix)")
    battery = rows.get(BATTERY_STATE)
    if battery is not None and battery.values:
        stamps, values = _arrays(battery, 1, zero_ns)
        found["current"] = Stream(stamps, values[:, 0], f"{battery.topic} (BatteryState)")
        notes.append("BatteryState.current is negative when discharging (ROS); rumbo's current is positive then")
    return found, attitude_source


def read_ros2(path: str | os.PathLike[str], *, topic: str | None = None, imu_topic: str | None = None) -> SensorLog:
    """Read a ROS 2 bag's MagneticField (µT) messages and the signals beside them, in FRD/NED."""
    require("rosbags", "ros", "reading ROS 2 bags")
    from rosbags.rosbag2 import Reader

    source = str(path)
    if not Path(path).exists():
        raise FileFormatError(f"log {source} does not exist; check the path")
    notes: list[str] = []
    try:
        with Reader(Path(path)) as reader:
            connections = reader.connections
            chosen = {
                MAGNETIC_FIELD: _choose(connections, MAGNETIC_FIELD, topic, source, True),
                IMU: _choose(connections, IMU, imu_topic, source, False),
            }
            for msgtype in (ODOMETRY, NAV_SAT_FIX, BATTERY_STATE):
                chosen[msgtype] = _choose(connections, msgtype, None, source, False)
            for msgtype, group in chosen.items():
                if not group and any(c.msgtype == msgtype for c in connections):
                    option = " (--imu-topic)" if msgtype == IMU else ""
                    what = "the accelerometer was left out" if msgtype == IMU else "it was left out"
                    notes.append(f"several {msgtype.rsplit('/', 1)[-1]} topics and none chosen{option}: {what}")
            rows = _read(reader, {msgtype: group for msgtype, group in chosen.items() if group})
    except FileFormatError:
        raise
    except Exception as exc:  # rosbags raises its own error types for damaged bags
        raise FileFormatError(
            f"{source} is not a readable ROS 2 bag ({type(exc).__name__}: {one_line(exc)}); check the file"
        ) from None
    magnetometer = rows[MAGNETIC_FIELD]
    if not magnetometer.values:
        raise FileFormatError(f"{source}: the {MAGNETIC_FIELD} topic has no messages")
    zero_ns = min(magnetometer.stamps)
    stamps, field = _arrays(magnetometer, 3, zero_ns)
    order = np.argsort(stamps, kind="stable")
    ned = messages.is_ned(magnetometer.frames[0])
    with np.errstate(over="ignore", invalid="ignore"):  # a value beyond float range in µT is caught just below
        field_ut = messages.body_vectors(field[order], ned) * unit_scale("T", "uT")
    if not (np.isfinite(field_ut).all() and np.isfinite(stamps).all()):
        raise FileFormatError(
            f"{source}: some MagneticField messages are NaN, infinite or beyond any field; remove them"
        )
    if ned:
        notes.insert(0, f"frame {magnetometer.frames[0]!r} is FRD/NED (its _ned suffix, REP 103): not converted")
    else:
        notes.insert(0, "ROS body frame (x forward, y left, z up) converted to FRD (y and z negated)")
    streams, attitude_source = _streams(rows, notes, zero_ns)
    stamps = stamps[order]
    start = None
    if zero_ns > _WALL_CLOCK_NS:
        try:
            start = _EPOCH + datetime.timedelta(microseconds=zero_ns // 1000)
        except OverflowError:
            start = None
    else:
        notes.append("the stamps are not wall-clock time (simulated time?): the log's UTC start is unknown")
    return timed_log(
        field_ut,
        stamps,
        "uT",
        streams=streams,
        source=source,
        notes=notes,
        attitude_source=attitude_source,
        start_utc=start,
        metadata={"format": "ros2", "compass": magnetometer.topic},
    )
