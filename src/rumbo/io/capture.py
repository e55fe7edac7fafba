"""Live capture from a board's serial port (``pip install 'rumbo[serial]'``).

:func:`capture` reads a line format (``mongoose``, ``uquad``, ``motioncal`` or ``csv``) from a serial
port and writes each complete, well-formed line as a CSV row ``t, mx, my, mz[, ax, ay,
az][, gx, gy, gz], ...`` (``t`` in seconds on the host clock, the gyroscope in rad/s), flushed as it goes, so an unplugged
board or a killed process loses nothing already received. Garbage bytes, partial lines
and lines that do not parse are counted, not written. It ends on Ctrl-C, after
``max_samples`` or ``duration_s``, or when the port disconnects. A stream with no valid
line in its first ``give_up_lines`` lines (or ``give_up_s`` seconds) is an error and
leaves no output file behind.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO

import numpy as np

from .._optional import require
from ..errors import FileFormatError, InputError, OutputError
from .formats.mongoose import parse_mongoose_line
from .formats.motioncal import MOTIONCAL_UNITS, parse_motioncal_line
from .formats.uquad import parse_uquad_line
from .lines import LineParser, Sample, parse_csv_line

__all__ = ["LINE_FORMATS", "LINE_UNITS", "CaptureStatus", "SampleWriter", "capture"]

#: Line formats a board can stream.
LINE_FORMATS: dict[str, LineParser] = {
    "mongoose": parse_mongoose_line,
    "uquad": parse_uquad_line,
    "motioncal": parse_motioncal_line,
    "csv": parse_csv_line,
}
#: (magnetometer, accelerometer) units of the line formats whose numbers have one; the
#: others give counts (declare their unit with ``--units`` when fitting).
LINE_UNITS: dict[str, tuple[str, str]] = {"motioncal": MOTIONCAL_UNITS}


@dataclasses.dataclass
class CaptureStatus:
    """What a capture has done so far (passed to the progress callback, and returned)."""

    samples: int = 0
    parse_errors: int = 0
    lines: int = 0
    elapsed_s: float = 0.0
    coverage: float = 0.0
    ended_by: str = ""

    @property
    def rate_hz(self) -> float:
        """Samples per second so far."""
        return self.samples / self.elapsed_s if self.elapsed_s > 0 else 0.0

    def line(self) -> str:
        """The one-line progress report."""
        return (
            f"samples {self.samples}  rate {self.rate_hz:.1f} Hz  parse errors {self.parse_errors}  "
            f"rough coverage {self.coverage:.0%}"
        )


class SampleWriter:
    """A new CSV of samples ``t, mx, my, mz[, ax, ay, az][, gx, gy, gz], extra...``: created
    (an existing file only replaced when ``replace``) on the first sample, whose layout fixes
    the header; one row per sample, flushed as it is written. ``rumbo fit`` reads it."""

    def __init__(self, path: str | os.PathLike[str], replace: bool = False) -> None:
        self.path = Path(path)
        self.replace = replace
        self.stream: IO[str] | None = None
        self.columns: tuple[bool, bool, tuple[str, ...]] | None = None

    def write(self, t: float, sample: Sample) -> bool:
        """Write one sample at time ``t`` (s); False (nothing written) for a sample of another layout."""
        names = tuple(name for name, _ in sample.extra)
        shape = (sample.accelerometer is not None, sample.gyroscope is not None, names)
        if self.stream is None:
            try:
                self.stream = open(self.path, "w" if self.replace else "x", encoding="utf-8", newline="")
            except FileExistsError:
                raise OutputError(
                    f"{self.path} already exists; choose a new file name (or give --force to replace it)"
                ) from None
            except OSError as exc:
                raise OutputError(f"cannot create {self.path}: {exc.strerror}") from None
            header = ["t", "mx", "my", "mz"] + (["ax", "ay", "az"] if shape[0] else [])
            header += (["gx", "gy", "gz"] if shape[1] else []) + list(names)
            self.stream.write(",".join(header) + "\n")
            self.columns = shape
        elif shape != self.columns:
            return False  # a line of another layout (e.g. 3 numbers after 6): not this stream's sample
        values = [t, *sample.magnetometer, *(sample.accelerometer or ()), *(sample.gyroscope or ())]
        values += [value for _, value in sample.extra]
        self.stream.write(",".join(f"{value:.10g}" for value in values) + "\n")
        self.stream.flush()
        return True

    def close(self) -> None:
        """Flush to the disk and close (a writer that wrote nothing created no file)."""
        if self.stream is not None:
            self.stream.flush()
            os.fsync(self.stream.fileno())
            self.stream.close()
            self.stream = None


def _coverage(magnetometer: list[tuple[float, float, float]], measure: Callable[[np.ndarray], float] | None) -> float:
    """``measure`` of the directions around a rough hard-iron estimate (0 without one)."""
    if measure is None or len(magnetometer) < 2:
        return 0.0
    samples = np.array(magnetometer)
    centre = (samples.max(axis=0) + samples.min(axis=0)) / 2.0  # a rough hard-iron estimate
    directions = samples - centre
    directions = directions[np.linalg.norm(directions, axis=1) > 0]
    return measure(directions) if len(directions) else 0.0


def _check_output(path: Path, replace: bool) -> None:
    if path.exists() and not replace:
        raise OutputError(f"{path} already exists; choose a new file name (or give --force to replace it)")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"cannot write {path}: folder {folder} does not exist; create it first")


def capture(
    port: str,
    output: str | os.PathLike[str],
    *,
    line_format: str = "mongoose",
    baud: int = 115200,
    max_samples: int | None = None,
    duration_s: float | None = None,
    give_up_lines: int = 200,
    give_up_s: float = 10.0,
    progress: Callable[[CaptureStatus], None] | None = None,
    progress_every_s: float = 0.5,
    coverage: Callable[[np.ndarray], float] | None = None,
    replace: bool = False,
) -> CaptureStatus:
    """Record a board's serial stream to ``output`` (see the module notes); an existing
    ``output`` is refused unless ``replace``.

    ``coverage(directions)``, e.g. :func:`rumbo.assess.coverage.coverage_fraction`, measures
    how much of the sphere the samples cover so far, for ``status.coverage``.
    """
    serial = require("serial", "serial", "live capture (rumbo record)")
    if line_format not in LINE_FORMATS:
        raise InputError(f"unknown line format {line_format!r}; use one of {', '.join(LINE_FORMATS)}")
    if baud <= 0:
        raise InputError(f"baud rate must be positive; got {baud}")
    parse = LINE_FORMATS[line_format]
    path = Path(output)
    _check_output(path, replace)
    try:
        connection = serial.Serial(port, baud, timeout=0.1)
    except (serial.SerialException, OSError, ValueError) as exc:
        raise InputError(
            f"cannot open serial port {port}: {exc}; check the port name and that nothing else uses it"
        ) from None
    rows = SampleWriter(path, replace)
    received: list[tuple[float, float, float]] = []
    status = CaptureStatus()
    start = last_report = time.monotonic()
    pending = b""
    reported = False  # the first report comes with the first sample, then every progress_every_s
    try:
        while True:
            try:
                chunk = connection.read(max(1, connection.in_waiting))
            except (serial.SerialException, OSError):
                status.ended_by = "disconnected"
                break
            now = time.monotonic()
            status.elapsed_s = now - start
            *complete, pending = (pending + chunk).split(b"\n")
            for raw_line in complete:
                if not raw_line.strip():
                    continue
                status.lines += 1
                try:
                    sample = parse(raw_line.decode("ascii").strip())
                except (UnicodeDecodeError, ValueError):
                    status.parse_errors += 1
                    continue
                if rows.write(now - start, sample):
                    status.samples += 1
                    received.append(sample.magnetometer)
                else:
                    status.parse_errors += 1
                if max_samples is not None and status.samples >= max_samples:
                    break
            if len(pending) > 4096:  # no newline in a long run of bytes: noise, not a line
                status.parse_errors += 1
                pending = b""
            if status.samples == 0 and (status.lines >= give_up_lines or status.elapsed_s >= give_up_s):
                raise FileFormatError(
                    f"no {line_format} line in what {port} sent ({status.lines} lines in {status.elapsed_s:.1f} s); "
                    "check --format and --baud"
                )
            if max_samples is not None and status.samples >= max_samples:
                status.ended_by = "samples"
                break
            if duration_s is not None and status.elapsed_s >= duration_s:
                status.ended_by = "duration"
                break
            due = now - last_report >= progress_every_s or (status.samples and not reported)
            if progress is not None and due:
                reported = True
                status.coverage = _coverage(received, coverage)
                progress(status)
                last_report = now
    except KeyboardInterrupt:
        status.ended_by = "interrupted"
    finally:
        connection.close()
        rows.close()
    if status.samples == 0:
        raise FileFormatError(
            f"{port} {status.ended_by or 'ended'} before sending any {line_format} sample; nothing was written"
        )
    status.coverage = _coverage(received, coverage)
    return status
