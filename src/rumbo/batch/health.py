"""Compass health over time: each vehicle's compasses, log after log.

For every compass (a vehicle's sensor ``instance``) the calibrated logs are put in time
order (by ``start_utc`` when every log has one, else by name), and each consecutive pair
gives a :class:`Step`: the change of the hard-iron offset and of the field strength (the
fitted ellipsoid's radius; the radius over the WMM's field at each log's site when both
logs have a position and a start time, so flying elsewhere is not a change).

A change is a **step** when it is beyond both

- the calibrations' uncertainty: ``|Δ| > k·sqrt(σ₁² + σ₂²)`` on some axis of the offset (or
  for the radius), with ``k`` = :data:`STEP_SIGMAS` (5: on Gaussian noise alone a pair is
  flagged about twice in a million, three axes at 5 σ), and
- a floor, :data:`STEP_FLOOR_PERCENT` of the field: the fits' statistical uncertainty on a
  long log is far smaller than what a real flight changes (temperature, coverage), and
  1 % of the field is half a degree of heading or more.

A compass's **status** (:class:`CompassHealth`): ``failing`` when its latest log that could be
read was judged poor or could not be calibrated (a file that cannot be read at all says
nothing about the compass: it is counted, not judged); ``step`` when the latest pair is a step (the installation
changed: a new battery lead, a swapped motor — recalibrate); ``drifting`` when the offset or
radius moved beyond the same thresholds since the last step with no single step;
``stable`` otherwise; ``too few logs`` with fewer than two calibrated logs.

:func:`merged_calibration` fits one calibration from the merged moments of a compass's
logs since its last step (``rumbo batch --by vehicle --merge``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import InputError
from ..io import SensorLog
from ..pipeline import Result, Settings, calibrate
from .moments import merge_moments, unpack_moments
from .rows import AXES

__all__ = [
    "Step",
    "CompassHealth",
    "compass_health",
    "steps_of",
    "merged_calibration",
    "STEP_SIGMAS",
    "STEP_FLOOR_PERCENT",
    "STATUSES",
    "HEALTH_COLUMNS",
]

#: k of the step test ``|Δ| > k·sqrt(σ₁² + σ₂²)``.
STEP_SIGMAS = 5.0
#: Smallest change that is a step, in percent of the field (offset) or of the radius.
STEP_FLOOR_PERCENT = 1.0
#: What :attr:`CompassHealth.status` can be, worst first.
STATUSES = ("failing", "step", "drifting", "stable", "too few logs")
#: Columns a health check reads from the batch's table.
HEALTH_COLUMNS = (
    "path", "name", "vehicle", "instance", "compass", "start_utc", "n_samples", "error", "verdict", "raw_units",
    *(f"hard_iron_offset_{a}" for a in AXES), *(f"uncertainty_offset_std_{a}" for a in AXES),
    "field_radius", "field_radius_std", "field_ratio", "wmm_field_ut", "moments", "samples", "samples_accelerometer",
)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Step:
    """The change between two consecutive calibrated logs of one compass.

    Attributes
    ----------
    vehicle, instance : the compass
    previous, current : str
        The two logs' names (paths in ``previous_path``/``current_path``).
    offset_change : ndarray, shape (3,)
        Current minus previous hard-iron offset, raw units.
    offset_sigma : ndarray or None
        Their combined standard error per axis, ``sqrt(σ₁² + σ₂²)`` (None without an uncertainty).
    offset_change_percent : float
        ``|offset_change|`` in percent of the field (the mean of the two radii).
    radius_change_percent : float
        Change of the field strength in percent (of the ratio to the WMM's field when ``radius_basis`` is ``"wmm"``).
    radius_sigma_percent : float or None
        Its combined standard error, percent.
    radius_basis : {"wmm", "raw"}
    offset_step, radius_step : bool
        Whether each change is a step (see the module notes).
    compass_changed : bool
        The logs name different compass devices (a replaced sensor: a step is expected).
    """

    vehicle: str
    instance: int | None
    previous: str
    current: str
    previous_path: str
    current_path: str
    previous_start: Any
    current_start: Any
    offset_change: np.ndarray
    offset_sigma: np.ndarray | None
    offset_change_percent: float
    radius_change_percent: float
    radius_sigma_percent: float | None
    radius_basis: str
    offset_step: bool
    radius_step: bool
    compass_changed: bool

    @property
    def step(self) -> bool:
        """An offset or field-strength step, or a replaced compass."""
        return self.offset_step or self.radius_step or self.compass_changed

    @property
    def offset_sigmas(self) -> float | None:
        """The largest axis change in units of its combined standard error."""
        if self.offset_sigma is None:
            return None
        with np.errstate(divide="ignore", invalid="ignore"):
            return float(np.nanmax(np.abs(self.offset_change) / self.offset_sigma))

    def to_row(self) -> dict[str, Any]:
        """A flat dictionary (a row of ``--health``'s table): every field, vectors per axis, and the flags."""
        row: dict[str, Any] = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name in ("offset_change", "offset_sigma"):
                values = [None] * 3 if value is None else [float(v) for v in value]
                row.update({f"{field.name}_{a}": v for a, v in zip(AXES, values)})
            else:
                row[field.name.replace("_start", "_start_utc")] = value
        row.update(offset_sigmas=self.offset_sigmas, step=self.step)
        return row


@dataclasses.dataclass(frozen=True)
class CompassHealth:
    """One compass of one vehicle over its logs.

    Attributes
    ----------
    vehicle, instance, compass : the compass (``compass``: its latest device id, when recorded)
    logs : int
        Its logs (calibrated or not).
    failed : int
        Of those, logs that could not be calibrated.
    steps : tuple of Step
        Each consecutive pair of calibrated logs.
    status : str
        One of :data:`STATUSES`.
    since : str or None
        The first log after the last step (the logs a merge takes), or the first log.
    drift_percent : float or None
        Offset change from ``since`` to the latest log, percent of the field.
    radius_drift_percent : float or None
        Field-strength change over the same logs, percent.
    latest : mapping
        The latest calibrated log's row (the latest log's when none was calibrated).
    merged : Result or None
        The calibration of the merged moments since ``since`` (``--merge``).
    merged_logs : int
        Logs merged into it.
    """

    vehicle: str
    instance: int | None
    compass: str | None
    logs: int
    failed: int
    steps: tuple[Step, ...]
    status: str
    since: str | None
    drift_percent: float | None
    radius_drift_percent: float | None
    latest: Mapping[str, Any]
    merged: Result | None = None
    merged_logs: int = 0


def _offset(row: Mapping[str, Any]) -> np.ndarray:
    return np.array([row[f"hard_iron_offset_{a}"] for a in AXES], dtype=float)


def _offset_std(row: Mapping[str, Any]) -> np.ndarray | None:
    values = [row.get(f"uncertainty_offset_std_{a}") for a in AXES]
    return None if any(v is None for v in values) else np.array(values, dtype=float)


def _calibrated(row: Mapping[str, Any]) -> bool:
    return not row.get("error") and row.get("hard_iron_offset_x") is not None and row.get("field_radius") is not None


def _in_time_order(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    if rows and all(row.get("start_utc") is not None for row in rows):
        return sorted(rows, key=lambda row: (row["start_utc"], row.get("name") or "", row.get("path") or ""))
    return sorted(rows, key=lambda row: (row.get("name") or "", row.get("path") or ""))


@dataclasses.dataclass(frozen=True)
class _Change:
    offset: np.ndarray
    offset_sigma: np.ndarray | None
    offset_percent: float
    offset_step: bool
    radius_percent: float
    radius_sigma: float | None
    basis: str
    radius_step: bool


def _change(a: Mapping[str, Any], b: Mapping[str, Any], sigmas: float, floor_percent: float) -> _Change:
    """The offset and radius changes from row ``a`` to row ``b`` and whether each is a step."""
    delta = _offset(b) - _offset(a)
    radius = 0.5 * (float(a["field_radius"]) + float(b["field_radius"]))
    offset_percent = float(100.0 * np.linalg.norm(delta) / radius)
    std_a, std_b = _offset_std(a), _offset_std(b)
    sigma = None if std_a is None or std_b is None else np.hypot(std_a, std_b)
    beyond = bool(np.any(np.abs(delta) > sigmas * sigma)) if sigma is not None else True
    if a.get("field_ratio") is not None and b.get("field_ratio") is not None:
        first, second, basis = float(a["field_ratio"]), float(b["field_ratio"]), "wmm"
        scales = (first / float(a["field_radius"]), second / float(b["field_radius"]))
    else:
        first, second, basis = float(a["field_radius"]), float(b["field_radius"]), "raw"
        scales = (1.0, 1.0)
    radius_percent = 100.0 * (second - first) / first
    radius_sigma = None
    if a.get("field_radius_std") is not None and b.get("field_radius_std") is not None:
        combined = np.hypot(float(a["field_radius_std"]) * scales[0], float(b["field_radius_std"]) * scales[1])
        radius_sigma = float(100.0 * combined / first)
    radius_beyond = radius_sigma is None or abs(radius_percent) > sigmas * radius_sigma
    return _Change(
        offset=delta,
        offset_sigma=sigma,
        offset_percent=offset_percent,
        offset_step=beyond and offset_percent > floor_percent,
        radius_percent=radius_percent,
        radius_sigma=radius_sigma,
        basis=basis,
        radius_step=radius_beyond and abs(radius_percent) > floor_percent,
    )


def steps_of(
    rows: Sequence[Mapping[str, Any]], *, sigmas: float = STEP_SIGMAS, floor_percent: float = STEP_FLOOR_PERCENT
) -> list[Step]:
    """The :class:`Step` between each consecutive pair of calibrated rows of one compass (rows in any order)."""
    good = [row for row in _in_time_order(rows) if _calibrated(row)]
    steps = []
    for a, b in zip(good, good[1:]):
        if a.get("raw_units") != b.get("raw_units"):
            continue  # not comparable (the reader's unit changed); nothing to say
        change = _change(a, b, sigmas, floor_percent)
        steps.append(
            Step(
                vehicle=str(b.get("vehicle")),
                instance=b.get("instance"),
                previous=a.get("name") or a.get("path"),
                current=b.get("name") or b.get("path"),
                previous_path=a.get("path"),
                current_path=b.get("path"),
                previous_start=a.get("start_utc"),
                current_start=b.get("start_utc"),
                offset_change=change.offset,
                offset_sigma=change.offset_sigma,
                offset_change_percent=change.offset_percent,
                radius_change_percent=change.radius_percent,
                radius_sigma_percent=change.radius_sigma,
                radius_basis=change.basis,
                offset_step=change.offset_step,
                radius_step=change.radius_step,
                compass_changed=bool(a.get("compass") and b.get("compass") and a["compass"] != b["compass"]),
            )
        )
    return steps


def _status(ordered: Sequence[Mapping[str, Any]], steps: Sequence[Step], drift: _Change | None) -> str:
    read = [
        row for row in ordered if row.get("n_samples") is not None
    ]  # an unreadable file says nothing of the compass
    if read and (read[-1].get("error") or read[-1].get("verdict") == "poor"):
        return "failing"
    if len([row for row in ordered if _calibrated(row)]) < 2:
        return "too few logs"
    if steps and steps[-1].step:
        return "step"
    if drift is not None and (drift.offset_step or drift.radius_step):
        return "drifting"
    return "stable"


def compass_health(
    rows: Sequence[Mapping[str, Any]],
    *,
    sigmas: float = STEP_SIGMAS,
    floor_percent: float = STEP_FLOOR_PERCENT,
    merge: Settings | None = None,
) -> list[CompassHealth]:
    """The health of every compass in a batch's rows (rows without a vehicle are left out).

    ``merge``: also fit each compass's merged moments since its last step with these settings.
    """
    compasses: dict[tuple[str, Any], list[Mapping[str, Any]]] = {}
    for row in rows:
        if row.get("vehicle"):
            compasses.setdefault((str(row["vehicle"]), row.get("instance")), []).append(row)
    out = []
    for (vehicle, instance), members in sorted(compasses.items(), key=lambda item: (item[0][0], item[0][1] or 0)):
        ordered = _in_time_order(members)
        steps = steps_of(ordered, sigmas=sigmas, floor_percent=floor_percent)
        good = [row for row in ordered if _calibrated(row)]
        last_step = max((i for i, step in enumerate(steps) if step.step), default=None)
        start = 0 if last_step is None else [row.get("path") for row in good].index(steps[last_step].current_path)
        segment = good[start:]
        drift = None
        if len(segment) >= 2 and segment[0].get("raw_units") == segment[-1].get("raw_units"):
            drift = _change(segment[0], segment[-1], sigmas, floor_percent)
        merged, merged_logs = (None, 0)
        if merge is not None and segment:
            merged, merged_logs = merged_calibration(segment, merge, source=f"{vehicle} instance {instance}")
        out.append(
            CompassHealth(
                vehicle=vehicle,
                instance=instance,
                compass=next((row.get("compass") for row in reversed(ordered) if row.get("compass")), None),
                logs=len(ordered),
                failed=sum(1 for row in ordered if row.get("error")),
                steps=tuple(steps),
                status=_status(ordered, steps, drift),
                since=(segment[0].get("name") if segment else None),
                drift_percent=None if drift is None else drift.offset_percent,
                radius_drift_percent=None if drift is None else drift.radius_percent,
                latest=good[-1] if good else ordered[-1],
                merged=merged,
                merged_logs=merged_logs,
            )
        )
    return out


def _filled(values: Any) -> bool:
    return values is not None and len(values) > 0


def merged_calibration(
    rows: Sequence[Mapping[str, Any]], settings: Settings, *, source: str = "merged logs"
) -> tuple[Result | None, int]:
    """One calibration from the merged moments of ``rows`` (each with ``moments`` and
    ``samples``), assessed on their thinned samples; ``(None, 0)`` when no row has moments.

    The fit is :func:`rumbo.pipeline.calibrate` given the merged moments, so it is the fit
    of every sample of every log; ``settings`` must be a plain fit (a model of the table).
    """
    if not settings.plain:
        raise InputError(
            "--merge fits the merged moments of a vehicle's logs, which only a plain fit can: --method sphere, "
            "diagonal or ellipsoid, without --robust, --reject, --align or --uncertainty bootstrap"
        )
    usable = [row for row in rows if _filled(row.get("moments")) and _filled(row.get("samples"))]
    if not usable:
        return None, 0
    units = {row.get("raw_units") for row in usable}
    if len(units) > 1:
        raise InputError(f"{source}: the logs hold the magnetometer in different units ({', '.join(map(str, units))})")
    moments = merge_moments([unpack_moments(row["moments"]) for row in usable])
    samples = np.vstack([np.asarray(row["samples"], dtype=float).reshape(-1, 3) for row in usable])
    accelerometer = None
    if all(_filled(row.get("samples_accelerometer")) for row in usable):
        accelerometer = np.vstack(
            [np.asarray(row["samples_accelerometer"], dtype=float).reshape(-1, 3) for row in usable]
        )
    log = SensorLog(samples, accelerometer=accelerometer, magnetometer_units=units.pop() or "counts", source=source)
    result = calibrate(log, settings, moments=moments)
    note = (
        f"fitted from the moments of all {int(moments.count):,} samples of {len(usable)} logs; quality and trust "
        f"checks use {len(samples):,} of them kept in the batch's rows"
    )
    return dataclasses.replace(result, notes=(*result.notes, note)), len(usable)
