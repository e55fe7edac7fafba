"""Heading in motion: a log's orientation, fused or per sample, raw and calibrated, against its
reference orientation.

:func:`log_estimate` is what ``rumbo heading --filter`` computes for one log;
:func:`compare_in_motion` runs it four ways — the chosen filter and the per-sample heading
(``none``), each on the raw and on the calibrated field — and measures each against the log's
reference orientation with :func:`~rumbo.assess.orientation_errors.orientation_errors`, so
what the calibration does to the heading a moving vehicle gets is one table.
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import Any

import numpy as np

from ..errors import InputError
from ..io import SensorLog
from ..model import Calibration
from ..orientation.fused import FILTERS, fuse
from ..orientation.fused.sampling import median_gravity
from ..orientation.level_frame import DegenerateSampleWarning
from ..orientation.per_sample import Orientation, orient
from .orientation_errors import OrientationErrors, orientation_errors

__all__ = ["MotionComparison", "compare_in_motion", "log_estimate", "log_gravity", "default_filter", "FIELDS"]

#: The fields compared: the log's magnetometer as read, and with the calibration applied.
FIELDS = ("raw", "calibrated")


def default_filter(log: SensorLog) -> str:
    """``vqf`` for a log with a gyroscope and sample times, ``none`` (per sample) otherwise.

    Examples
    --------
    >>> default_filter(SensorLog(np.zeros((2, 3))))
    'none'
    """
    return "vqf" if log.gyroscope is not None and log.time is not None else "none"


def log_gravity(log: SensorLog, gravity: float | None = None) -> tuple[float, str | None]:
    """The size of 1 g in the log's accelerometer units, and a note when it had to be estimated.

    Given ``gravity`` wins; a log in g has 1; a log of unknown units (``counts``) gets its
    median magnitude (:func:`~rumbo.orientation.fused.sampling.median_gravity`), with a note.
    """
    if gravity is not None:
        return float(gravity), None
    if log.accelerometer is None:
        raise InputError(f"{log.source or 'the log'} has no accelerometer; orientation needs gravity")
    if log.accelerometer_units == "g":
        return 1.0, None
    size = median_gravity(log.accelerometer)
    return size, (
        f"the accelerometer's unit is not known: 1 g taken as its median magnitude, {size:.5g} "
        "(give --gravity or --accelerometer-units)"
    )


def log_estimate(
    log: SensorLog,
    magnetometer: np.ndarray,
    *,
    method: str,
    accelerometer: np.ndarray | None = None,
    gravity: float | None = None,
    causal: bool = False,
    declination_deg: float | None = None,
) -> Orientation:
    """The orientation of every sample of ``log`` from ``magnetometer`` (its field, calibrated or
    not) and ``accelerometer`` (default: the log's), by ``method`` (``vqf``, ``fusion`` or ``none``).

    ``gravity`` is the size of 1 g in accelerometer units: for ``none`` only a check (samples more
    than 10 % off it are NaN; None checks nothing), for a filter its scale (None: :func:`log_gravity`).
    """
    accelerometer = log.accelerometer if accelerometer is None else accelerometer
    if accelerometer is None:
        raise InputError(f"{log.source or 'the log'} has no accelerometer; orientation needs gravity")
    if method == "none":
        return orient(accelerometer, magnetometer, declination_deg, gravity=gravity)
    if method not in FILTERS:
        raise InputError(f"unknown filter {method!r}; use one of {', '.join((*FILTERS, 'none'))}")
    if log.gyroscope is None:
        raise InputError(
            f"{log.source or 'the log'} has no gyroscope, so --filter {method} has nothing to fuse; "
            "use --filter none (the per-sample heading)"
        )
    if log.time is None:
        raise InputError(
            f"{log.source or 'the log'} has no sample times, so the gyroscope cannot be integrated; "
            "use --filter none (the per-sample heading)"
        )
    size = log_gravity(dataclasses.replace(log, accelerometer=accelerometer), gravity)[0]
    return fuse(
        log.gyroscope,
        accelerometer,
        magnetometer,
        time=log.time,
        method=method,
        causal=causal,
        gravity=size,
        declination_deg=declination_deg,
    )


@dataclasses.dataclass(frozen=True, eq=False)
class MotionComparison:
    """Orientation errors against a reference, by filter (the chosen one and ``none``) and field.

    Attributes
    ----------
    method : str
        The chosen filter.
    errors : dict
        ``errors[filter][field]``, ``field`` in :data:`FIELDS`.
    time : ndarray or None
        The samples' times (s), for plotting the errors over time.
    """

    method: str
    errors: dict[str, dict[str, OrientationErrors]]
    time: np.ndarray | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{"filter": method, "errors": {filter: {field: numbers}}}``."""
        return {
            "filter": self.method,
            "errors": {
                name: {field: e.to_dict() for field, e in fields.items()} for name, fields in self.errors.items()
            },
        }


def compare_in_motion(
    log: SensorLog,
    calibration: Calibration,
    *,
    method: str,
    accelerometer: np.ndarray | None = None,
    gravity: float | None = None,
    causal: bool = False,
) -> MotionComparison:
    """BROAD's heading and inclination errors of ``method`` and of the per-sample heading, on the
    raw and the calibrated field of ``log``, against its reference orientation
    (:attr:`rumbo.io.SensorLog.reference_attitude`)."""
    reference = log.reference_attitude
    if reference is None:
        raise InputError(
            f"{log.source or 'the log'} has no reference orientation (a BROAD recording's optical reference, "
            "or reference_qw..qz columns)"
        )
    fields = {"raw": log.magnetometer, "calibrated": calibration.apply(log.magnetometer)}
    errors: dict[str, dict[str, OrientationErrors]] = {}
    for name in dict.fromkeys((method, "none")):
        errors[name] = {}
        for field, magnetometer in fields.items():
            with warnings.catch_warnings():  # degenerate samples are NaN, counted as undefined
                warnings.simplefilter("ignore", DegenerateSampleWarning)
                estimate = log_estimate(
                    log,
                    magnetometer,
                    method=name,
                    accelerometer=accelerometer,
                    gravity=gravity,
                    causal=causal,
                )
            errors[name][field] = orientation_errors(estimate.quaternion, reference)
    return MotionComparison(method=method, errors=errors, time=log.time)
