"""A live session: every sample received, written to its CSV as it arrives, and their moments.

A :class:`Session` lives in one folder, the only place the live app writes. Each
*segment* (the session's start, then each reset) has its own CSV — ``session.csv``, then
``session-2.csv``, ... never overwritten — in the layout ``rumbo record`` writes
(:class:`rumbo.io.capture.SampleWriter`: ``t, mx, my, mz[, ax, ay, az], ...``, one flushed
row per sample), so ``rumbo fit`` reads it and an unplugged board loses nothing complete.

Beside the file the session keeps the samples in memory (for the page and the
assessment) and the moments of every one of them (:class:`~rumbo.fit.accumulate.MomentAccumulator`),
from which the live fit is made. Sources call :meth:`Session.add` from their own thread;
everything is guarded by one lock.
"""

from __future__ import annotations

import dataclasses
import os
import threading
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..assess.diagnostics import RepeatCount
from ..errors import OutputError
from ..fit.accumulate import MomentAccumulator
from ..fit.moments import DesignMoments
from ..io import SensorLog
from ..io.capture import SampleWriter
from ..io.lines import Sample
from ..pipeline.load import EveryRow

__all__ = ["Session", "Snapshot", "TimedSample", "KEEP_ROWS", "REFRAME_SPREAD"]

#: Rows of the copy the live assessment reads: every k-th sample, k doubling to stay below this.
KEEP_ROWS = 2000
#: When the samples' spread has grown this many times beyond the spread the moments were
#: framed on (a board that lay still, then turned), the moments are rebuilt from the samples.
REFRAME_SPREAD = 8.0
#: Samples gathered before the moments are framed on them.
_FRAME_SAMPLES = 50
#: Samples between two looks at whether the moments need re-framing.
_SPREAD_EVERY = 250

#: One sample and its time in seconds.
TimedSample = tuple[float, Sample]


class _Columns:
    """A growing (N, width) float64 array (amortised doubling)."""

    def __init__(self, width: int) -> None:
        self.data = np.empty((1024, width))
        self.size = 0

    def extend(self, rows: np.ndarray) -> None:
        need = self.size + len(rows)
        if need > len(self.data):
            grown = np.empty((max(need, 2 * len(self.data)), self.data.shape[1]))
            grown[: self.size] = self.data[: self.size]
            self.data = grown
        self.data[self.size : need] = rows
        self.size = need

    @property
    def values(self) -> np.ndarray:
        return self.data[: self.size]


@dataclasses.dataclass(frozen=True, eq=False)
class Snapshot:
    """What the live fit reads, taken under the session's lock.

    Attributes
    ----------
    log : SensorLog
        Every ``stride``-th sample of the segment (all of them below :data:`KEEP_ROWS`).
    moments : DesignMoments or None
        The moments of every sample (None before the first ones are framed).
    count : int
        Samples in the segment.
    stride : int
        The thinning of ``log``.
    segment : int
        Which segment (1, 2, ... after resets).
    every_row : EveryRow or None
        With ``stride`` above 1, what ``rumbo fit`` on the CSV sees and the thinned copy does
        not: every raw magnetometer sample (for the coverage) and the share repeating the
        previous one.
    """

    log: SensorLog
    moments: DesignMoments | None
    count: int
    stride: int
    segment: int
    every_row: EveryRow | None = None


def _segment_stem(folder: Path, segment: int) -> str:
    return "session" if segment == 1 else f"session-{segment}"


