"""ArduPilot DataFlash logs, binary ``.bin`` and text ``.log``, through ``pymavlink``
(``pip install 'rumbo[dataflash]'``).

ArduPilot logs the *corrected* field: ``MAG = s·D·(m + OFS) + MOT`` in milligauss, in the
board frame after ``COMPASS_ORIENT``, with ``OFS`` and ``MOT`` in the same ``MAG``
message and ``D`` (``COMPASS_DIA_*``, ``COMPASS_ODI_*``) and ``s`` (``COMPASS_SCALE``)
in ``PARM`` messages. The reader undoes the correction,
``m = (s·D)⁻¹ (MAG − MOT) − OFS``, with the parameter values in force at each sample,
so a calibration fitted to the result can be exported with ``--format ardupilot``.
When the log holds no ``COMPASS_DIA``/``ODI`` parameters only the offsets are undone
and the log says so in its notes.

Compass ``instance`` 0, 1, 2 is ``MAG`` with ``I = instance`` (or the older ``MAG``,
``MAG2``, ``MAG3``); the accelerometer comes from ``IMU`` (or ``ACC``) instance 0 in
m/s², converted to g and interpolated to the compass time stamps.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys

import numpy as np

from .._optional import require
from ..errors import FileFormatError, one_line
from .log import SensorLog
from .resample import timed_log

__all__ = ["read_dataflash", "dataflash_instances", "undo_correction"]

_OLD_NAMES = {"MAG": 0, "MAG2": 1, "MAG3": 2, "IMU": 0, "IMU2": 1, "IMU3": 2, "ACC": 0, "ACC1": 0}


def undo_correction(field: np.ndarray, offsets: np.ndarray, motor: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """Raw field from ArduPilot's corrected one: ``(s·D)⁻¹ (MAG − MOT) − OFS``, row by row.

    Examples
    --------
    >>> undo_correction(np.array([[110.0, 0.0, 0.0]]), np.array([[-10.0, 0.0, 0.0]]),
    ...                 np.zeros((1, 3)), np.diag([0.5, 1.0, 1.0]))
    array([[230.,   0.,   0.]])
    """
    difference = np.asarray(field, dtype=float) - motor
    matrices = np.broadcast_to(matrix, (difference.shape[0], 3, 3))
    return np.linalg.solve(matrices, difference[..., None])[..., 0] - offsets


def _matrix(parameters: dict[str, float], suffix: str) -> np.ndarray:
    diagonal = [parameters.get(f"COMPASS_DIA{suffix}_{axis}", 0.0) for axis in "XYZ"]
    if not any(diagonal):
        diagonal = [1.0, 1.0, 1.0]  # ArduPilot's rule: all-zero diagonals mean the identity
    x, y, z = (parameters.get(f"COMPASS_ODI{suffix}_{axis}", 0.0) for axis in "XYZ")
    matrix = np.array([[diagonal[0], x, y], [x, diagonal[1], z], [y, z, diagonal[2]]])
    scale = parameters.get(f"COMPASS_SCALE{suffix}", 0.0)
    if 0.0 < scale < 1.3:  # ArduPilot ignores scale factors outside this range
        matrix = matrix * scale
    return matrix


@contextlib.contextmanager
def _silent_stderr_fd():
    """Silence file descriptor 2: pymavlink's compiled indexer (dfindexer) prints "bad header"
    lines for every damaged byte straight to it, past ``sys.stderr``."""
    try:
        saved = os.dup(2)
    except OSError:  # no descriptor 2 (embedded interpreters): nothing to silence
        yield
        return
    try:
        with open(os.devnull, "w") as sink:
            sys.stderr.flush()
            os.dup2(sink.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _open(path: str | os.PathLike[str]):
    require("pymavlink", "dataflash", "reading ArduPilot DataFlash logs")
    from pymavlink import DFReader

    if not os.path.isfile(path):
        raise FileFormatError(f"log {path} does not exist; check the path")
    with open(path, "rb") as stream:
        head = stream.read(2)
    kind = DFReader.DFReader_binary if head == b"\xa3\x95" else DFReader.DFReader_text
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), _silent_stderr_fd():
            return kind(str(path))
    except Exception as exc:  # pymavlink raises several types for a damaged file
        raise FileFormatError(f"{path} is not a readable DataFlash log ({one_line(exc)}); check --format") from None


def _instance(message) -> int:
    value = getattr(message, "I", None)
    return int(value) if value is not None else _OLD_NAMES.get(message.get_type(), -1)


def read_dataflash(path: str | os.PathLike[str], *, instance: int = 0) -> SensorLog:
    """Read compass ``instance`` of an ArduPilot log as raw milligauss (see the module notes)."""
    reader = _open(path)
    suffix = "" if instance == 0 else str(instance + 1)
    parameters: dict[str, float] = {}
    seen_matrix = False
    stamps, fields, offsets, motor, matrices = [], [], [], [], []
    accelerometer: dict[str, tuple[list, list]] = {"IMU": ([], []), "ACC": ([], [])}
    kinds = ["PARM", "MAG", "MAG2", "MAG3", "IMU", "IMU2", "ACC"]
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            while True:
                message = reader.recv_match(type=kinds)
                if message is None:
                    break
                kind = message.get_type()
                if kind == "PARM":
                    name = str(message.Name)
                    parameters[name] = float(message.Value)
                    seen_matrix |= name.startswith((f"COMPASS_DIA{suffix}_", f"COMPASS_ODI{suffix}_"))
                elif kind.startswith("MAG") and _instance(message) == instance:
                    stamps.append(float(message.TimeUS) * 1e-6)
                    fields.append([message.MagX, message.MagY, message.MagZ])
                    offsets.append([getattr(message, f"Ofs{a}", 0.0) for a in "XYZ"])
                    motor.append([getattr(message, f"MO{a}", 0.0) for a in "XYZ"])
                    matrices.append(_matrix(parameters, suffix))
                elif kind in ("IMU", "IMU2", "ACC") and _instance(message) == 0:
                    source = "ACC" if kind == "ACC" else "IMU"
                    accelerometer[source][0].append(float(message.TimeUS) * 1e-6)
                    accelerometer[source][1].append([message.AccX, message.AccY, message.AccZ])
    except Exception as exc:
        raise FileFormatError(
            f"{path}: the DataFlash log is damaged ({one_line(exc)}); nothing usable was read"
        ) from None
    if not stamps:
        raise FileFormatError(
            f"{path}: no MAG messages for compass instance {instance}; check the instance, or whether this "
            "is an ArduPilot log with the compass logged (LOG_BITMASK)"
        )
    acc_stamps, acc_values = accelerometer["IMU"] if accelerometer["IMU"][0] else accelerometer["ACC"]
    try:  # a damaged FMT message can declare a field as text ('n', 'Z'): it then reads as a string
        field, offsets, motor, acc_values = (
            np.array(rows, dtype=float).reshape(-1, 3) for rows in (fields, offsets, motor, acc_values)
        )
    except (ValueError, TypeError):
        raise FileFormatError(
            f"{path}: MAG or IMU fields that should be numbers are not (the format messages, FMT, are damaged)"
        ) from None
    try:
        raw = undo_correction(field, offsets, motor, np.array(matrices))
    except np.linalg.LinAlgError:
        raise FileFormatError(
            f"{path}: the COMPASS_DIA{suffix}/ODI{suffix}/SCALE{suffix} parameters give a singular correction matrix, "
            "which ArduPilot could not have applied; the log is damaged"
        ) from None
    if not np.isfinite(raw).all():
        raise FileFormatError(f"{path}: MAG or COMPASS_* values are not finite; the log is damaged")
    notes = [
        "ArduPilot's correction undone: raw = (s·D)⁻¹ (MAG − MOT) − OFS, in the board frame (after COMPASS_ORIENT)"
    ]
    if not seen_matrix:
        notes = [
            f"the log holds no COMPASS_DIA{suffix}/ODI{suffix} parameters: only the offsets and motor "
            "compensation were undone; if a soft-iron matrix was set, the data is still corrected by it"
        ]
    return timed_log(
        raw,
        np.array(stamps),
        "mgauss",
        accelerometer_stamps=np.array(acc_stamps),
        accelerometer_mps2=acc_values,
        source=str(path),
        notes=notes,
    )


def dataflash_instances(path: str | os.PathLike[str]) -> tuple[int, ...]:
    """The compass instances with ``MAG`` messages in an ArduPilot log, in order (for
    ``instance=``; used by ``rumbo batch`` to give each compass its row)."""
    reader = _open(path)
    found: set[int] = set()
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            while (message := reader.recv_match(type=["MAG", "MAG2", "MAG3"])) is not None:
                found.add(_instance(message))
    except Exception as exc:
        raise FileFormatError(
            f"{path}: the DataFlash log is damaged ({one_line(exc)}); nothing usable was read"
        ) from None
    return tuple(sorted(found - {-1}))
