"""uQuad raw tab-separated output: ``A<TAB>dt_us<TAB>ax ay az gx gy gz mx my mz temp pres<TAB>Z``.

Fourteen tab-separated fields framed by ``A`` and ``Z``: the microseconds since the
previous sample, accelerometer, gyroscope and magnetometer in ADC counts, temperature
and pressure. The time column is the running sum of ``dt_us`` (seconds, starting at 0).
The gyroscope is read into rad/s at the ITG-3200's 14.375 counts per °/s (uQuad's
``IMU_GYRO_DEFAULT_GAIN``, the Mongoose firmware's ``Gyro_Gain``).

As for the Mongoose reader, the magnetometer is assumed to be in x, y, z order as the
driver prints it (the HMC5883L's own register order is X, Z, Y).
"""

from __future__ import annotations

import math
import os

from .lines import Sample, parse_numbers, read_lines
from .log import SensorLog
from .mongoose import ITG3200_COUNTS_PER_DPS

__all__ = ["parse_uquad_line", "read_uquad", "EXAMPLE"]

EXAMPLE = "A\t10000\t12\t-3\t250\t1\t0\t-2\t-120\t33\t410\t215\t101325\tZ"


def parse_uquad_line(line: str) -> Sample:
    """One uQuad line as a :class:`~rumbo.io.lines.Sample` (``ValueError`` when malformed).

    Examples
    --------
    >>> sample = parse_uquad_line(EXAMPLE)
    >>> sample.magnetometer, sample.dt
    ((-120.0, 33.0, 410.0), 0.01)
    """
    fields = line.strip("\r\n").split("\t")
    if len(fields) != 14 or fields[0].strip() != "A" or fields[-1].strip() != "Z":
        raise ValueError("not an A ... Z line of 14 tab-separated fields")
    values = parse_numbers(fields[1:13], 12, "uquad")
    if values[0] < 0:
        raise ValueError("negative dt")
    return Sample(
        magnetometer=(values[7], values[8], values[9]),
        accelerometer=(values[1], values[2], values[3]),
        dt=values[0] * 1e-6,
        gyroscope=tuple(math.radians(value / ITG3200_COUNTS_PER_DPS) for value in values[4:7]),  # type: ignore[arg-type]
        extra=(
            ("temperature", values[10]),
            ("pressure", values[11]),
        ),
    )


def read_uquad(path: str | os.PathLike[str]) -> SensorLog:
    """Read a uQuad raw capture (counts; declare units with ``units=`` in :func:`rumbo.io.read_log`)."""
    return read_lines(path, parse_uquad_line, "uQuad", EXAMPLE.replace("\t", "\\t"))