class Session:
    """The samples of a live calibration, their CSV and their moments (see the module notes).

    Parameters
    ----------
    folder : path-like
        Where the session writes; created if missing. A segment's CSV that exists
        already is skipped (the next free name is used), never overwritten.
    units : (str, str)
        The magnetometer's and the accelerometer's unit as the source gives them
        (``"counts"``: unknown), for reading the CSV back and for the page.
    source : str
        The source, in words (shown on the page and in the CSV's log ``source``).

    Examples
    --------
    >>> import tempfile
    >>> from rumbo.io.lines import Sample
    >>> session = Session(tempfile.mkdtemp())
    >>> session.add([(0.0, Sample((1.0, 2.0, 3.0))), (0.1, Sample((1.5, 2.0, 3.0)))])
    2
    >>> print(session.csv_path.read_text(), end="")
    t,mx,my,mz
    0,1,2,3
    0.1,1.5,2,3
    """

    def __init__(
        self,
        folder: str | os.PathLike[str],
        *,
        units: tuple[str, str] = ("counts", "counts"),
        source: str = "live",
        keep_rows: int = KEEP_ROWS,
    ) -> None:
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create the session folder {self.folder}: {exc.strerror}") from None
        self.units = units
        self.source = source
        self.keep_rows = int(keep_rows)
        self.lock = threading.RLock()
        self.segment = 0
        self.rejected = 0
        self._start_segment()

    def _start_segment(self) -> None:
        self.segment += 1
        while (self.folder / f"{_segment_stem(self.folder, self.segment)}.csv").exists():
            self.segment += 1
        self.stem = _segment_stem(self.folder, self.segment)
        self.csv_path = self.folder / f"{self.stem}.csv"
        self.writer = SampleWriter(self.csv_path)
        self._magnetometer = _Columns(3)
        self._accelerometer: _Columns | None = None
        self._time = _Columns(1)
        self._accumulator: MomentAccumulator | None = None
        self._repeats = RepeatCount()
        self._framed_spread = 0.0
        self.has_accelerometer: bool | None = None

    @property
    def count(self) -> int:
        """Samples in the current segment."""
        return self._magnetometer.size

    def add(self, samples: Sequence[TimedSample]) -> int:
        """Write and keep ``samples`` (time in seconds, sample); returns how many were kept.

        A sample whose layout differs from the segment's first (an accelerometer that
        comes and goes, other extra columns) is not this stream's sample: it is counted
        in ``rejected`` and dropped.
        """
        with self.lock:
            kept: list[TimedSample] = [(t, sample) for t, sample in samples if self.writer.write(t, sample)]
            self.rejected += len(samples) - len(kept)
            if not kept:
                return 0
            if self.has_accelerometer is None:
                self.has_accelerometer = kept[0][1].accelerometer is not None
                self._accelerometer = _Columns(3) if self.has_accelerometer else None
            magnetometer = np.array([sample.magnetometer for _, sample in kept], dtype=float)
            self._magnetometer.extend(magnetometer)
            self._time.extend(np.array([[t] for t, _ in kept], dtype=float))
            if self._accelerometer is not None:
                self._accelerometer.extend(np.array([sample.accelerometer for _, sample in kept], dtype=float))
            self._accumulate(magnetometer)
            self._repeats.add(magnetometer)
            return len(kept)

    def _accumulate(self, magnetometer: np.ndarray) -> None:
        """Add to the moments; frame them once enough samples are in, and again when the
        samples' spread has outgrown the frame (the accumulator keeps its first scale)."""
        if self._accumulator is None:
            if self.count < _FRAME_SAMPLES:
                return
            self._rebuild()
            return
        self._accumulator.add(magnetometer)
        if self.count // _SPREAD_EVERY != (self.count - len(magnetometer)) // _SPREAD_EVERY:
            if self._accumulator.moments.scale > REFRAME_SPREAD * self._framed_spread:
                self._rebuild()

    def _rebuild(self) -> None:
        self._accumulator = MomentAccumulator().add(self._magnetometer.values)
        self._framed_spread = self._accumulator.moments.scale

    def magnetometer(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """A copy of the raw magnetometer samples ``start:stop`` of the segment."""
        with self.lock:
            return self._magnetometer.values[start:stop].copy()

    def accelerometer(self, start: int = 0, stop: int | None = None) -> np.ndarray | None:
        """A copy of the accelerometer samples ``start:stop`` (None without an accelerometer)."""
        with self.lock:
            return None if self._accelerometer is None else self._accelerometer.values[start:stop].copy()

    def snapshot(self) -> Snapshot:
        """The thinned copy and the moments of every sample, as they are now."""
        with self.lock:
            count = self.count
            stride = 1
            while count > stride * self.keep_rows:
                stride *= 2
            rows = slice(0, count, stride)
            accelerometer = None if self._accelerometer is None else self._accelerometer.values[rows].copy()
            times = self._time.values[:, 0] - (self._time.values[0, 0] if count else 0.0)
            log = SensorLog(
                self._magnetometer.values[rows].copy(),
                accelerometer=accelerometer,
                time=times[rows],
                magnetometer_units=self.units[0],
                accelerometer_units=self.units[1] if accelerometer is not None else "counts",
                source=str(self.csv_path),
            )
            moments = None if self._accumulator is None else self._accumulator.moments
            return Snapshot(
                log=log,
                moments=moments,
                count=count,
                stride=stride,
                segment=self.segment,
                every_row=None
                if stride == 1
                else EveryRow(
                    repeated_share=self._repeats.share, magnetometer=self._magnetometer.values.copy(), time=times
                ),
            )

    def reset(self) -> Path:
        """Close this segment's CSV (it stays) and start a new segment; returns its CSV's path."""
        with self.lock:
            self.writer.close()
            self._start_segment()
            return self.csv_path

    def flush(self) -> None:
        """Everything written so far is on the disk (fsync), the file stays open."""
        with self.lock:
            if self.writer.stream is not None:
                self.writer.stream.flush()
                os.fsync(self.writer.stream.fileno())

    def close(self) -> None:
        """Close the CSV (flushed to the disk)."""
        with self.lock:
            self.writer.close()
