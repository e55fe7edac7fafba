"""PJRC MotionCal's serial line: ``Raw:ax,ay,az,gx,gy,gz,mx,my,mz`` (nine integers).

This is what Teensy's NXPMotionSense and Adafruit's AHRS "calibration" sketches print for
MotionCal. The integers are fixed-scale words (MotionCal's ``imuread.h``): the
accelerometer in 1/8192 g, the gyroscope in 1/16 °/s, the magnetometer in 0.1 µT. The
parser returns them in those physical units — the magnetometer in µT (see
:data:`MOTIONCAL_UNITS`), the accelerometer in g, and the gyroscope in °/s as the extra
columns ``gx_dps, gy_dps, gz_dps`` — so a calibration fitted on them can be sent back to
the board (:func:`rumbo.export.nxp.motioncal_packet` expects µT).

MotionCal accepts each word only within the 16-bit range, and so does this parser. The
board's own ``Cal1:``/``Cal2:`` echo lines are not samples (``ValueError``).
"""

from __future__ import annotations

from ..lines import Sample, parse_numbers

__all__ = ["parse_motioncal_line", "EXAMPLE", "MOTIONCAL_UNITS", "COUNTS_PER_UT", "COUNTS_PER_G", "COUNTS_PER_DPS"]

EXAMPLE = "Raw:-8,12,8190,1,-2,0,312,-45,-410"

#: MotionCal's fixed scales (imuread.h: 0.1 µT, 1/8192 g and 1/16 °/s per count); dividing
#: by them gives the nearest double to the decimal value (12.3 µT, not 12.300000000000001).
COUNTS_PER_UT = 10.0
COUNTS_PER_G = 8192.0
COUNTS_PER_DPS = 16.0
#: Units of the magnetometer and accelerometer values :func:`parse_motioncal_line` returns.
MOTIONCAL_UNITS = ("uT", "g")

_WORD = (-32768, 32767)


def parse_motioncal_line(line: str) -> Sample:
    """One ``Raw:`` line as a :class:`~rumbo.io.lines.Sample` in µT, g and °/s (``ValueError`` when malformed).

    Examples
    --------
    >>> sample = parse_motioncal_line(EXAMPLE)
    >>> sample.magnetometer
    (31.2, -4.5, -41.0)
    >>> [round(value, 4) for value in sample.accelerometer]
    [-0.001, 0.0015, 0.9998]
    >>> parse_motioncal_line("Raw:1,2,3")
    Traceback (most recent call last):
    ...
    ValueError: Raw: expected 9 numbers, got 3
    """
    text = line.strip()
    if not text.startswith("Raw:"):
        raise ValueError("not a Raw: line")
    fields = [field.strip() for field in text[len("Raw:") :].split(",")]
    if len(fields) != 9:
        raise ValueError(f"Raw: expected 9 numbers, got {len(fields)}")
    if not all(field.lstrip("-").isdigit() for field in fields):
        raise ValueError("Raw: the words are integers")
    words = parse_numbers(fields, 9, "Raw:")
    if not all(_WORD[0] <= word <= _WORD[1] for word in words):
        raise ValueError("Raw: a word outside the 16-bit range")
    return Sample(
        magnetometer=(words[6] / COUNTS_PER_UT, words[7] / COUNTS_PER_UT, words[8] / COUNTS_PER_UT),
        accelerometer=(words[0] / COUNTS_PER_G, words[1] / COUNTS_PER_G, words[2] / COUNTS_PER_G),
        extra=(
            ("gx_dps", words[3] / COUNTS_PER_DPS),
            ("gy_dps", words[4] / COUNTS_PER_DPS),
            ("gz_dps", words[5] / COUNTS_PER_DPS),
        ),
    )
