"""CSV logs of any length in bounded memory: chunks, a running summary, and a thinned copy.

:func:`stream_csv` reads one or more CSV/TSV logs chunk by chunk (pyarrow's CSV reader
when ``pip install 'rumbo[stream]'`` is there, numpy's ``loadtxt`` otherwise), adds each
chunk's magnetometer samples to a summary per file (any :class:`Summary`: the pipeline
passes :class:`~rumbo.fit.accumulate.MomentAccumulator`, so io knows nothing of fits),
merges the files' summaries,
and keeps every ``stride``-th row (time order kept, ``stride`` doubling whenever the copy
would pass ``keep_rows``) for the checks that need samples: the quality and trust
assessment and the geometric refinement.

Memory is bounded by one chunk (``block_bytes`` of text and its float64 columns) plus the
thinned copy (``keep_rows`` rows of at most 7 columns), whatever the logs' length.

Columns are found exactly as :func:`~rumbo.io.formats.delimited.read_delimited` finds
them, and any file the fast path cannot take as it is (comment lines, whitespace-separated
columns, text or NaN in a number column, ragged rows) is read by ``read_delimited``
itself, so every error message is that reader's.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import importlib.util
import io
import os
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Protocol

import numpy as np

from ..errors import FileFormatError, InputError
from .columns import resolve_columns
from .formats.delimited import NUMBER, read_delimited, sniff_delimiter, split_fields
from .log import SensorLog
from .units import accelerometer_units_at_rest, with_units

__all__ = ["Summary", "StreamedLog", "stream_csv", "BACKEND", "KEEP_ROWS"]

#: Whether pyarrow reads the chunks (installed: ``pip install 'rumbo[stream]'``); it is
#: imported only when a log is streamed.
_use_pyarrow = importlib.util.find_spec("pyarrow") is not None
#: The chunk reader in use: ``"pyarrow"`` or ``"numpy"``.
BACKEND = "pyarrow" if _use_pyarrow else "numpy"
#: Most rows of the thinned copy kept for the assessment.
KEEP_ROWS = 200_000
#: Text per chunk.
BLOCK_BYTES = 1 << 20
_ROLE_ORDER = ("mx", "my", "mz", "ax", "ay", "az", "t")


class Summary(Protocol):
    """What :func:`stream_csv` feeds the magnetometer samples to: chunks are added, and the
    summaries of two files merge into one."""

    def add(self, samples: np.ndarray) -> Summary: ...

    def merge(self, other: Summary) -> Summary: ...


class _NotStreamable(Exception):
    """The fast path cannot read this file as it is; read_delimited will."""


@dataclasses.dataclass(frozen=True, eq=False)
class StreamedLog:
    """What :func:`stream_csv` keeps of the logs.

    Attributes
    ----------
    summary : Summary
        The summary of every row's magnetometer sample, all files merged.
    thinned : SensorLog
        Every ``stride``-th row of the logs, joined in order.
    stride : int
        Rows between two kept ones (1: every row was kept).
    rows : int
        Rows read.
    backend : str
        The chunk reader that read them (``"pyarrow"``, ``"numpy"``; ``"read_delimited"``
        when a file needed the whole-file reader).
    """

    summary: Summary
    thinned: SensorLog
    stride: int
    rows: int
    backend: str


class _Thinned:
    """Every stride-th row, the stride doubling to keep at most ``limit`` rows."""

    def __init__(self, limit: int) -> None:
        self.limit, self.stride, self.seen = limit, 1, 0
        self.parts: list[np.ndarray] = []
        self.kept = 0

    def select(self, table: np.ndarray) -> np.ndarray:
        """The rows of the next chunk to keep (every stride-th row of the whole stream)."""
        first = (-self.seen) % self.stride  # the next multiple of the stride
        self.seen += table.shape[0]
        return table[first :: self.stride]

    def append(self, rows: np.ndarray) -> None:
        self.parts.append(rows)
        self.kept += rows.shape[0]
        while self.kept > self.limit:
            merged = np.concatenate(self.parts)
            self.parts = [merged[::2].copy()]
            self.kept = self.parts[0].shape[0]
            self.stride *= 2

    def table(self, width: int) -> np.ndarray:
        return np.concatenate(self.parts) if self.parts else np.empty((0, width))


def _header(path: str) -> tuple[str, list[str] | None, int]:
    """Delimiter, header (None without one) and width of the first line."""
    try:
        with open(path, "rb") as stream:
            line = stream.readline(1 << 20)
    except OSError:
        raise _NotStreamable from None
    try:
        text = line.decode("utf-8")
    except UnicodeDecodeError:
        raise _NotStreamable from None
    if not text.strip() or text.lstrip().startswith("#") or "\x00" in text:
        raise _NotStreamable
    delimiter = sniff_delimiter(text)
    if delimiter is None:  # whitespace-separated: read_delimited splits runs of blanks
        raise _NotStreamable
    first = split_fields(text.rstrip("\r\n"), delimiter)
    header = None if all(NUMBER.match(field) for field in first) else first
    return delimiter, header, len(first)


def _pyarrow_chunks(
    path: str, delimiter: str, header: bool, width: int, used: list[int], block: int
) -> Iterator[tuple[np.ndarray, int]]:
    import pyarrow as _pa
    import pyarrow.csv as _pacsv

    names = [f"c{i}" for i in range(width)]
    wanted = [names[i] for i in used]
    source = _pa.OSFile(path)
    reader = _pacsv.open_csv(
        source,
        read_options=_pacsv.ReadOptions(column_names=names, skip_rows=1 if header else 0, block_size=block),
        parse_options=_pacsv.ParseOptions(delimiter=delimiter),
        convert_options=_pacsv.ConvertOptions(
            include_columns=wanted, column_types={name: _pa.float64() for name in wanted}, strings_can_be_null=False
        ),
    )

    def next_table() -> tuple[np.ndarray, int] | None:
        try:
            batch = reader.read_next_batch()
        except StopIteration:
            return None
        columns = [batch.column(name) for name in wanted]
        if any(column.null_count for column in columns):
            raise _NotStreamable
        table = np.empty((batch.num_rows, len(columns)))
        for k, column in enumerate(columns):
            table[:, k] = column.to_numpy(zero_copy_only=False)
        return table, source.tell()  # bytes read so far (up to one block ahead of this chunk)

    # Parse the next chunk (pyarrow releases the GIL) while the caller works on this one:
    # at most two chunks are alive at a time.
    with source, concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="rumbo-csv") as pool:
        pending = pool.submit(next_table)
        while True:
            chunk = pending.result()
            if chunk is None:
                return
            pending = pool.submit(next_table)
            if chunk[0].shape[0]:
                yield chunk


def _numpy_chunks(
    path: str, delimiter: str, header: bool, width: int, used: list[int], block: int
) -> Iterator[tuple[np.ndarray, int]]:
    rows = max(1, block // (12 * width))
    with open(path, "rb") as binary, io.TextIOWrapper(binary, encoding="utf-8") as stream:
        if header:
            stream.readline()
        while True:
            with warnings.catch_warnings():  # an empty file: read_delimited says so
                warnings.simplefilter("ignore", UserWarning)
                table = np.loadtxt(stream, delimiter=delimiter, usecols=used, max_rows=rows, ndmin=2, comments=None)
            if table.shape[0] == 0:
                return
            yield table, binary.tell()
            if table.shape[0] < rows:
                return


def _file_chunks(
    path: str, columns: Mapping[str, str] | None, block: int, progress: Callable[[int, int], None] | None
) -> tuple[dict[str, int], Iterator[np.ndarray], str]:
    """The column roles (as positions in each chunk's table) and the chunk iterator."""
    delimiter, header, width = _header(path)
    roles, units = resolve_columns(header, width, columns, path)
    if units:  # the whole-file reader converts them
        raise _NotStreamable
    used = sorted(set(roles.values()))
    position = {role: used.index(index) for role, index in roles.items()}
    make = _pyarrow_chunks if _use_pyarrow else _numpy_chunks
    size = os.path.getsize(path)

    def chunks() -> Iterator[np.ndarray]:
        for table, done in make(path, delimiter, header is not None, width, used, block):
            # A NaN or infinity anywhere makes the sum non-finite: one pass, no boolean table. A finite
            # chunk whose sum overflows is read whole too (read_delimited takes it or names the bad line).
            if not np.isfinite(table.sum()):
                raise _NotStreamable
            if progress is not None:
                progress(min(done, size), size)
            yield table

    return position, chunks(), "pyarrow" if _use_pyarrow else "numpy"


def _take(table: np.ndarray, position: Mapping[str, int], names: Sequence[str]) -> np.ndarray:
    return np.ascontiguousarray(table[:, [position[name] for name in names]])


def _as_log(
    table: np.ndarray, position: Mapping[str, int], source: str, units: str | None, acc_units: str | None
) -> SensorLog:
    log = SensorLog(
        magnetometer=_take(table, position, ("mx", "my", "mz")),
        accelerometer=_take(table, position, ("ax", "ay", "az")) if "ax" in position else None,
        time=table[:, position["t"]].copy() if "t" in position else None,
        source=source,
    )
    return with_units(log, units, acc_units)


def _read_file(
    path: str, columns, units, acc_units, keep: _Thinned, block: int, progress, summary: Callable[[], Summary]
) -> tuple[Summary, SensorLog, str]:
    """The magnetometer summary of one file, its kept rows added to ``keep``; also its first
    kept rows as a log (for its units) and the reader that read it."""
    snapshot = (list(keep.parts), keep.kept, keep.seen, keep.stride)
    try:
        accumulator = summary()
        position, chunks, backend = _file_chunks(path, columns, block, progress)
        sample = None
        for table in chunks:
            magnetometer = SensorLog(_take(table, position, ("mx", "my", "mz")), source=path)
            accumulator.add(with_units(magnetometer, units).magnetometer)
            if acc_units is None and "ax" in position:  # one unit for every chunk: the first one's at rest
                acc_units = accelerometer_units_at_rest(_take(table, position, ("ax", "ay", "az")))[0]
            log = _as_log(keep.select(table), position, path, units, acc_units)
            keep.append(_ordered(log))
            sample = sample or log
        if sample is None:
            raise _NotStreamable  # no data rows: read_delimited says so
        return accumulator, sample, backend
    except (_NotStreamable, ValueError, FileFormatError):  # pyarrow's ArrowInvalid is a ValueError
        # read_delimited reads the whole file and raises its own message, in its own order,
        # for what it refuses.
        keep.parts, keep.kept, keep.seen, keep.stride = snapshot
        log = with_units(read_delimited(path, columns), units, acc_units)
        accumulator = summary().add(log.magnetometer)
        keep.append(_ordered(log.rows(keep.select(np.arange(len(log))))))
        return accumulator, log, "read_delimited"


def _ordered(log: SensorLog) -> np.ndarray:
    """The log's columns in _ROLE_ORDER (missing ones NaN)."""
    table = np.full((len(log), len(_ROLE_ORDER)), np.nan)
    table[:, 0:3] = log.magnetometer
    if log.accelerometer is not None:
        table[:, 3:6] = log.accelerometer
    if log.time is not None:
        table[:, 6] = log.time
    return table


def _size(path: str) -> int:
    try:
        return os.path.getsize(path)
    except OSError:  # the reader reports it
        return 0


def stream_csv(
    paths: Sequence[str],
    columns: Mapping[str, str] | None = None,
    *,
    summary: Callable[[], Summary],
    units: str | None = None,
    accelerometer_units: str | None = None,
    keep_rows: int | None = None,
    block_bytes: int = BLOCK_BYTES,
    progress: Callable[[str, int, int], None] | None = None,
) -> StreamedLog:
    """Stream CSV logs: the merged ``summary()`` of every magnetometer sample and a thinned
    joined copy.

    ``keep_rows`` defaults to :data:`KEEP_ROWS`; ``progress(path, done, total)`` is
    called after each chunk and file, with the bytes of all the logs read so far and in all. The logs are joined as
    :func:`rumbo.io.join_logs` joins them (time only for a single log).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> from rumbo.io import write_delimited
    >>> from rumbo.fit.accumulate import MomentAccumulator
    >>> x = simulate_recording(Magnetometer(hard_iron=[30.0, 0.0, 0.0], noise=0.5), n=5000, seed=2).magnetometer
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> write_delimited(path, {"mx": x[:, 0], "my": x[:, 1], "mz": x[:, 2]})
    >>> streamed = stream_csv([str(path)], summary=MomentAccumulator, keep_rows=1000, block_bytes=20_000)
    >>> streamed.rows, streamed.stride, len(streamed.thinned)
    (5000, 8, 625)
    """
    keep = _Thinned(KEEP_ROWS if keep_rows is None else keep_rows)
    total: Summary | None = None
    samples: list[SensorLog] = []
    backends: list[str] = []
    sizes = [_size(path) for path in paths]
    for index, path in enumerate(paths):
        before, total_bytes = sum(sizes[:index]), sum(sizes)
        report = (
            None
            if progress is None
            else (
                lambda done, _size, path=path, before=before, total=total_bytes: progress(
                    str(path), before + done, total
                )
            )
        )
        accumulator, sample, backend = _read_file(
            str(path), columns, units, accelerometer_units, keep, block_bytes, report, summary
        )
        if progress is not None:
            progress(str(path), before + sizes[index], total_bytes)
        total = accumulator if total is None else total.merge(accumulator)
        samples.append(sample)
        backends.append(backend)
    if len(samples) > 1:
        found = sorted({log.magnetometer_units for log in samples})
        if len(found) > 1:
            raise InputError(f"the logs hold the magnetometer in different units ({', '.join(found)}); give --units")
    table = keep.table(len(_ROLE_ORDER))
    with_accelerometer = all(log.accelerometer is not None for log in samples)
    with_time = len(samples) == 1 and samples[0].time is not None
    thinned = SensorLog(
        magnetometer=np.ascontiguousarray(table[:, 0:3]),
        accelerometer=np.ascontiguousarray(table[:, 3:6]) if with_accelerometer else None,
        time=table[:, 6].copy() if with_time else None,
        magnetometer_units=samples[0].magnetometer_units,
        magnetometer_sensitivity=samples[0].magnetometer_sensitivity,
        accelerometer_units=samples[0].accelerometer_units,
        source=", ".join(str(path) for path in paths),
    )
    backend = "read_delimited" if "read_delimited" in backends else backends[0]
    return StreamedLog(
        summary=total if total is not None else summary(),
        thinned=thinned,
        stride=keep.stride,
        rows=keep.seen,
        backend=backend,
    )
