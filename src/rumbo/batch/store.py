"""The batch's Parquet output: rows appended safely while the batch runs, one file when it ends.

While a batch runs, finished rows are written every few seconds as part files in a hidden
folder beside the output (``.results.parquet.parts/``), each written under a temporary name
and renamed when complete, so an interruption (Ctrl-C, a killed process, a power cut)
loses at most the rows of the last few seconds and never leaves a half-written file. When
the batch ends — or is interrupted — :meth:`ResultStore.consolidate` writes the output and
the parts as one new Parquet file beside the output and renames it into place
(:func:`rumbo.io.atomic.open_atomic`), then removes the parts; parts left by a killed run are
taken in by the next one. Rows are kept once per (content hash, instance): the first written.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .._optional import require
from ..errors import InputError, OutputError
from ..io.atomic import open_atomic

__all__ = ["ResultStore", "Done", "table_of_rows", "LEADING_COLUMNS", "TRAILING_COLUMNS"]

#: The first columns of the table, in this order (the numbers follow).
LEADING_COLUMNS = (
    "path", "name", "content_hash", "format", "instance", "vehicle", "vehicle_source", "compass", "start_utc",
    "duration_s", "latitude_deg", "longitude_deg", "altitude_m", "n_samples", "error", "verdict", "method",
    "sensor", "hard_iron_offset_x", "hard_iron_offset_y", "hard_iron_offset_z",
    "soft_iron_matrix_xx", "soft_iron_matrix_xy", "soft_iron_matrix_xz",
    "soft_iron_matrix_yx", "soft_iron_matrix_yy", "soft_iron_matrix_yz",
    "soft_iron_matrix_zx", "soft_iron_matrix_zy", "soft_iron_matrix_zz",
    "field_strength", "units", "raw_units", "field_radius", "field_radius_std", "field_ratio",
    "wmm_field_ut", "wmm_inclination_deg", "wmm_declination_deg", "warnings", "findings", "notes", "metadata",
)  # fmt: skip
#: The last columns: the file, the run, and what ``--merge`` needs.
TRAILING_COLUMNS = (
    "size_bytes", "mtime_ns", "modified_utc", "settings", "rumbo_version", "processed_utc", "seconds", "worker",
    "moments", "samples", "samples_accelerometer",
)  # fmt: skip

_STRING = (
    "path", "name", "content_hash", "format", "vehicle", "vehicle_source", "compass", "error", "verdict", "method",
    "sensor", "units", "raw_units", "metadata", "settings", "rumbo_version", "worker",
)  # fmt: skip


def _types(pa: Any) -> dict[str, Any]:
    utc = pa.timestamp("us", tz="UTC")
    types = {name: pa.string() for name in _STRING}
    types.update(
        instance=pa.int64(), n_samples=pa.int64(), size_bytes=pa.int64(), mtime_ns=pa.int64(),
        start_utc=utc, modified_utc=utc, processed_utc=utc,
        warnings=pa.list_(pa.string()), findings=pa.list_(pa.string()), notes=pa.list_(pa.string()),
        moments=pa.list_(pa.float64()), samples=pa.list_(pa.float32()), samples_accelerometer=pa.list_(pa.float32()),
    )  # fmt: skip
    return types


def _ordered(names: Iterable[str]) -> list[str]:
    names = list(dict.fromkeys(names))
    present = set(names)
    lead = [name for name in LEADING_COLUMNS if name in present]
    trail = [name for name in TRAILING_COLUMNS if name in present]
    middle = [name for name in names if name not in set(lead) | set(trail)]
    return lead + middle + trail


def table_of_rows(rows: Sequence[Mapping[str, Any]]) -> Any:
    """A pyarrow table of row dictionaries (columns: the union of their keys, in the table's order)."""
    pa = require("pyarrow", "batch", "rumbo batch's Parquet output")
    types = _types(pa)
    names = _ordered(name for row in rows for name in row)
    arrays = []
    for name in names:
        values = [row.get(name) for row in rows]
        arrays.append(pa.array(values, type=types.get(name)))
    return pa.table(arrays, names=names) if names else pa.table({})


class Done:
    """What an output already holds: content hashes, and ``(path, size, mtime)`` of unchanged files."""

    def __init__(self, hashes: set[str], quick: set[tuple[str, int, int]], settings: set[str]) -> None:
        self.hashes = hashes
        self.quick = quick
        self.settings = settings


class ResultStore:
    """The output Parquet file of a batch and its pending parts.

    Examples
    --------
    >>> import tempfile
    >>> store = ResultStore(Path(tempfile.mkdtemp()) / "fleet.parquet")
    >>> store.append([{"path": "a.csv", "content_hash": "ab", "instance": None, "error": "damaged"}])
    >>> store.append([{"path": "a.csv", "content_hash": "ab", "instance": None, "error": "damaged"}])  # again
    >>> store.consolidate().num_rows, store.parts()
    (1, [])
    """

    def __init__(self, output: str | os.PathLike[str]) -> None:
        self.output = Path(output)
        self.parts_folder = self.output.parent / f".{self.output.name}.parts"
        folder = self.output.parent if str(self.output.parent) else Path(".")
        if not folder.is_dir():
            raise OutputError(f"cannot write {self.output}: folder {folder} does not exist; create it first")
        if self.output.is_dir():
            raise OutputError(f"cannot write {self.output}: it is a folder; give a file name like fleet.parquet")
        self._count = 0

    def parts(self) -> list[Path]:
        """Part files written and not yet consolidated, in the order written."""
        if not self.parts_folder.is_dir():
            return []
        return sorted(p for p in self.parts_folder.iterdir() if p.suffix == ".parquet" and not p.name.startswith("."))

    def _read(self, path: Path, columns: Sequence[str] | None = None) -> Any:
        pq = require("pyarrow.parquet", "batch", "rumbo batch's Parquet output")
        try:
            if columns is not None:
                present = set(pq.read_schema(path).names)
                columns = [name for name in columns if name in present]
            return pq.read_table(path, columns=columns)
        except OSError as exc:
            raise InputError(f"{path} is not a readable Parquet file ({exc}); give another output") from None

    def tables(self, columns: Sequence[str] | None = None) -> list[Any]:
        """The output's table (if any) and every pending part's."""
        sources = ([self.output] if self.output.exists() else []) + self.parts()
        return [self._read(source, columns) for source in sources]

    def done(self, *, retry_errors: bool = False) -> Done:
        """What is already in the output and its parts; ``retry_errors``: rows with an error do not count."""
        hashes: set[str] = set()
        quick: set[tuple[str, int, int]] = set()
        settings: set[str] = set()
        for table in self.tables(["path", "content_hash", "size_bytes", "mtime_ns", "error", "settings"]):
            for row in table.to_pylist():
                if row.get("settings"):
                    settings.add(row["settings"])
                if retry_errors and row.get("error"):
                    continue
                if row.get("content_hash"):
                    hashes.add(row["content_hash"])
                if row.get("path") and row.get("size_bytes") is not None and row.get("mtime_ns") is not None:
                    quick.add((os.path.abspath(row["path"]), int(row["size_bytes"]), int(row["mtime_ns"])))
        return Done(hashes, quick, settings)

    def append(self, rows: Sequence[Mapping[str, Any]]) -> None:
        """Write ``rows`` as a new part file, atomically."""
        if not rows:
            return
        pq = require("pyarrow.parquet", "batch", "rumbo batch's Parquet output")
        self.parts_folder.mkdir(exist_ok=True)
        self._count += 1
        target = self.parts_folder / f"part-{time.time_ns():020d}-{os.getpid()}-{self._count:06d}.parquet"
        with open_atomic(target, "wb") as stream:
            pq.write_table(table_of_rows(rows), stream)

    def consolidate(self, *, replace_errors: bool = False) -> Any:
        """Write the output and the parts as one file (rows once per log instance); returns the table.

        ``replace_errors``: a log's newer row replaces its older error row (a ``--retry-errors`` run).
        """
        pa = require("pyarrow", "batch", "rumbo batch's Parquet output")
        pq = require("pyarrow.parquet", "batch", "rumbo batch's Parquet output")
        parts = self.parts()
        tables = self.tables()
        if not tables:
            return table_of_rows([])
        if not parts:
            return tables[0]
        table = pa.concat_tables(tables, promote_options="permissive")
        table = table.select(_ordered(table.column_names))
        table = table.take(_first_rows(table, replace_errors))
        with open_atomic(self.output, "wb") as stream:
            pq.write_table(table, stream)
        for part in parts:
            part.unlink(missing_ok=True)
        try:
            self.parts_folder.rmdir()
        except OSError:
            pass
        return table


def _first_rows(table: Any, replace_errors: bool) -> list[int]:
    """Row indices to keep: the first row of each (content hash, instance) — the last one when
    ``replace_errors`` and the first is an error — in path order."""
    hashes = table.column("content_hash").to_pylist() if "content_hash" in table.column_names else [None] * len(table)
    instances = table.column("instance").to_pylist() if "instance" in table.column_names else [None] * len(table)
    paths = table.column("path").to_pylist()
    errors = table.column("error").to_pylist() if "error" in table.column_names else [None] * len(table)
    chosen: dict[Any, int] = {}
    for index, (digest, instance, path) in enumerate(zip(hashes, instances, paths)):
        key = (digest, instance) if digest else ("path", path, instance)
        if key not in chosen:
            chosen[key] = index
        elif replace_errors and errors[chosen[key]]:
            chosen[key] = index
    if replace_errors:  # a log retried whose instances changed: its old error row (instance None) goes
        redone = {hashes[i] for i in chosen.values() if hashes[i] and instances[i] is not None}
        chosen = {k: i for k, i in chosen.items() if not (errors[i] and instances[i] is None and hashes[i] in redone)}
    return sorted(chosen.values(), key=lambda i: (paths[i] or "", instances[i] if instances[i] is not None else -1))
