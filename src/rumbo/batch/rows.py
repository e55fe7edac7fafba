"""One row of a batch's table: a log's sensor instance, its metadata and its calibration.

The columns (docs/batch.md lists them):

- **the log**: ``path``, ``name``, ``content_hash``, ``size_bytes``, ``modified_utc``, ``format``, ``instance``;
- **what it records** (:attr:`rumbo.io.SensorLog.metadata` and its per-sample fields, when the
  format has them): ``vehicle`` (and ``vehicle_source``: ``log``, or ``path`` when it came from
  ``--vehicle-from``), ``compass``, ``start_utc``, ``duration_s``, ``latitude_deg``,
  ``longitude_deg``, ``altitude_m`` (the median GNSS fix), ``n_samples``, ``metadata`` (JSON);
- **the outcome**: ``error`` (one line, when the log could not be calibrated), ``verdict``,
  ``warnings``, ``findings`` (the kinds of the trust findings), ``notes``;
- **the calibration**: ``method``, ``hard_iron_offset_x..z``, ``soft_iron_matrix_xx..zz``,
  ``field_strength``, ``units``, ``raw_units``, and ``field_radius`` / ``field_radius_std``
  (the raw field's strength, the fitted ellipsoid's geometric-mean radius, and its standard error);
- **every reported number** of :data:`rumbo.assess.reported_numbers.NUMBERS`, named by its JSON key with
  ``_`` for ``.`` and a vector spread over ``_x``, ``_y``, ``_z`` (``uncertainty_offset_std_x``), so
  a number added to that table appears here by itself;
- **the site**: ``wmm_field_ut``, ``wmm_inclination_deg``, ``wmm_declination_deg`` and
  ``field_ratio`` (the raw radius over the WMM's field, for a log in a field unit) when the log
  has a position and a start time;
- **for merging** (:mod:`rumbo.batch.moments`): ``moments`` and the thinned ``samples`` (and
  ``samples_accelerometer``), flattened float lists.
"""

from __future__ import annotations

import datetime
import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..assess.reported_numbers import NUMBERS
from ..conventions import FIELD_UNITS, unit_scale
from ..errors import RumboError
from ..io import SensorLog
from ..pipeline import Result
from .moments import pack_moments, thinned

__all__ = [
    "log_columns",
    "result_columns",
    "merge_columns",
    "field_radius",
    "field_radius_std",
    "AXES",
    "has_error",
    "OUTCOMES",
    "outcome",
    "outcome_counts",
]

AXES = "xyz"
_UPPER = np.triu_indices(3)
#: Positions of U's diagonal in θ = (b, U upper) of :class:`rumbo.fit.uncertainty.Uncertainty`.
_DIAGONAL = 3 + np.flatnonzero(_UPPER[0] == _UPPER[1])


def field_radius(result: Result) -> float:
    """The raw field's strength the calibration implies: ``field_strength / |det K|^(1/3)``
    (the fitted ellipsoid's geometric-mean radius), in raw units."""
    calibration = result.calibration
    return float(calibration.field_strength / abs(np.linalg.det(calibration.soft_iron_matrix)) ** (1.0 / 3.0))


def field_radius_std(uncertainty: Any) -> float | None:
    """Standard error of the radius ``r = Π U_ii^(-1/3)`` from the parameters' covariance,
    by first-order propagation: ``dr = -(r/3) Σ dU_ii / U_ii``. None without a finite covariance.

    Examples
    --------
    >>> from rumbo.fit.uncertainty import Uncertainty
    >>> theta = np.array([0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0, 0.5])   # a sphere of radius 2
    >>> covariance = np.diag([0.0, 0.0, 0.0, 1e-6, 0.0, 0.0, 1e-6, 0.0, 1e-6])
    >>> u = Uncertainty(theta, covariance, np.zeros(3), 2.0, 0.01, 100, "jacobian")
    >>> round(field_radius_std(u), 6)   # (2/3) · sqrt(3 · (1e-3 / 0.5)²) = 0.002309
    0.002309
    """
    if uncertainty is None:
        return None
    theta = np.asarray(uncertainty.parameters, dtype=float)
    gradient = np.zeros(theta.shape[0])
    gradient[_DIAGONAL] = -uncertainty.field_radius / (3.0 * theta[_DIAGONAL])
    variance = float(gradient @ np.asarray(uncertainty.covariance, dtype=float) @ gradient)
    return float(np.sqrt(variance)) if np.isfinite(variance) and variance >= 0 else None


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _median_fix(position: np.ndarray | None) -> tuple[float | None, float | None, float | None]:
    if position is None:
        return None, None, None
    fixes = np.asarray(position, dtype=float)
    fixes = fixes[np.isfinite(fixes[:, :2]).all(axis=1)]
    if fixes.shape[0] == 0:
        return None, None, None
    altitude = fixes[:, 2][np.isfinite(fixes[:, 2])]
    return (
        float(np.median(fixes[:, 0])),
        float(np.median(fixes[:, 1])),
        float(np.median(altitude)) if altitude.size else None,
    )


def _site(latitude: float | None, longitude: float | None, altitude: float | None, start: Any) -> dict[str, Any]:
    """The WMM's field where and when the log was taken (empty when either is unknown or out of the model)."""
    if latitude is None or longitude is None or start is None:
        return {}
    from ..earth.geomag import field

    try:
        site = field(latitude, longitude, altitude or 0.0, start)
    except (RumboError, ValueError):
        return {}
    return {
        "wmm_field_ut": site.total_nT / 1000.0,
        "wmm_inclination_deg": site.inclination_deg,
        "wmm_declination_deg": site.declination_deg,
    }


