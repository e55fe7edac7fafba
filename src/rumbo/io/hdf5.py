"""HDF5 recordings laid out like the BROAD dataset (Laidig et al., 2021).

Datasets ``imu_mag`` (N×3, µT), ``imu_acc`` (N×3, m/s²), optional ``opt_quat`` (N×4,
w x y z, the optical reference orientation mapping IMU-frame vectors to ENU, NaN where
tracking dropped out), optional ``movement`` (N, bool) and the attribute
``sampling_rate`` in Hz (time is ``n / sampling_rate``).

BROAD's IMU frame has z up (a board at rest reads +9.81 m/s² on z) and its reference is
ENU. The reader converts both to rumbo's conventions: body FRD (``y`` and ``z`` negated,
a 180° turn about x, so heading about x is unchanged) and world NED. The reference
becomes the extra columns ``reference_qw, reference_qx, reference_qy, reference_qz``:
the body→NED quaternion, scalar first, NaN where the optical tracking had none.
"""

from __future__ import annotations

import os

import numpy as np
from scipy.spatial.transform import Rotation

from .._optional import require
from ..conventions import FLU_TO_FRD, flu_to_frd
from ..errors import FileFormatError, one_line
from .log import SensorLog
from .units import accelerometer_to_g

__all__ = ["read_hdf5", "REFERENCE_COLUMNS", "FLU_TO_FRD", "ENU_TO_NED"]

#: Names of the reference orientation columns (body→NED quaternion, scalar first).
REFERENCE_COLUMNS = ("reference_qw", "reference_qx", "reference_qy", "reference_qz")
#: ENU world vectors expressed in NED.
ENU_TO_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _dataset(handle, name: str, source: str, columns: int | None) -> np.ndarray | None:
    if name not in handle:
        return None
    try:
        values = np.array(handle[name][()], dtype=float)
    except (TypeError, ValueError, OSError) as exc:
        raise FileFormatError(f"{source}: dataset {name} cannot be read as numbers ({one_line(exc)})") from None
    if columns is not None and (values.ndim != 2 or values.shape[1] != columns):
        raise FileFormatError(f"{source}: dataset {name} has shape {values.shape}; expected (N, {columns})")
    return values


def _contents(handle, source: str) -> tuple:
    """(imu_mag, imu_acc, opt_quat, movement, sampling rate or None) of an open file."""
    magnetometer = _dataset(handle, "imu_mag", source, 3)
    if magnetometer is None:
        names = ", ".join(sorted(handle.keys())) or "none"
        raise FileFormatError(f"{source}: no dataset imu_mag (datasets: {names}); expected the BROAD layout")
    accelerometer = _dataset(handle, "imu_acc", source, 3)
    quaternion = _dataset(handle, "opt_quat", source, 4)
    movement = _dataset(handle, "movement", source, None)
    return magnetometer, accelerometer, quaternion, movement, _rate(handle.attrs.get("sampling_rate"))


def _rate(value) -> float | None:
    """The ``sampling_rate`` attribute as a number, or None when absent or not one number."""
    try:
        return float(np.asarray(value, dtype=float).reshape(-1)[0]) if value is not None else None
    except (TypeError, ValueError, IndexError):
        return None


def reference_to_ned(quaternions_wxyz: np.ndarray) -> np.ndarray:
    """BROAD's IMU(z-up)→ENU quaternions as body(FRD)→NED quaternions, NaN rows kept NaN.

    Examples
    --------
    A level z-up board with x pointing east (identity in ENU) heads 90°: a turn of 90°
    about down.

    >>> reference_to_ned(np.array([[1.0, 0.0, 0.0, 0.0]])).round(6) + 0.0
    array([[0.707107, 0.      , 0.      , 0.707107]])
    """
    q = np.asarray(quaternions_wxyz, dtype=float)
    out = np.full(q.shape, np.nan)
    good = np.isfinite(q).all(axis=1) & (np.linalg.norm(q, axis=1) > 0.5)
    if good.any():
        attitude = Rotation.from_quat(q[good][:, [1, 2, 3, 0]])
        converted = Rotation.from_matrix(ENU_TO_NED) * attitude * Rotation.from_matrix(FLU_TO_FRD)
        xyzw = converted.as_quat()
        wxyz = xyzw[:, [3, 0, 1, 2]]
        wxyz *= np.where(wxyz[:, :1] < 0, -1.0, 1.0)  # one sign convention: w >= 0
        out[good] = wxyz
    return out


def read_hdf5(path: str | os.PathLike[str]) -> SensorLog:
    """Read a BROAD-style HDF5 recording (magnetometer in µT, accelerometer in g, FRD/NED)."""
    h5py = require("h5py", "hdf5", "reading HDF5 recordings")
    source = str(path)
    if not os.path.isfile(path):
        raise FileFormatError(f"log {source} does not exist; check the path")
    try:
        handle = h5py.File(path, "r")
    except OSError:
        raise FileFormatError(
            f"{source} is not a readable HDF5 file (truncated or another format); check --format"
        ) from None
    with handle:
        try:
            magnetometer, accelerometer, quaternion, movement, rate = _contents(handle, source)
        except FileFormatError:  # a readable file in another layout: its own message, not "damaged"
            raise
        except (KeyError, RuntimeError, OSError, ValueError, TypeError) as exc:  # h5py's errors on a damaged file
            raise FileFormatError(
                f"{source}: the HDF5 file is damaged ({one_line(exc)}); nothing usable was read"
            ) from None
    n = magnetometer.shape[0]
    for name, values in (("imu_acc", accelerometer), ("opt_quat", quaternion), ("movement", movement)):
        if values is not None and values.shape[0] != n:
            raise FileFormatError(f"{source}: dataset {name} has {values.shape[0]} rows but imu_mag has {n}")
    finite = np.isfinite(magnetometer).all(axis=1)
    if not finite.all():
        raise FileFormatError(
            f"{source}: {int((~finite).sum())} imu_mag rows are NaN or infinite (first at row {int(np.argmin(finite))})"
        )
    extra: dict[str, np.ndarray] = {}
    notes = ["body frame converted from BROAD's z-up IMU frame to FRD (y and z negated)"]
    if quaternion is not None:
        reference = reference_to_ned(quaternion)
        extra.update({name: reference[:, k] for k, name in enumerate(REFERENCE_COLUMNS)})
        notes.append("reference orientation (body→NED) in reference_qw..qz, NaN where optical tracking dropped out")
    if movement is not None:
        extra["movement"] = movement.reshape(-1).astype(float)
    time = None
    if rate is not None:
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # a damaged rate is caught just below
            time = np.arange(n) / rate
        if not (rate > 0 and np.isfinite(time).all()):
            notes.append(f"sampling_rate {rate!r} is not a usable rate: the log is read without times")
            time = None
    acc_g, acc_units = accelerometer_to_g(flu_to_frd(accelerometer), "m/s2")
    return SensorLog(
        magnetometer=flu_to_frd(magnetometer),
        accelerometer=acc_g,
        time=time,
        extra=extra,
        magnetometer_units="uT",
        accelerometer_units=acc_units if accelerometer is not None else "counts",
        source=source,
        notes=tuple(notes),
    )
