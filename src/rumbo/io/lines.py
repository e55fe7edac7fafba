"""Line-oriented board output (one sample per text line), shared by files and live capture.

A *line format* is a function ``parse(line) -> Sample`` that raises ``ValueError`` for a
line that is not a complete, well-formed sample. :func:`read_lines` turns a text file of
such lines into a :class:`SensorLog`, skipping (and counting) the bad lines that any
serial capture has: a partial first line, a line cut by the disconnect, noise.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from ..errors import FileFormatError
from .atomic import read_text
from .log import SensorLog

__all__ = ["Sample", "LineParser", "samples_to_log", "read_lines", "parse_numbers", "parse_csv_line"]


@dataclasses.dataclass(frozen=True)
class Sample:
    """One sample of a line format.

    ``dt`` is the board's own time since the previous sample, in seconds, when it sends
    one; ``extra`` holds other named numbers of the line (gyroscope, temperature, ...).
    """

    magnetometer: tuple[float, float, float]
    accelerometer: tuple[float, float, float] | None = None
    dt: float | None = None
    extra: tuple[tuple[str, float], ...] = ()


LineParser = Callable[[str], Sample]


def parse_numbers(fields: Sequence[str], count: int, what: str) -> list[float]:
    """``count`` finite numbers from ``fields`` (``ValueError`` naming ``what`` otherwise).

    Examples
    --------
    >>> parse_numbers(["1", " 2.5", "-3"], 3, "mag")
    [1.0, 2.5, -3.0]
    """
    if len(fields) < count:
        raise ValueError(f"{what}: expected {count} numbers, got {len(fields)}")
    values = [float(field) for field in fields[:count]]
    if not all(math.isfinite(value) for value in values):
        raise ValueError(f"{what}: not finite")
    return values


def parse_csv_line(line: str) -> Sample:
    """A bare numeric line ``mx,my,mz`` or ``mx,my,mz,ax,ay,az`` (commas, tabs or spaces).

    Examples
    --------
    >>> parse_csv_line("1,2,3,0,0,-1").accelerometer
    (0.0, 0.0, -1.0)
    """
    text = line.strip().replace("\t", ",").replace(";", ",")
    fields = [field for field in (text.split(",") if "," in text else text.split()) if field.strip()]
    if len(fields) not in (3, 6):
        raise ValueError(f"expected 3 or 6 numbers, got {len(fields)} fields")
    values = parse_numbers(fields, len(fields), "csv line")
    accelerometer = tuple(values[3:6]) if len(values) == 6 else None
    return Sample(tuple(values[:3]), accelerometer)  # type: ignore[arg-type]


def samples_to_log(samples: Sequence[Sample], *, source: str, notes: Iterable[str] = ()) -> SensorLog:
    """Stack samples into a :class:`SensorLog` (accelerometer/time only when every sample has them)."""
    magnetometer = np.array([sample.magnetometer for sample in samples], dtype=float).reshape(-1, 3)
    accelerometer = None
    if samples and all(sample.accelerometer is not None for sample in samples):
        accelerometer = np.array([sample.accelerometer for sample in samples], dtype=float)
    time = None
    if samples and all(sample.dt is not None for sample in samples):
        steps = np.array([sample.dt for sample in samples], dtype=float)
        time = np.cumsum(steps) - steps[0]
    extra: dict[str, np.ndarray] = {}
    names = [name for name, _ in samples[0].extra] if samples else []
    for name in names:
        values = [dict(sample.extra).get(name) for sample in samples]
        if all(value is not None for value in values):
            extra[name] = np.array(values, dtype=float)
    return SensorLog(
        magnetometer=magnetometer,
        accelerometer=accelerometer,
        time=time,
        extra=extra,
        source=source,
        notes=tuple(notes),
    )


def read_lines(path: str | os.PathLike[str], parse: LineParser, format_name: str, example: str) -> SensorLog:
    """Read a text file of one-sample lines with ``parse``; bad lines are skipped and counted.

    Raises :class:`~rumbo.errors.FileFormatError` when no line at all is a sample.
    """
    text = read_text(path, what="log")
    samples: list[Sample] = []
    bad = 0
    first_bad = 0
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            samples.append(parse(line))
        except ValueError:
            bad += 1
            first_bad = first_bad or number
    if not samples:
        raise FileFormatError(
            f"{path}: no line is a {format_name} sample (expected lines like {example!r}); check --format"
        )
    notes = [f"skipped {bad} malformed line{'s' if bad != 1 else ''} (first at line {first_bad})"] if bad else []
    return samples_to_log(samples, source=str(path), notes=notes)