def log_columns(log: SensorLog, vehicle_hint: str | None) -> dict[str, Any]:
    """What the log records about itself: vehicle, compass, start, duration, position, samples."""
    metadata = {str(key): str(value) for key, value in dict(log.metadata).items()}
    vehicle = metadata.get("vehicle") or vehicle_hint
    latitude, longitude, altitude = _median_fix(log.position)
    start = log.start_utc
    if start is not None and start.tzinfo is None:
        start = start.replace(tzinfo=datetime.timezone.utc)
    duration = None
    if log.time is not None and len(log.time) > 1:
        duration = _finite_or_none(float(log.time[-1] - log.time[0]))
    columns: dict[str, Any] = {
        "vehicle": vehicle,
        "vehicle_source": "log" if metadata.get("vehicle") else ("path" if vehicle_hint else None),
        "compass": metadata.get("compass"),
        "start_utc": start,
        "duration_s": duration,
        "latitude_deg": latitude,
        "longitude_deg": longitude,
        "altitude_m": altitude,
        "n_samples": len(log),
        "raw_units": log.magnetometer_units,
        "metadata": json.dumps(metadata, sort_keys=True) if metadata else None,
    }
    columns.update(_site(latitude, longitude, altitude, start))
    return columns


def _numbers(quality: Any) -> dict[str, Any]:
    """Every number of :data:`NUMBERS` the quality has, flattened to columns."""
    out: dict[str, Any] = {}
    for item in NUMBERS:
        if not item.exists(quality):
            continue
        name = item.key.replace(".", "_")
        value = item.value(quality)
        if isinstance(value, (list, tuple)) and len(value) == 3 and all(isinstance(v, (int, float)) for v in value):
            out.update({f"{name}_{axis}": _finite_or_none(float(v)) for axis, v in zip(AXES, value)})
        elif isinstance(value, (list, tuple)):
            out[name] = [str(v) for v in value]
        else:
            out[name] = _finite_or_none(value)
    return out


def result_columns(result: Result, raw_units: str, site: Mapping[str, Any]) -> dict[str, Any]:
    """The calibration, its verdict, warnings and findings, and every reported number."""
    calibration = result.calibration
    quality = result.quality
    trust = quality.trust
    uncertainty = None if trust is None else trust.uncertainty
    columns: dict[str, Any] = {
        "verdict": result.verdict,
        "warnings": list(quality.warnings),
        "findings": [] if trust is None else sorted({finding.kind for finding in trust.findings}),
        "method": calibration.method,
        "sensor": calibration.sensor,
    }
    columns.update({f"hard_iron_offset_{a}": float(v) for a, v in zip(AXES, calibration.hard_iron_offset)})
    for i, row in enumerate(calibration.soft_iron_matrix):
        columns.update({f"soft_iron_matrix_{AXES[i]}{AXES[j]}": float(v) for j, v in enumerate(row)})
    radius = field_radius(result)
    columns.update(
        field_strength=calibration.field_strength,
        units=calibration.units,
        field_radius=radius,
        field_radius_std=field_radius_std(uncertainty),
    )
    columns.update(_numbers(quality))
    wmm = site.get("wmm_field_ut")
    if wmm and raw_units in FIELD_UNITS:
        columns["field_ratio"] = radius / (wmm * unit_scale("uT", raw_units))
    return columns


def merge_columns(log: SensorLog, moments: Any, keep: int) -> dict[str, Any]:
    """The packed moments and the thinned samples a later ``--merge`` needs."""
    rows = thinned(len(log), keep)
    columns: dict[str, Any] = {
        "moments": None if moments is None else pack_moments(moments),
        "samples": np.asarray(log.magnetometer[rows], dtype=np.float32).ravel(),
        "samples_accelerometer": None,
    }
    if log.accelerometer is not None:
        columns["samples_accelerometer"] = np.asarray(log.accelerometer[rows], dtype=np.float32).ravel()
    return columns


#: What a row's outcome is counted as: its verdict, or ``"failed"`` (a row with an error).
OUTCOMES = ("good", "marginal", "poor", "failed")


def has_error(row: Mapping[str, Any]) -> bool:
    """Whether a row records an error (the log, or this instance of it, could not be calibrated)."""
    return bool(row.get("error"))


def outcome(row: Mapping[str, Any]) -> str:
    """What a row counts as in :data:`OUTCOMES`: its verdict, or ``"failed"`` with an error (or no verdict)."""
    return "failed" if has_error(row) or row.get("verdict") not in OUTCOMES[:3] else row["verdict"]


def outcome_counts(records: Any) -> dict[str, dict[str, int]]:
    """Rows by format (``"unreadable"`` without one) and outcome (:data:`OUTCOMES`), and
    ``"all"``: the one count of rows and failed rows every summary of an output prints.

    Examples
    --------
    >>> counts = outcome_counts([{"format": "csv", "verdict": "good"}, {"format": "csv", "error": "no data"}, {"error": "junk"}])
    >>> counts["all"]
    {'rows': 3, 'good': 1, 'marginal': 0, 'poor': 0, 'failed': 2}
    >>> sorted(counts)
    ['all', 'csv', 'unreadable']
    """
    counts: dict[str, dict[str, int]] = {}
    total = dict.fromkeys(("rows", *OUTCOMES), 0)
    for record in records:
        counted = outcome(record)
        by_format = counts.setdefault(record.get("format") or "unreadable", dict.fromkeys(("rows", *OUTCOMES), 0))
        for place in (by_format, total):
            place["rows"] += 1
            place[counted] += 1
    return {**dict(sorted(counts.items())), "all": total}
