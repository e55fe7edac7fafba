"""ROS 2 bags of a simulated flight (``tests/support/flight_support.py``), written with rosbags'
own writer in ROS's conventions (REP 103: body x forward, y left, z up; world ENU), so the
reader's conversions to FRD/NED are tested against values converted here independently."""

from __future__ import annotations

import datetime

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types
#: FRD body vectors in FLU (and back): y and z negated.
FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])
#: NED world vectors in ENU (and back): north and east swap, down becomes up.
NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
_EPOCH = datetime.datetime(1970, 1, 1, tzinfo=datetime.timezone.utc)


def header(ns: int, frame: str):
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9), frame_id=frame
    )


def vector(values):
    return T["geometry_msgs/msg/Vector3"](x=float(values[0]), y=float(values[1]), z=float(values[2]))


def quaternion(wxyz):
    return T["geometry_msgs/msg/Quaternion"](w=float(wxyz[0]), x=float(wxyz[1]), y=float(wxyz[2]), z=float(wxyz[3]))


def enu_flu(attitude_wxyz: np.ndarray) -> np.ndarray:
    """Body FRD → NED quaternions as ROS's FLU → ENU ones: R' = NED_TO_ENU · R · FRD_TO_FLU."""
    rotation = Rotation.from_quat(attitude_wxyz[:, [1, 2, 3, 0]]).as_matrix()
    converted = Rotation.from_matrix(NED_TO_ENU @ rotation @ FRD_TO_FLU).as_quat()
    return converted[:, [3, 0, 1, 2]]


def magnetic_field(ns: int, tesla) -> object:
    return T["sensor_msgs/msg/MagneticField"](
        header=header(ns, "imu_link"), magnetic_field=vector(tesla), magnetic_field_covariance=np.zeros(9)
    )


def imu(ns: int, *, orientation=None, rate=(0.0, 0.0, 0.0), acceleration=(0.0, 0.0, 9.80665), rate_known=True):
    """An Imu message; ``orientation`` None says it has none (covariance −1), as ``rate_known`` does for the rate."""
    unknown = np.concatenate([[-1.0], np.zeros(8)])
    return T["sensor_msgs/msg/Imu"](
        header=header(ns, "imu_link"),
        orientation=quaternion((1.0, 0.0, 0.0, 0.0) if orientation is None else orientation),
        orientation_covariance=unknown if orientation is None else np.zeros(9),
        angular_velocity=vector(rate),
        angular_velocity_covariance=np.zeros(9) if rate_known else unknown,
        linear_acceleration=vector(acceleration),
        linear_acceleration_covariance=np.zeros(9),
    )


def odometry_message(ns: int, orientation) -> object:
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0), orientation=quaternion(orientation)
    )
    twist = T["geometry_msgs/msg/Twist"](linear=vector((0, 0, 0)), angular=vector((0, 0, 0)))
    return T["nav_msgs/msg/Odometry"](
        header=header(ns, "odom"),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def nav_sat_fix(ns: int, latitude: float, longitude: float, altitude: float, status: int = 0) -> object:
    return T["sensor_msgs/msg/NavSatFix"](
        header=header(ns, "gps"),
        status=T["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
        latitude=float(latitude),
        longitude=float(longitude),
        altitude=float(altitude),
        position_covariance=np.zeros(9),
        position_covariance_type=0,
    )


def battery_state(ns: int, discharge_amperes: float) -> object:
    """A BatteryState of a battery discharging at ``discharge_amperes`` (ROS: a negative current)."""
    return T["sensor_msgs/msg/BatteryState"](
        header=header(ns, "battery"),
        voltage=16.0,
        temperature=25.0,
        current=-float(discharge_amperes),
        charge=np.nan,
        capacity=np.nan,
        design_capacity=5.0,
        percentage=0.8,
        power_supply_status=2,
        power_supply_health=1,
        power_supply_technology=3,
        present=True,
        cell_voltage=np.zeros(0, np.float32),
        cell_temperature=np.zeros(0, np.float32),
        location="",
        serial_number="",
    )


def write_bag(path, timed, storage=StoragePlugin.MCAP) -> None:
    """Write ``timed`` (stamp ns, topic, message) in time order, one connection per topic."""
    with Writer(path, version=9, storage_plugin=storage) as writer:
        connections = {}
        for ns, topic, message in sorted(timed, key=lambda row: row[0]):
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, message.__msgtype__, typestore=STORE)
            writer.write(connections[topic], ns, STORE.serialize_cdr(message, message.__msgtype__))


def write_flight_bag(path, flight, *, storage=StoragePlugin.MCAP, imu_orientation=True, odometry=False):
    """A bag of ``flight``: MagneticField (tesla) at the magnetometer's rate, Imu at every base
    sample (with its orientation, or covariance −1 without), Odometry at 10 Hz when asked,
    NavSatFix at 5 Hz, BatteryState at 10 Hz; stamps on the wall clock."""
    stamps_ns = [
        (t - _EPOCH) // datetime.timedelta(microseconds=1) * 1000 for t in flight.utc(np.arange(len(flight.stamps_us)))
    ]
    orientation = enu_flu(flight.attitude)
    timed = []
    for i in flight.every("magnetometer"):
        timed.append(
            (stamps_ns[i], "/imu/mag", magnetic_field(stamps_ns[i], FRD_TO_FLU @ flight.magnetometer_gauss[i] * 1e-4))
        )
    for i in range(len(stamps_ns)):
        message = imu(
            stamps_ns[i],
            orientation=orientation[i] if imu_orientation else None,
            rate=FRD_TO_FLU @ flight.gyroscope[i],
            acceleration=FRD_TO_FLU @ flight.accelerometer_mps2[i],
        )
        timed.append((stamps_ns[i], "/imu/data", message))
    if odometry:
        timed += [
            (stamps_ns[i], "/odom", odometry_message(stamps_ns[i], orientation[i])) for i in flight.every("attitude")
        ]
    for i in flight.every("position"):
        timed.append((stamps_ns[i], "/fix", nav_sat_fix(stamps_ns[i], *flight.position[i])))
    for i in flight.every("current"):
        timed.append((stamps_ns[i], "/battery", battery_state(stamps_ns[i], flight.current[i])))
    write_bag(path, timed, storage)
