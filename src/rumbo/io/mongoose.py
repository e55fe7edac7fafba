"""CKDevices Mongoose IMU text output, the seed's board: ``!ANG:roll,pitch,yaw,RAW:,ax,ay,az,gx,gy,gz,mx,my,mz,...``.

Each line carries the board's own attitude (``ANG``, degrees, kept as ``board_roll_deg``,
``board_pitch_deg``, ``board_yaw_deg``) and then the raw sensor words after ``RAW:``:
accelerometer, gyroscope and magnetometer, in ADC counts. Anything after the nine raw
numbers is ignored.

The HMC5883L's data registers are ordered X, Z, Y. This reader assumes the firmware
already reordered them, i.e. that the file holds the magnetometer as x, y, z (as the
Mongoose firmware prints it). If your firmware prints register order, swap the y and z
columns before fitting.
"""

from __future__ import annotations

import os

from .lines import Sample, parse_numbers, read_lines
from .log import SensorLog

__all__ = ["parse_mongoose_line", "read_mongoose", "EXAMPLE"]

EXAMPLE = "!ANG:1.2,-0.5,123.4,RAW:,12,-3,250,1,0,-2,-120,33,410"


def parse_mongoose_line(line: str) -> Sample:
    """One Mongoose line as a :class:`~rumbo.io.lines.Sample` (``ValueError`` when malformed).

    Examples
    --------
    >>> sample = parse_mongoose_line(EXAMPLE)
    >>> sample.magnetometer, sample.accelerometer
    ((-120.0, 33.0, 410.0), (12.0, -3.0, 250.0))
    """
    text = line.strip()
    if not text.startswith("!ANG:"):
        raise ValueError("not a !ANG: line")
    fields = [field.strip() for field in text[len("!ANG:") :].split(",")]
    marks = [i for i, field in enumerate(fields) if field.startswith("RAW:")]
    if len(marks) != 1:
        raise ValueError("no RAW: field")
    mark = marks[0]
    angles = parse_numbers(fields[:mark], 3, "ANG")
    after = fields[mark][len("RAW:") :].strip()
    raw_fields = ([after] if after else []) + fields[mark + 1 :]
    raw = parse_numbers(raw_fields, 9, "RAW")
    return Sample(
        magnetometer=(raw[6], raw[7], raw[8]),
        accelerometer=(raw[0], raw[1], raw[2]),
        extra=(
            ("board_roll_deg", angles[0]),
            ("board_pitch_deg", angles[1]),
            ("board_yaw_deg", angles[2]),
            ("gx", raw[3]),
            ("gy", raw[4]),
            ("gz", raw[5]),
        ),
    )


def read_mongoose(path: str | os.PathLike[str]) -> SensorLog:
    """Read a Mongoose text capture (counts; declare units with ``units=`` in :func:`rumbo.io.read_log`)."""
    return read_lines(path, parse_mongoose_line, "Mongoose", EXAMPLE)
