"""Which logs a batch reads: files, folders and globs expanded; each log's content hash; its vehicle from the path.

A folder is searched recursively for files of the log extensions rumbo reads
(:data:`LOG_SUFFIXES`); a folder holding a rosbag2 bag (a ``metadata.yaml`` beside its
storage files) is one log. Files named on the command line are taken whatever their
extension; hidden files and folders (``.name``) are left out of a search. A pattern such as
``'fleet/**/*.ulg'`` (quoted, so the shell does not expand it) is expanded here, which also
takes more names than a command line can hold.

The content hash (:func:`content_hash`) is BLAKE2b over the file's bytes (a bag folder: over
each file's relative name and bytes, in name order), so a log renamed, moved or copied keeps
its hash, and a re-run recognises what it has already done.
"""

from __future__ import annotations

import dataclasses
import glob
import hashlib
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

from ..errors import InputError
from ..io import EXTENSIONS

__all__ = [
    "LogFile",
    "find_logs",
    "content_hash",
    "vehicle_of_path",
    "check_vehicle_rule",
    "LOG_SUFFIXES",
    "VEHICLE_RULES",
]

#: File extensions a folder search takes as logs (those of :data:`rumbo.io.EXTENSIONS` and
#: DataFlash text ``.log``).
LOG_SUFFIXES = frozenset(EXTENSIONS) | {".log"}

#: ``--vehicle-from`` values that are not a regular expression.
VEHICLE_RULES = ("log", "folder")

_GLOB = re.compile(r"[*?\[]")
_CHUNK = 1 << 20


@dataclasses.dataclass(frozen=True)
class LogFile:
    """One log to process, as the client sees it (workers get this, never the data).

    Attributes
    ----------
    path : str
        The file (or bag folder), as found.
    size : int
        Bytes (a bag folder: of its files).
    mtime_ns : int
        Modification time (a bag folder: its newest file's); with ``path`` and ``size`` it
        lets a re-run skip a log without reading it.
    vehicle : str or None
        The vehicle the path names (``--vehicle-from folder`` or a pattern), used where
        the log itself records none.
    """

    path: str
    size: int
    mtime_ns: int
    vehicle: str | None = None

    @property
    def quick_key(self) -> tuple[str, int, int]:
        """``(absolute path, size, mtime_ns)``: unchanged when the file is."""
        return (os.path.abspath(self.path), self.size, self.mtime_ns)


def _is_bag(folder: Path) -> bool:
    return (folder / "metadata.yaml").is_file()


def _bag_files(folder: Path) -> list[Path]:
    return sorted((p for p in folder.rglob("*") if p.is_file()), key=lambda p: p.relative_to(folder).as_posix())


def _stat(path: Path) -> tuple[int, int]:
    if path.is_dir():
        stats = [p.stat() for p in _bag_files(path)]
        return sum(s.st_size for s in stats), max((s.st_mtime_ns for s in stats), default=0)
    stat = path.stat()
    return stat.st_size, stat.st_mtime_ns


def _search(folder: Path) -> Iterable[Path]:
    """Logs below ``folder``, in name order."""
    for entry in sorted(folder.iterdir(), key=lambda p: p.name):
        if entry.name.startswith("."):
            continue
        if entry.is_dir():
            if _is_bag(entry):
                yield entry
            else:
                yield from _search(entry)
        elif entry.is_file() and entry.suffix.lower() in LOG_SUFFIXES:
            yield entry


def _expand(argument: str) -> list[Path]:
    path = Path(argument)
    if path.is_dir():
        return [path] if _is_bag(path) else list(_search(path))
    if path.exists():
        return [path]
    if _GLOB.search(argument):
        found = []
        for name in sorted(glob.glob(argument, recursive=True)):
            match = Path(name)
            found.extend(
                [match] if match.is_file() or _is_bag(match) else list(_search(match)) if match.is_dir() else []
            )
        if not found:
            raise InputError(f"no logs match {argument}; check the pattern")
        return found
    raise InputError(f"log {argument} does not exist; check the path")


def vehicle_of_path(path: str, rule: str) -> str | None:
    """The vehicle ``rule`` reads from ``path``: ``"log"`` none (the log's own records only),
    ``"folder"`` the parent folder's name, else a regular expression searched in the path
    (its group ``vehicle``, else its first group, else the whole match).

    Examples
    --------
    >>> vehicle_of_path("fleet/uav-07/2024-05-01.csv", "folder")
    'uav-07'
    >>> vehicle_of_path("fleet/2024-05-01_uav-07_flight3.ulg", r"_(uav-\\d+)_")
    'uav-07'
    >>> vehicle_of_path("fleet/log.csv", r"uav-\\d+") is None
    True
    """
    if rule == "log":
        return None
    if rule == "folder":
        parent = Path(path).parent.name
        return parent or None
    match = re.search(rule, Path(path).as_posix())
    if match is None:
        return None
    if "vehicle" in match.re.groupindex:
        return match.group("vehicle")
    return match.group(1) if match.re.groups else match.group(0)


def check_vehicle_rule(rule: str) -> None:
    """Refuse a ``--vehicle-from`` that is neither a rule nor a valid regular expression."""
    if rule in VEHICLE_RULES:
        return
    try:
        re.compile(rule)
    except re.error as exc:
        raise InputError(
            f"--vehicle-from takes log, folder or a regular expression; {rule!r} is not a valid one ({exc})"
        ) from None


def find_logs(arguments: Sequence[str], *, vehicle_from: str = "log", exclude: Sequence[str] = ()) -> list[LogFile]:
    """The logs named by ``arguments`` (files, folders, glob patterns), each once, in the order found.

    ``exclude``: paths never taken as logs (the batch's own output).
    """
    check_vehicle_rule(vehicle_from)
    if not arguments:
        raise InputError("give the logs to process: files, folders or patterns like 'fleet/**/*.ulg'")
    skip = {os.path.abspath(name) for name in exclude}
    seen: set[str] = set()
    logs = []
    for argument in arguments:
        for path in _expand(argument):
            absolute = os.path.abspath(path)
            if absolute in seen or absolute in skip:
                continue
            seen.add(absolute)
            try:
                size, mtime_ns = _stat(path)
            except OSError as exc:
                raise InputError(f"cannot read {path}: {exc.strerror}") from None
            logs.append(LogFile(str(path), size, mtime_ns, vehicle_of_path(str(path), vehicle_from)))
    if not logs:
        raise InputError(f"no logs found in {', '.join(arguments)} (looked for {', '.join(sorted(LOG_SUFFIXES))})")
    return logs


def content_hash(path: str | os.PathLike[str]) -> str:
    """BLAKE2b (128-bit, hex) of a log's bytes; of a bag folder's files' relative names and bytes.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> _ = (folder / "a.csv").write_bytes(b"mx,my,mz\\n1,2,3\\n")
    >>> content_hash(folder / "a.csv") == hashlib.blake2b(b"mx,my,mz\\n1,2,3\\n", digest_size=16).hexdigest()
    True
    """
    source = Path(path)
    digest = hashlib.blake2b(digest_size=16)
    if source.is_dir():
        for file in _bag_files(source):
            name = file.relative_to(source).as_posix().encode()
            digest.update(name + b"\0" + file.stat().st_size.to_bytes(8, "little"))
            _update(digest, file)
    else:
        _update(digest, source)
    return digest.hexdigest()


def _update(digest, file: Path) -> None:
    with open(file, "rb") as stream:
        while chunk := stream.read(_CHUNK):
            digest.update(chunk)
