"""uQuad raw tab-separated output: ``A<TAB>dt_us<TAB>ax ay az gx gy gz mx my mz temp pres<TAB>Z``.

Fourteen tab-separated fields framed by ``A`` and ``Z``: the microseconds since the
previous sample, accelerometer, gyroscope and magnetometer in ADC counts, temperature
and pressure. The time column is the running sum of ``dt_us`` (seconds, starting at 0).

As for the Mongoose reader, the magnetometer is assumed to be in x, y, z order as the
driver prints it (the HMC5883L's own register order is X, Z, Y).

The gyroscope becomes ``SensorLog.gyroscope`` in rad/s: the uQuad's IMU is a CKDevices
Mongoose, whose gyroscope is an InvenSense ITG-3200, and the ITG-3200 has one usable
full scale (±2000 °/s, ``FS_SEL = 3``) with a sensitivity of 14.375 LSB per °/s (its
datasheet). Its zero-rate offset (up to ±40 °/s by the datasheet) is not removed. Its
axes are the board's, as printed, like the accelerometer's and the magnetometer's.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from ..lines import Sample, parse_numbers, read_lines
from ..log import SensorLog

__all__ = ["parse_uquad_line", "read_uquad", "EXAMPLE", "GYROSCOPE_LSB_PER_DPS"]

#: The ITG-3200's sensitivity at its full scale of ±2000 °/s (datasheet): counts per °/s.
GYROSCOPE_LSB_PER_DPS = 14.375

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
        gyroscope=tuple(np.radians(np.array(values[4:7]) / GYROSCOPE_LSB_PER_DPS).tolist()),  # type: ignore[arg-type]
        extra=(
            ("temperature", values[10]),
            ("pressure", values[11]),
        ),
    )


def read_uquad(path: str | os.PathLike[str]) -> SensorLog:
    """Read a uQuad raw capture (counts; declare units with ``units=`` in :func:`rumbo.io.read_log`),
    with the gyroscope in rad/s (see the module notes).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> fields = EXAMPLE.split(chr(9))
    >>> fields[5:8] = ["0", "0", "14375"]  # gx, gy, gz: 1000 °/s about z
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "uquad.log"
    >>> _ = path.write_text(chr(9).join(fields) + chr(10))
    >>> log = read_uquad(path)
    >>> np.degrees(log.gyroscope).round(6).tolist(), "gz" in log.extra
    ([[0.0, 0.0, 1000.0]], False)
    """
    log = read_lines(path, parse_uquad_line, "uQuad", EXAMPLE.replace("\t", "\\t"))
    note = (
        f"gyroscope: ITG-3200 counts at {GYROSCOPE_LSB_PER_DPS} per °/s (the Mongoose's, full scale ±2000 °/s) "
        "converted to rad/s; zero-rate offset not removed"
    )
    return dataclasses.replace(  # the gyroscope is in rad/s from parse_uquad_line (rumbo record writes it so too)
        log,
        notes=(*log.notes, note),
        metadata={**log.metadata, "format": "uquad"},
    )
