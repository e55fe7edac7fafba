"""Minimal ArduPilot DataFlash writers (binary and text), from the log format description
(ardupilot.org "Onboard log" / AP_Logger: a self-describing stream of FMT-defined messages).

Values are given in the units a reader sees (degrees, metres, amperes): the binary writer
stores the format's scaled integers (``c``/``C``/``e``/``E`` hundredths, ``L`` 1e-7 degrees)
as ArduPilot does, the text writer the values themselves, as ArduPilot's text logs hold
them. Only the formats of the message types written are defined (FMT first).
:func:`flight_messages` writes a simulated flight (``tests/support/flight_support.py``)."""

from __future__ import annotations

import struct

import numpy as np

_CHARS = {
    "Q": "Q", "q": "q", "B": "B", "b": "b", "M": "b", "h": "h", "H": "H", "i": "i", "I": "I", "f": "f", "d": "d",
    "n": "4s", "N": "16s", "Z": "64s", "c": "h", "C": "H", "e": "i", "E": "I", "L": "i",
}  # fmt: skip
#: Format characters the binary log stores scaled: the stored integer is value / scale.
_SCALES = {"c": 0.01, "C": 0.01, "e": 0.01, "E": 0.01, "L": 1e-7}

FORMATS = {
    # name: (type id, format, columns), as ArduPilot 4.x defines them (LogStructure.h)
    "FMT": (128, "BBnNZ", "Type,Length,Name,Format,Columns"),
    "PARM": (64, "QNf", "TimeUS,Name,Value"),
    "MAG": (65, "QBhhhhhhhhhBI", "TimeUS,I,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOX,MOY,MOZ,Health,S"),
    "IMU": (66, "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz"),
    "ATT": (67, "QffffffB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,AEKF"),
    "GPS": (68, "QBBIHBcLLeffffB", "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,Yaw,U"),
    "BAT": (69, "QBfffffcf", "TimeUS,Instance,Volt,VoltR,Curr,CurrTot,EnrgTot,Temp,Res"),
    "CTUN": (70, "Qffffffefffhh", "TimeUS,ThI,ABst,ThO,ThH,DAlt,Alt,BAlt,DSAlt,SAlt,TAlt,DCRt,CRt"),
    "RCOU": (71, "QHHHHHHHHHHHHHH", "TimeUS," + ",".join(f"C{k}" for k in range(1, 15))),
    "MSG": (72, "QZ", "TimeUS,Message"),
    "XKQ": (73, "QBffff", "TimeUS,C,Q1,Q2,Q3,Q4"),
    # ArduCopter 3.4's: centidegrees (ATT) and an int16 current in centiamperes (CURR)
    "ATT_OLD": (74, "QccccCCCC", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw"),
    "CURR": (75, "QhIhhhf", "TimeUS,Throttle,ThrInt,Volt,Curr,Vcc,CurrTot"),
    # EKF3's health (AP_NavEKF3_Logging.cpp), the fields rumbo reads: fault (FS), timeout (TS), solution (SS)
    "XKF4": (76, "QBfIBI", "TimeUS,C,SV,FS,TS,SS"),
}
#: Formats written under another message name (two definitions of ATT in one table).
_NAMES = {"ATT_OLD": "ATT"}


def _layout(fmt: str) -> str:
    return "<" + "".join(_CHARS[c] for c in fmt)


def _stored(fmt: str, values) -> list:
    stored = []
    for char, value in zip(fmt, values):
        if isinstance(value, str):
            value = value.encode()
        elif char in _SCALES:
            value = int(round(value / _SCALES[char]))
        stored.append(value)
    return stored


def _pack(name, values):
    type_id, fmt, _ = FORMATS[name]
    return bytes([0xA3, 0x95, type_id]) + struct.pack(_layout(fmt), *_stored(fmt, values))


def _used(messages) -> list[str]:
    names = {name for name, _ in messages}
    return ["FMT", *(name for name in FORMATS if name in names and name != "FMT")]


def write_bin(path, messages, truncate_to=None):
    """``messages``: list of (name, [values...]) in log order."""
    out = bytearray()
    for name in _used(messages):
        type_id, fmt, columns = FORMATS[name]
        length = 3 + struct.calcsize(_layout(fmt))
        out += _pack("FMT", [type_id, length, _NAMES.get(name, name), fmt, columns])
    for name, values in messages:
        out += _pack(name, values)
    with open(path, "wb") as stream:
        stream.write(bytes(out[:truncate_to]) if truncate_to else bytes(out))


def write_text(path, messages):
    lines = []
    for name in _used(messages):
        type_id, fmt, columns = FORMATS[name]
        length = 3 + struct.calcsize(_layout(fmt))
        lines.append(f"FMT, {type_id}, {length}, {_NAMES.get(name, name)}, {fmt}, {columns}")
    for name, values in messages:
        text = [f"{v:.9g}" if isinstance(v, float) else str(v) for v in values]
        lines.append(", ".join([_NAMES.get(name, name), *text]))
    with open(path, "w") as stream:
        stream.write("\n".join(lines) + "\n")


#: What flight_messages puts in PARM and MSG: a quadcopter on SERVO1..4 with a 1100-1900 µs range.
FLIGHT_PARAMETERS = {
    "SYSID_THISMAV": 7.0,
    "COMPASS_DEV_ID": 97539.0,
    "MOT_PWM_MIN": 1100.0,
    "MOT_PWM_MAX": 1900.0,
    **{f"SERVO{k}_FUNCTION": 32.0 + k for k in range(1, 5)},
}
FLIGHT_TEXTS = ("ArduCopter V4.5.7 (2a3dc4b7)", "ChibiOS: 6a85082c", "CubeOrange 003A0021 3331510A 39363430")


def _gps_week_ms(utc, gps_minus_utc):
    import datetime

    gps = utc + datetime.timedelta(seconds=gps_minus_utc) - datetime.datetime(1980, 1, 6, tzinfo=datetime.timezone.utc)
    week, rest = divmod(gps, datetime.timedelta(weeks=1))
    return week, rest // datetime.timedelta(milliseconds=1)


def flight_messages(flight, *, throttle="CTUN", attitude="ATT", current="BAT", gps_minus_utc=18):
    """The messages of an ArduCopter log of ``flight`` (``tests/support/flight_support.Flight``), in
    time order: the compass in mGauss without a correction (offsets 0), IMU at every base
    sample, ``attitude`` (ATT, ATT_OLD or XKQ), GPS, ``current`` (BAT or CURR) and
    ``throttle`` (CTUN or RCOU) at their rates."""
    messages = [("PARM", [0, name, value]) for name, value in FLIGHT_PARAMETERS.items()]
    messages += [("MSG", [0, text]) for text in FLIGHT_TEXTS]
    timed = []
    stamps = flight.stamps_us
    for i in range(len(stamps)):
        gyro, acc = flight.gyroscope[i], flight.accelerometer_mps2[i]
        timed.append(
            (
                stamps[i],
                1,
                ("IMU", [int(stamps[i]), 0, *map(float, gyro), *map(float, acc), 0, 0, 25.0, 1, 1, 400, 400]),
            )
        )
    for i in flight.every("magnetometer"):
        field = np.round(flight.magnetometer_gauss[i] * 1000.0).astype(int)  # int16 mGauss
        timed.append(
            (stamps[i], 2, ("MAG", [int(stamps[i]), 0, *map(int, field), 0, 0, 0, 0, 0, 0, 1, int(stamps[i])]))
        )
    euler = _euler_deg(flight.attitude)
    for i in flight.every("attitude"):
        roll, pitch, yaw = (float(v) for v in euler[i])
        if attitude == "XKQ":
            entry = ("XKQ", [int(stamps[i]), 0, *map(float, flight.attitude[i])])
        else:
            extra = [0.0, 0.0] if attitude == "ATT_OLD" else [1]
            entry = (attitude, [int(stamps[i]), 0.0, roll, 0.0, pitch, 0.0, yaw % 360.0, *extra])
        timed.append((stamps[i], 3, entry))
    for i, utc in zip(flight.every("position"), flight.utc(flight.every("position"))):
        week, milliseconds = _gps_week_ms(utc, gps_minus_utc)
        lat, lon, alt = (float(v) for v in flight.position[i])
        timed.append(
            (
                stamps[i],
                4,
                ("GPS", [int(stamps[i]), 0, 3, milliseconds, week, 12, 0.8, lat, lon, alt, 5.0, 0.0, 0.0, 0.0, 1]),
            )
        )
    for i in flight.every("current"):
        amps = float(flight.current[i])
        if current == "CURR":
            entry = ("CURR", [int(stamps[i]), 0, 0, 1600, int(round(amps * 100)), 5000, 0.0])
        else:
            entry = ("BAT", [int(stamps[i]), 0, 16.0, 16.1, amps, 0.0, 0.0, 25.0, 0.01])
        timed.append((stamps[i], 5, entry))
    for i in flight.every("throttle"):
        level = float(flight.throttle[i])
        if throttle == "RCOU":
            pwm = int(round(1100 + 800 * level))
            entry = ("RCOU", [int(stamps[i]), pwm, pwm, pwm, pwm, 1500, 1500, *([0] * 8)])
        else:
            entry = ("CTUN", [int(stamps[i]), 0.0, 0.0, level, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0])
        timed.append((stamps[i], 6, entry))
    return messages + [entry for _, _, entry in sorted(timed, key=lambda row: (row[0], row[1]))]


def _euler_deg(attitude_wxyz):
    """Roll, pitch, yaw (degrees, ZYX) of body→NED quaternions, as ArduPilot logs them."""
    from scipy.spatial.transform import Rotation

    yaw, pitch, roll = Rotation.from_quat(attitude_wxyz[:, [1, 2, 3, 0]]).as_euler("ZYX", degrees=True).T
    return np.column_stack([roll, pitch, yaw])
