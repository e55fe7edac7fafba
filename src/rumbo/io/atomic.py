"""Safe file writing and careful file reading.

Outputs are written to a temporary file in the destination folder and renamed into
place only when complete, so a failure never leaves a half-written file and never
replaces a good one with bad content.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import IO

from ..errors import FileFormatError, OutputError

__all__ = ["open_atomic", "write_text_atomic", "read_text", "check_not_input"]

_FORMAT_NAMES = {"hdf5": "an HDF5", "ulog": "a PX4 ULog", "dataflash": "an ArduPilot DataFlash", "ros2": "a ROS 2 bag"}


@contextlib.contextmanager
def open_atomic(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO]:
    """Open a temporary sibling of ``path``; rename it onto ``path`` on success.

    On any exception the temporary file is removed and ``path`` is untouched.
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"cannot write {target}: folder {folder} does not exist; create it first")
    if target.is_dir():
        raise OutputError(f"cannot write {target}: it is a folder; give a file name")
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=folder)
    except OSError as exc:
        raise OutputError(f"cannot write in {folder}: {exc.strerror}") from None
    binary = "b" in mode
    stream = os.fdopen(handle, "wb" if binary else "w", **({} if binary else {"encoding": "utf-8", "newline": ""}))
    try:
        with stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        # mkstemp creates the file 0600; give it the mode an ordinary new file would get
        # (or keep the mode of the file it replaces), so outputs can be shared.
        os.chmod(temporary, _mode_for(target))
        os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _mode_for(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with open_atomic(path) as stream:
        stream.write(text)


def check_not_input(output: str | os.PathLike[str], inputs: Sequence[str | os.PathLike[str]]) -> None:
    """Refuse an output path that is one of the inputs (it would destroy recorded data)."""
    out = Path(output)
    for name in inputs:
        source = Path(name)
        if out.exists() and source.exists() and os.path.samefile(out, source):
            raise OutputError(f"output {out} is the input file {source}; choose another output name")


def read_text(path: str | os.PathLike[str], *, what: str = "file") -> str:
    """Read a UTF-8 text file, with one clear error for missing, empty or binary files."""
    source = Path(path)
    try:
        data = source.read_bytes()
    except FileNotFoundError:
        raise FileFormatError(f"{what} {source} does not exist; check the path") from None
    except IsADirectoryError:
        raise FileFormatError(f"{what} {source} is a folder; give a file") from None
    except OSError as exc:
        raise FileFormatError(f"cannot read {what} {source}: {exc.strerror}") from None
    if not data.strip():
        raise FileFormatError(f"{what} {source} is empty; record some samples first")
    if b"\x00" in data[:65536]:
        from .formats import sniff  # the format it looks like, for the message

        looks = sniff(data[:4096])
        if looks is not None:
            raise FileFormatError(
                f"{what} {source} looks like {_FORMAT_NAMES.get(looks, 'a ' + looks)} file (binary), not text; read it "
                f"with --format {looks}, or leave out --format"
            )
        raise FileFormatError(f"{what} {source} looks binary, not text; give a CSV or text file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise FileFormatError(f"{what} {source} is not UTF-8 text; give a CSV or text file") from None
