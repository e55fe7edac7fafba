"""The checks' words for the sensor calibrated: a fit of the accelerometer's gravity sphere
speaks of gravity, motion and offsets, not of iron, magnets and the Earth's field.

The checks (:mod:`rumbo.assess.quality`, :mod:`~rumbo.assess.trust`,
:mod:`~rumbo.assess.diagnostics`) write for the magnetometer; :func:`in_words_of` rewrites
an accelerometer calibration's warnings through :data:`ACCELEROMETER_WORDS`, one table, and
marks the quality with its sensor (the reports then leave out what only a magnetometer has,
such as the heading error).
"""

from __future__ import annotations

import dataclasses
import re

from .quality import Quality

__all__ = ["ACCELEROMETER_WORDS", "in_words_of", "accelerometer_words"]

#: (pattern, replacement) applied in order to every warning of an accelerometer calibration.
ACCELEROMETER_WORDS: tuple[tuple[str, str], ...] = (
    (
        r"look for iron, magnets or current-carrying wires near the sensor during the recording, or a noisy sensor",
        "the board moved or vibrated while recording (hold it still in each pose, or keep only the still samples "
        "with --select/--exclude), or the sensor is noisy",
    ),
    (
        r"a magnet, iron or a current was near the sensor; record again away from it",
        "the board was accelerating (moved, tapped or vibrating); hold it still in each pose and record again",
    ),
    (
        r"much of the recording was near iron, magnets or wires; record again away from them",
        "much of the recording was in motion; hold the board still in each pose and record again",
    ),
    (r", or move the sensor away from the magnet,", ","),
    (r"\bhard-iron offset\b", "offset"),
    (r"\bsoft-iron matrix\b", "scale matrix"),
    (r"\bcalibrated field\b", "calibrated acceleration"),
    (r"\bthe field is\b", "the acceleration is"),
    (r"\bof the field\b", "of gravity"),
    (r"\bfield units\b", "g"),
)


def accelerometer_words(text: str) -> str:
    """``text`` of a magnetometer check in an accelerometer's words.

    Examples
    --------
    >>> accelerometer_words("the hard-iron offset is determined only to ±2.0% of the field")
    'the offset is determined only to ±2.0% of gravity'
    """
    for pattern, replacement in ACCELEROMETER_WORDS:
        text = re.sub(pattern, replacement, text)
    return text


def in_words_of(quality: Quality, sensor: str) -> Quality:
    """``quality`` marked with ``sensor``, its warnings in that sensor's words."""
    if sensor == "magnetometer":
        return dataclasses.replace(quality, sensor=sensor)
    trust = quality.trust
    if trust is not None and trust.withheld is not None:
        trust = dataclasses.replace(trust, withheld=accelerometer_words(trust.withheld))
    return dataclasses.replace(
        quality,
        sensor=sensor,
        trust=trust,
        warnings=tuple(accelerometer_words(warning) for warning in quality.warnings),
    )
