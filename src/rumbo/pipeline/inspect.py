"""What a log holds and how it was read: ``rumbo inspect`` and the report's first section.

:func:`inspect_log` puts together the reader's decisions (:attr:`rumbo.io.SensorLog.reading`:
the format and why, which column is which sensor, units, body frame, each with the option
that would change it) and what the samples themselves say: the rate and its jitter, gaps,
time order, repeated samples, the sensors present, and each sensor's size against what it
should be — the World Magnetic Model's field at the log's place and date when the log
records them, else the range of the Earth's field at its surface; 1 g for the accelerometer.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..conventions import FIELD_UNITS, STANDARD_GRAVITY, unit_scale
from ..errors import InputError
from ..io import ACCELEROMETER_UNITS, SensorLog
from ..io.frames import TEXT_FORMATS
from .flight_log import field_of_log
from .settings import Settings

__all__ = ["LogInspection", "inspect_log", "EARTH_FIELD_RANGE_UT", "GAP_FACTOR"]

#: The Earth's field at its surface, µT: about 22 in the South Atlantic Anomaly to 67 near the
#: magnetic poles (WMM 2025's extremes), widened by 10 % for local anomalies and sensor scale.
EARTH_FIELD_RANGE_UT = (20.0, 74.0)
#: A step between samples longer than this many times the median step is a gap.
GAP_FACTOR = 3.0
#: A measured size within this fraction of the expected one is "as expected".
SIZE_TOLERANCE = 0.15
#: The accelerometer's median size at these values looks like g, m/s², mg (±15 %).
_ACCELERATION_UNITS = ((1.0, "g"), (STANDARD_GRAVITY, "m/s2"), (1000.0, "mg"))


@dataclasses.dataclass(frozen=True, eq=False)
class LogInspection:
    """What :func:`inspect_log` found.

    Attributes
    ----------
    source : str
        The log.
    reading : dict
        The reader's decisions (:attr:`rumbo.io.SensorLog.reading`).
    samples : dict
        ``n``, and with sample times ``duration_s``, ``rate_hz``, ``jitter_percent`` (the
        steps' standard deviation over their median), ``gaps`` and ``longest_gap_s``,
        ``backward_steps``; ``repeated_percent`` (samples equal to the one before).
    sensors : dict
        Each sensor present → what was measured of it and the verdict on its size.
    notes : tuple of str
        What the reader noted.
    """

    source: str
    reading: dict[str, str]
    samples: dict[str, Any]
    sensors: dict[str, dict[str, Any]]
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (``rumbo inspect --json``)."""
        return {
            "source": self.source,
            "reading": dict(self.reading),
            "samples": dict(self.samples),
            "sensors": {name: dict(values) for name, values in self.sensors.items()},
            "notes": list(self.notes),
        }

    def rows(self) -> list[tuple[str, str]]:
        """(label, text) rows, the same for the terminal and the report: each decision with
        how it was made and the option that changes it."""
        reading = self.reading
        rows = []
        text_log = reading.get("format") in TEXT_FORMATS  # --body-frame applies to text logs only
        for key, label, option in _DECISIONS:
            if key not in reading:
                continue
            value = reading[key].upper() if key == "body_frame" else reading[key]
            by = reading.get(f"{key}_by")
            shown = option if option and (key not in ("body_frame", "accelerometer_units") or text_log) else ""
            rows.append((label, value + (f" ({by})" if by else "") + (f" [{shown}]" if shown else "")))
        rows.append(("samples", _samples_text(self.samples)))
        for name, values in self.sensors.items():
            rows.append((name, values["text"]))
        rows += [("note", note) for note in self.notes]
        return rows


#: The reader's decisions shown, in order: key of :attr:`rumbo.io.SensorLog.reading`, label, the
#: option that changes it.
_DECISIONS = (
    ("format", "format", "--format"),
    ("columns", "columns", "--columns ROLE=NAME or ROLE=N"),
    ("delimiter", "delimiter", ""),
    ("header", "header", "--skip-rows N, --header-rows N"),
    ("body_frame", "body frame", "--body-frame"),
    ("magnetometer_units", "field unit", "--units"),
    ("accelerometer_units", "accel. unit", "--accelerometer-units"),
)


def _samples_text(samples: dict[str, Any]) -> str:
    parts = [f"{samples['n']}"]
    if "rate_hz" not in samples:
        return f"{samples['n']}, no sample times; repeated samples {samples['repeated_percent']:.1f} %"
    parts.append(f"over {samples['duration_s']:.2f} s at {samples['rate_hz']:.4g} Hz")
    parts.append(f"jitter {samples['jitter_percent']:.1f} %")
    gaps = samples["gaps"]
    parts.append(
        f"{gaps} gap{'s' if gaps != 1 else ''} (longest {samples['longest_gap_s']:.3g} s)" if gaps else "no gaps"
    )
    backward = samples["backward_steps"]
    parts.append(f"time goes back or stands {backward} times" if backward else "times increase")
    parts.append(f"repeated samples {samples['repeated_percent']:.1f} %")
    return ", ".join(parts[:2]) + "; " + "; ".join(parts[2:])


def _timing(time: np.ndarray) -> dict[str, Any]:
    steps = np.diff(np.asarray(time, dtype=float))
    forward = steps[np.isfinite(steps) & (steps > 0)]
    if forward.size == 0:
        return {"backward_steps": int(np.count_nonzero(~(steps > 0)))}
    median = float(np.median(forward))
    gaps = forward[forward > GAP_FACTOR * median]
    return {
        "duration_s": float(np.nanmax(time) - np.nanmin(time)),
        "rate_hz": 1.0 / median,
        "jitter_percent": float(100.0 * np.std(forward) / median),
        "gaps": int(gaps.size),
        "longest_gap_s": float(gaps.max()) if gaps.size else 0.0,
        "backward_steps": int(np.count_nonzero(~(steps > 0))),
    }


def _median_size(vectors: np.ndarray) -> float:
    sizes = np.linalg.norm(np.asarray(vectors, dtype=float), axis=1)
    sizes = sizes[np.isfinite(sizes)]
    return float(np.median(sizes)) if sizes.size else float("nan")


def _field_expected(log: SensorLog) -> tuple[float | None, str]:
    """The field's expected size in µT and where it comes from."""
    try:
        field, _ = field_of_log(log, Settings(), "inspect")
    except (InputError, ValueError):
        return None, "the Earth's field, 20-74 uT at its surface (the log records no place and date for the WMM)"
    total = float(np.linalg.norm(field.ned)) * unit_scale(field.units, "uT")
    return total, f"the WMM's {total:.1f} uT at the log's place and date"


def _magnetometer(log: SensorLog) -> dict[str, Any]:
    size = _median_size(log.magnetometer)
    units = log.magnetometer_units
    per_count = None
    if units in FIELD_UNITS:
        size_ut = size * unit_scale(units, "uT")
    elif log.magnetometer_sensitivity is not None:
        per_count = log.magnetometer_sensitivity
        size_ut = size * per_count.per_count * unit_scale(per_count.units, "uT")
    else:
        size_ut = None
    expected, why = _field_expected(log)
    found = {"units": units, "median_size": size, "median_size_uT": size_ut, "expected_uT": expected}
    measured = f"|m| median {size:.4g} {units}"
    if size_ut is None:
        found["verdict"] = "unit not known"
        fits = [
            unit for unit in ("gauss", "mgauss", "uT", "nT") if _earth_sized(size * unit_scale(unit, "uT"), expected)
        ]
        found["looks_like"] = fits[0] if fits else None
        hint = f"; its size is the Earth's field in {fits[0]} (--units {fits[0]} if it is)" if fits else ""
        found["text"] = f"|m| median {size:.4g} (unit not known), not compared with {why}{hint}"
        return found
    if per_count is not None or units != "uT":
        measured += f" = {size_ut:.1f} uT"
    ok = _earth_sized(size_ut, expected)
    found["verdict"] = "as expected" if ok else "not the Earth's field"
    advice = "" if ok else "; check --units, or iron or magnets near the sensor"
    found["text"] = f"{measured}: {found['verdict']} against {why}{advice}"
    return found


def _earth_sized(size_ut: float, expected_ut: float | None) -> bool:
    """Within :data:`SIZE_TOLERANCE` of the expected field, or in :data:`EARTH_FIELD_RANGE_UT`."""
    if expected_ut is not None:
        return abs(size_ut - expected_ut) <= SIZE_TOLERANCE * expected_ut
    return EARTH_FIELD_RANGE_UT[0] <= size_ut <= EARTH_FIELD_RANGE_UT[1]


def _accelerometer(accelerometer: np.ndarray, units: str) -> dict[str, Any]:
    size = _median_size(accelerometer)
    found: dict[str, Any] = {"units": units, "median_size": size}
    measured = f"|a| median {size:.4g} {units}"
    if units == "g":
        ok = abs(size - 1.0) <= SIZE_TOLERANCE
        found["verdict"] = "as expected" if ok else "not 1 g"
        found["text"] = f"{measured}, {'1 g as expected' if ok else 'not 1 g: check --accelerometer-units'}"
        return found
    looks = [name for value, name in _ACCELERATION_UNITS if abs(size - value) <= SIZE_TOLERANCE * value]
    found["verdict"] = "unit not known"
    found["looks_like"] = looks[0] if looks else None
    if not looks:
        hint = "counts of unknown size (heading: --gravity G)"
    elif looks[0] in ACCELEROMETER_UNITS:
        hint = f"looks like {looks[0]} (--accelerometer-units {looks[0]})"
    else:
        hint = f"looks like {looks[0]} (heading: --gravity 1000)"
    found["text"] = f"|a| median {size:.4g} (unit not known): {hint}"
    return found


def inspect_log(log: SensorLog) -> LogInspection:
    """What ``log`` holds and how it was read (see the module notes).

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> rec = simulate_recording(Magnetometer(noise=0.1), n=500, rate_hz=50.0)
    >>> found = inspect_log(SensorLog(rec.magnetometer, time=rec.time, magnetometer_units="uT", source="sim"))
    >>> round(found.samples["rate_hz"], 6), found.sensors["magnetometer"]["verdict"]
    (50.0, 'as expected')
    """
    samples: dict[str, Any] = {"n": len(log)}
    if log.time is not None and len(log) > 1:
        samples.update(_timing(log.time))
    repeated = np.all(log.magnetometer[1:] == log.magnetometer[:-1], axis=1) if len(log) > 1 else np.zeros(0)
    samples["repeated_percent"] = float(100.0 * repeated.mean()) if repeated.size else 0.0
    sensors: dict[str, dict[str, Any]] = {"magnetometer": _magnetometer(log)}
    if log.accelerometer is not None:
        sensors["accelerometer"] = _accelerometer(log.accelerometer, log.accelerometer_units)
    if log.gyroscope is not None:
        rate = float(np.degrees(np.nanmedian(np.linalg.norm(log.gyroscope, axis=1))))
        sensors["gyroscope"] = {"median_rate_dps": rate, "text": f"|w| median {rate:.3g} deg/s (rad/s in the log)"}
    if log.attitude is not None:
        known = float(100.0 * np.isfinite(log.attitude).all(axis=1).mean())
        kind = "reference" if log.attitude_reference else "the vehicle's estimate"
        sensors["attitude"] = {
            "source": log.attitude_source,
            "reference": log.attitude_reference,
            "text": f"{log.attitude_source or 'quaternions'}, {kind}, known at {known:.0f} % of the samples",
        }
    elif log.reference_attitude is not None:
        sensors["attitude"] = {
            "source": "reference_qw..qz columns",
            "reference": True,
            "text": "reference_qw..qz columns",
        }
    if log.position is not None:
        fixed = float(100.0 * np.isfinite(log.position[:, :2]).all(axis=1).mean())
        when = f", first sample {log.start_utc:%Y-%m-%d %H:%M:%S} UTC" if log.start_utc is not None else ""
        sensors["position"] = {"fix_percent": fixed, "text": f"GNSS fix at {fixed:.0f} % of the samples{when}"}
    for name, values, unit in (("current", log.current, "A"), ("throttle", log.throttle, "")):
        if values is not None:
            known = np.isfinite(values)
            span = f"{np.nanmin(values):.3g} to {np.nanmax(values):.3g} {unit}".rstrip() if known.any() else "unknown"
            sensors[name] = {
                "known_percent": float(100.0 * known.mean()),
                "text": f"{span}, known at {100.0 * known.mean():.0f} %",
            }
    if log.extra:
        names = sorted(log.extra)
        sensors["other columns"] = {"names": names, "text": ", ".join(names)}
    return LogInspection(
        source=log.source, reading=dict(log.reading), samples=samples, sensors=sensors, notes=tuple(log.notes)
    )
