"""Minimal ArduPilot DataFlash writers (binary and text), from the log format description
(ardupilot.org "Onboard log" / AP_Logger: a self-describing stream of FMT-defined messages)."""

from __future__ import annotations

import struct

_CHARS = {"Q": "Q", "B": "B", "h": "h", "f": "f", "I": "I", "n": "4s", "N": "16s", "Z": "64s", "H": "H"}

FORMATS = {
    # name: (type id, format, columns), as ArduPilot 4.x defines them
    "FMT": (128, "BBnNZ", "Type,Length,Name,Format,Columns"),
    "PARM": (64, "QNf", "TimeUS,Name,Value"),
    "MAG": (65, "QBhhhhhhhhhBI", "TimeUS,I,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOX,MOY,MOZ,Health,S"),
    "IMU": (66, "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz"),
}


def _layout(fmt: str) -> str:
    return "<" + "".join(_CHARS[c] for c in fmt)


def _pack(name, values):
    type_id, fmt, _ = FORMATS[name]
    values = [v.encode() if isinstance(v, str) else v for v in values]
    return bytes([0xA3, 0x95, type_id]) + struct.pack(_layout(fmt), *values)


def write_bin(path, messages, truncate_to=None):
    """``messages``: list of (name, [values...]) in log order."""
    out = bytearray()
    for name, (type_id, fmt, columns) in FORMATS.items():
        length = 3 + struct.calcsize(_layout(fmt))
        out += _pack("FMT", [type_id, length, name, fmt, columns])
    for name, values in messages:
        out += _pack(name, values)
    with open(path, "wb") as stream:
        stream.write(bytes(out[:truncate_to]) if truncate_to else bytes(out))


def write_text(path, messages):
    lines = []
    for name, (type_id, fmt, columns) in FORMATS.items():
        length = 3 + struct.calcsize(_layout(fmt))
        lines.append(f"FMT, {type_id}, {length}, {name}, {fmt}, {columns}")
    for name, values in messages:
        lines.append(", ".join([name, *(f"{v:.9g}" if isinstance(v, float) else str(v) for v in values)]))
    with open(path, "w") as stream:
        stream.write("\n".join(lines) + "\n")
