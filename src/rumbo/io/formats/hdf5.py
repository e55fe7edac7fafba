"""HDF5 recordings laid out like the BROAD dataset (Laidig et al., 2021).

Datasets ``imu_mag`` (N×3, µT), ``imu_acc`` (N×3, m/s²), optional ``imu_gyr`` (N×3,
rad/s), optional ``opt_quat`` (N×4, w x y z, the optical reference orientation mapping
IMU-frame vectors to ENU, NaN where tracking dropped out), optional ``movement`` (N, bool)
and the attribute ``sampling_rate`` in Hz (time is ``n / sampling_rate``). Every dataset
is on one clock: nothing is resampled.

BROAD's IMU frame has z up (a board at rest reads +9.81 m/s² on z) and its reference is
ENU. The reader converts both to rumbo's conventions: body FRD (``y`` and ``z`` negated,
a 180° turn about x, so heading about x is unchanged) and world NED. The reference
becomes ``SensorLog.attitude`` (body FRD → NED quaternions, scalar first, NaN where the
optical tracking had none) with ``attitude_reference`` set: it is ground truth, though
its heading is aligned with the IMU's magnetic north only to within about ±1.5° per
trial (measured on six BROAD trials; remove a constant heading offset per trial
before comparing headings).
"""

from __future__ import annotations

import os

import numpy as np

from ..._optional import require
from ...conventions import flu_enu_to_frd_ned, flu_to_frd
from ...errors import FileFormatError, one_line
from ..log import SensorLog
from ..units import accelerometer_to_g

__all__ = ["read_hdf5", "ATTITUDE_SOURCE"]

#: ``SensorLog.attitude_source`` of a BROAD recording's reference.
ATTITUDE_SOURCE = "optical reference (BROAD opt_quat)"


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
    """(imu_mag, imu_acc, imu_gyr, opt_quat, movement, sampling rate or None) of an open file."""
    magnetometer = _dataset(handle, "imu_mag", source, 3)
    if magnetometer is None:
        names = ", ".join(sorted(handle.keys())) or "none"
        raise FileFormatError(f"{source}: no dataset imu_mag (datasets: {names}); expected the BROAD layout")
    accelerometer = _dataset(handle, "imu_acc", source, 3)
    gyroscope = _dataset(handle, "imu_gyr", source, 3)
    quaternion = _dataset(handle, "opt_quat", source, 4)
    movement = _dataset(handle, "movement", source, None)
    return magnetometer, accelerometer, gyroscope, quaternion, movement, _rate(handle.attrs.get("sampling_rate"))


def _metadata(handle) -> dict[str, str]:
    """``format``, and from BROAD's ``info`` attribute the ``trial`` and the IMU (``hardware``)."""
    found = {"format": "hdf5"}
    info = handle.attrs.get("info")
    if isinstance(info, bytes):
        info = info.decode("utf-8", "replace")
    if isinstance(info, str):
        for line in info.splitlines():
            key, _, value = line.partition(":")
            if key.strip() in ("Trial", "IMU") and value.strip():
                found["trial" if key.strip() == "Trial" else "hardware"] = value.strip()
    return found


def _rate(value) -> float | None:
    """The ``sampling_rate`` attribute as a number, or None when absent or not one number."""
    try:
        return float(np.asarray(value, dtype=float).reshape(-1)[0]) if value is not None else None
    except (TypeError, ValueError, IndexError):
        return None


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
            magnetometer, accelerometer, gyroscope, quaternion, movement, rate = _contents(handle, source)
            metadata = _metadata(handle)
        except FileFormatError:  # a readable file in another layout: its own message, not "damaged"
            raise
        except (KeyError, RuntimeError, OSError, ValueError, TypeError) as exc:  # h5py's errors on a damaged file
            raise FileFormatError(
                f"{source}: the HDF5 file is damaged ({one_line(exc)}); nothing usable was read"
            ) from None
    n = magnetometer.shape[0]
    others = (("imu_acc", accelerometer), ("imu_gyr", gyroscope), ("opt_quat", quaternion), ("movement", movement))
    for name, values in others:
        if values is not None and values.shape[0] != n:
            raise FileFormatError(f"{source}: dataset {name} has {values.shape[0]} rows but imu_mag has {n}")
    finite = np.isfinite(magnetometer).all(axis=1)
    if not finite.all():
        raise FileFormatError(
            f"{source}: {int((~finite).sum())} imu_mag rows are NaN or infinite (first at row {int(np.argmin(finite))})"
        )
    extra: dict[str, np.ndarray] = {}
    notes = ["body frame converted from BROAD's z-up IMU frame to FRD (y and z negated)"]
    attitude = None
    if quaternion is not None:
        attitude = flu_enu_to_frd_ned(quaternion)
        dropped = int(np.count_nonzero(~np.isfinite(attitude).all(axis=1)))
        notes.append(
            f"attitude: the {ATTITUDE_SOURCE}, converted to body FRD → NED (NaN at the {dropped} samples where "
            "optical tracking dropped out); its heading is aligned with the IMU's magnetic north only to "
            "within about ±1.5° per trial"
        )
    if gyroscope is not None and not np.isfinite(gyroscope).all():
        notes.append("imu_gyr has rows that are NaN or infinite: the gyroscope is left out")
        gyroscope = None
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
        gyroscope=flu_to_frd(gyroscope),
        attitude=attitude,
        attitude_source=ATTITUDE_SOURCE if attitude is not None else "",
        attitude_reference=attitude is not None,
        metadata=metadata,
        time=time,
        extra=extra,
        magnetometer_units="uT",
        accelerometer_units=acc_units if accelerometer is not None else "counts",
        source=source,
        notes=tuple(notes),
    )
