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

__all__ = [
    "Sample",
    "LineParser",
    "ParsedLines",
    "parse_lines",
    "samples_to_log",
    "read_lines",
    "parse_numbers",
    "parse_csv_line",
]


@dataclasses.dataclass(frozen=True)
class Sample:
    """One sample of a line format.

    ``gyroscope`` is in rad/s; ``dt`` is the board's own time since the previous sample, in
    seconds, when it sends one; ``extra`` holds other named numbers of the line
    (temperature, the board's own angles, ...); ``words`` names the part of the line the
    sensors were read from (e.g. ``"RAW"``), for a format with several.
    """

    magnetometer: tuple[float, float, float]
    accelerometer: tuple[float, float, float] | None = None
    dt: float | None = None
    extra: tuple[tuple[str, float], ...] = ()
    gyroscope: tuple[float, float, float] | None = None
    words: str = ""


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


def _vectors(samples: Sequence[Sample], name: str) -> np.ndarray | None:
    values = [getattr(sample, name) for sample in samples]
    return np.array(values, dtype=float) if values and all(value is not None for value in values) else None


def samples_to_log(samples: Sequence[Sample], *, source: str, notes: Iterable[str] = ()) -> SensorLog:
    """Stack samples into a :class:`SensorLog` (accelerometer, gyroscope and time only when
    every sample has them)."""
    magnetometer = np.array([sample.magnetometer for sample in samples], dtype=float).reshape(-1, 3)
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
        accelerometer=_vectors(samples, "accelerometer"),
        gyroscope=_vectors(samples, "gyroscope"),
        time=time,
        extra=extra,
        source=source,
        notes=tuple(notes),
    )


@dataclasses.dataclass(frozen=True)
class ParsedLines:
    """The samples of a text of one-sample lines, and the lines that were not samples.

    ``problem`` is what the parser said of most bad lines, ``problem_line`` the first of them.
    """

    samples: list[Sample]
    bad: int = 0
    first_bad: int = 0
    problem: str = ""
    problem_line: int = 0

    def skipped_note(self) -> list[str]:
        """The note on skipped lines (none when every line was a sample)."""
        if not self.bad:
            return []
        return [f"skipped {self.bad} malformed line{'s' if self.bad != 1 else ''} (first at line {self.first_bad})"]

    def check(self, source: str, format_name: str, example: str) -> None:
        """Raise :class:`~rumbo.errors.FileFormatError` when no line at all is a sample."""
        if not self.samples:
            problem = f"; line {self.problem_line}: {self.problem}" if self.problem else ""
            raise FileFormatError(
                f"{source}: no line is a {format_name} sample (expected lines like {example!r}{problem}); "
                "check --format"
            )


def parse_lines(text: str, parse: LineParser) -> ParsedLines:
    """Every line of ``text`` parsed by ``parse``; blank lines ignored, bad ones counted.

    Examples
    --------
    >>> parsed = parse_lines("1,2,3\\nnoise\\n4,5,6\\n", parse_csv_line)
    >>> len(parsed.samples), parsed.bad, parsed.first_bad
    (2, 1, 2)
    """
    samples: list[Sample] = []
    bad = first_bad = 0
    problems: dict[str, list[int]] = {}  # what the parser said → [how many lines, the first]
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            samples.append(parse(line))
        except ValueError as exc:
            bad += 1
            first_bad = first_bad or number
            problems.setdefault(str(exc), [0, number])[0] += 1
    problem, (_, line) = max(problems.items(), key=lambda item: item[1][0]) if problems else ("", (0, 0))
    return ParsedLines(samples, bad, first_bad, problem, line)


def read_lines(path: str | os.PathLike[str], parse: LineParser, format_name: str, example: str) -> SensorLog:
    """Read a text file of one-sample lines with ``parse``; bad lines are skipped and counted.

    Raises :class:`~rumbo.errors.FileFormatError` when no line at all is a sample.
    """
    parsed = parse_lines(read_text(path, what="log"), parse)
    parsed.check(str(path), format_name, example)
    return samples_to_log(parsed.samples, source=str(path), notes=parsed.skipped_note())
