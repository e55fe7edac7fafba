"""CKDevices Mongoose IMU text output, the seed's board, and the Razor-style AHRS lines it comes from.

The Mongoose firmware (``ckdevices_Mongoose9DOF_Base_AHRS_1_1``, ``Output.pde``,
``printdata()``) prints ``!`` and then, by its ``PRINT_*`` switches, labelled words:

- ``ANG:,roll,pitch,yaw`` — the board's own attitude (degrees; ``PRINT_EULER``);
- ``,SEN:,`` accelerometer x y z, gyroscope x y z, magnetometer x y z, magnetic heading
  (radians), barometer temperature and pressure — the sensors *corrected* by the
  firmware's own offsets (``mongooseCalibrate``) (``PRINT_SENSOR_DATA``);
- ``,RAW:,`` accelerometer, gyroscope and magnetometer x y z as the sensors' registers
  give them (``PRINT_SENSOR_DATA_RAW``);
- ``,DCM:`` the nine direction-cosine entries ×10⁷ (``PRINT_DCM``; no comma after the colon).

So ``!ANG:,1.2,-0.5,123.4,SEN:,...,RAW:,...`` with every switch on, ``!,RAW:,...`` with
only the raw words, and the older ``!ANG:1.2,-0.5,123.4,RAW:,...``. The Razor 9DOF AHRS
(and Pololu MinIMU-9) firmware of the same lineage prints ``!ANG:r,p,y,AN:`` gyroscope,
accelerometer and magnetometer words instead. Every combination is read; a label may be
followed by a comma or directly by its first number, and anything after a section's
numbers (``***``) is ignored.

The sensors are read from the **RAW** words when the line has them (what a calibration
must be fitted to: the firmware's offsets not yet applied), else from **SEN** (then a
note says the firmware's offsets are in them), else from **AN**. What the firmware's
code says about their units and frame (the body frame is FRD, as rumbo's):

- magnetometer: counts of the HMC5883L (HMC5843 on early boards), already reordered to
  x, y, z by the HMC58X3 driver (the chip's registers are X, Z, Y); the gain after the
  driver's self-test is its gain setting 0 (1370 counts per gauss on the HMC5883L);
- accelerometer: ADXL345 counts at full resolution, 256 per g (the firmware's
  ``GRAVITY``). RAW reads specific force, as rumbo's convention wants (a level board:
  about (0, 0, −256)); SEN is the *negated* vector the DCM uses as gravity's direction,
  so the reader turns its sign back;
- gyroscope: ITG-3200 counts at ±2000 °/s,
  :data:`rumbo.io.formats.uquad.GYROSCOPE_LSB_PER_DPS` per °/s (the firmware's
  ``Gyro_Gain``) in RAW, degrees per second in SEN; both read into rad/s.
  Razor ``AN`` gyroscope words depend on the board (analog gyros) and are kept as
  ``gyro_x_counts``... extra columns.

The board's angles are kept as ``board_roll_deg``, ``board_pitch_deg``, ``board_yaw_deg``
(from ``DCM`` when there is no ``ANG``); SEN's heading, temperature and pressure as
``board_heading_deg``, ``temperature`` and ``pressure``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

from ..atomic import read_text
from ..lines import Sample, parse_lines, parse_numbers, samples_to_log
from ..log import SensorLog
from .uquad import GYROSCOPE_LSB_PER_DPS

__all__ = ["parse_mongoose_line", "read_mongoose", "EXAMPLE", "SECTIONS"]

#: A line of the seed firmware with PRINT_EULER, PRINT_SENSOR_DATA and PRINT_SENSOR_DATA_RAW on.
EXAMPLE = (
    "!ANG:,1.20,-0.50,123.40,SEN:,-12,29,256,-0.03,0.00,0.01,-112,149,394,2.15,215,101325,"
    "RAW:,10,-56,-271,14,0,-7,-120,33,410"
)

#: Section label → how many numbers it holds.
SECTIONS = {"ANG": 3, "SEN": 12, "RAW": 9, "AN": 9, "DCM": 9}

#: Where the sensors are read from, in order of preference.
_SENSOR_WORDS = ("RAW", "SEN", "AN")


def _sections(line: str) -> dict[str, list[str]]:
    """The labelled words of a ``!`` line: label → the fields after it."""
    text = line.strip()
    if not text.startswith("!"):
        raise ValueError("not a '!' line")
    sections: dict[str, list[str]] = {}
    current = None
    for field in (part.strip() for part in text[1:].split(",")):
        label, colon, rest = field.partition(":")
        if colon and label.isalpha() and label.isupper():
            if label in sections:
                raise ValueError(f"{label}: twice on one line")
            current = sections.setdefault(label, [])
            if rest.strip():
                current.append(rest.strip())
        elif current is not None:
            current.append(field)
        elif field:
            raise ValueError(f"{field[:20]!r} before any label")
    return sections


def _vector(values: Sequence[float], scale: float = 1.0) -> tuple[float, float, float]:
    return (values[0] * scale, values[1] * scale, values[2] * scale)


def _board_angles(sections: dict[str, list[str]]) -> list[tuple[str, float]]:
    if "ANG" in sections:
        roll, pitch, yaw = parse_numbers(sections["ANG"], 3, "ANG")
    elif "DCM" in sections:  # the firmware's Euler_angles() on the matrix it printed
        d = [value * 1e-7 for value in parse_numbers(sections["DCM"], 9, "DCM")]
        pitch = -math.degrees(math.asin(max(-1.0, min(1.0, d[6]))))
        roll, yaw = math.degrees(math.atan2(d[7], d[8])), math.degrees(math.atan2(d[3], d[0]))
    else:
        return []
    return [("board_roll_deg", roll), ("board_pitch_deg", pitch), ("board_yaw_deg", yaw)]


def parse_mongoose_line(line: str) -> Sample:
    """One Mongoose (or Razor AHRS) line as a :class:`~rumbo.io.lines.Sample` (``ValueError``
    when malformed or without sensor words).

    Examples
    --------
    >>> sample = parse_mongoose_line(EXAMPLE)
    >>> sample.words, sample.magnetometer, sample.accelerometer
    ('RAW', (-120.0, 33.0, 410.0), (10.0, -56.0, -271.0))
    >>> round(sample.gyroscope[0], 6)  # 14 counts at 14.375 per deg/s, in rad/s
    0.016998
    >>> parse_mongoose_line("!,SEN:,-12,29,256,4.0,0,0,-112,149,394,2.15,215,101325").accelerometer
    (12.0, -29.0, -256.0)
    """
    sections = _sections(line)
    words = next((name for name in _SENSOR_WORDS if name in sections), None)
    if words is None:
        raise ValueError(
            "no RAW:, SEN: or AN: words (the board's sensors); turn on PRINT_SENSOR_DATA_RAW in the firmware"
        )
    values = parse_numbers(sections[words], SECTIONS[words], words)
    extra = _board_angles(sections)
    if words == "RAW":
        accelerometer, gyroscope = _vector(values[0:3]), _vector(values[3:6], math.radians(1 / GYROSCOPE_LSB_PER_DPS))
        magnetometer = _vector(values[6:9])
    elif words == "SEN":
        accelerometer = _vector(values[0:3], -1.0)  # SEN holds gravity's direction; rumbo reads specific force
        gyroscope, magnetometer = _vector(values[3:6], math.radians(1.0)), _vector(values[6:9])
    else:  # Razor AN: gyroscope, accelerometer, magnetometer
        accelerometer, magnetometer, gyroscope = _vector(values[3:6]), _vector(values[6:9]), None
        extra += [(f"gyro_{axis}_counts", value) for axis, value in zip("xyz", values[0:3])]
    if "SEN" in sections:
        heading, temperature, pressure = parse_numbers(sections["SEN"], 12, "SEN")[9:12]
        extra += [("board_heading_deg", math.degrees(heading)), ("temperature", temperature), ("pressure", pressure)]
    return Sample(
        magnetometer=magnetometer, accelerometer=accelerometer, gyroscope=gyroscope, extra=tuple(extra), words=words
    )


_NOTES = {
    "RAW": "sensors read from the RAW: words (registers before the firmware's offsets); gyroscope at the ITG-3200's "
    f"{GYROSCOPE_LSB_PER_DPS} counts per deg/s",
    "SEN": "no RAW: words: sensors read from the SEN: words, which the firmware already corrected with its own "
    "offsets (mongooseCalibrate), so a calibration fitted to them applies to SEN: output only; turn on "
    "PRINT_SENSOR_DATA_RAW for the raw registers",
    "AN": "sensors read from the AN: words (Razor AHRS style); the gyroscope words are kept as gyro_x_counts.. "
    "(their scale depends on the board)",
}


def read_mongoose(path: str | os.PathLike[str]) -> SensorLog:
    """Read a Mongoose (or Razor AHRS) text capture: magnetometer and accelerometer in counts
    (declare units with ``units=`` in :func:`rumbo.io.read_log`), gyroscope in rad/s.

    The sensors of every sample come from the same words: RAW when any line has them (lines
    without are skipped and counted), else SEN, else AN.
    """
    parsed = parse_lines(read_text(path, what="log"), parse_mongoose_line)
    parsed.check(str(path), "Mongoose", EXAMPLE)
    words = next(name for name in _SENSOR_WORDS if any(sample.words == name for sample in parsed.samples))
    samples = [sample for sample in parsed.samples if sample.words == words]
    notes = [_NOTES[words], *parsed.skipped_note()]
    if len(samples) < len(parsed.samples):
        other = len(parsed.samples) - len(samples)
        notes.append(f"skipped {other} line{'s' if other != 1 else ''} without {words}: words")
    return samples_to_log(samples, source=str(path), notes=notes)
