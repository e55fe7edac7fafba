"""Plots against a reference orientation: heading errors and per-pose field errors.

They take plain arrays, so any heading source can be checked (``rumbo.orientation.heading``, an
autopilot's log, another tool).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..conventions import wrap180
from ..errors import InputError
from ._figure import new_axes

__all__ = ["heading_error", "heading_error_vs_tilt", "pose_field_error"]


def _arrays(name_values: Sequence[tuple[str, Any]]) -> list[np.ndarray]:
    arrays = [np.array(values, dtype=float, copy=True).reshape(-1) for _, values in name_values]
    sizes = {array.size for array in arrays}
    if len(sizes) != 1:
        described = ", ".join(f"{name} has {array.size}" for (name, _), array in zip(name_values, arrays))
        raise InputError(f"the heading arrays must have the same length; {described}")
    if arrays[0].size == 0:
        raise InputError("the heading arrays are empty; give at least one sample")
    return arrays


def _errors_title(error: np.ndarray) -> str:
    valid = error[np.isfinite(error)]
    if valid.size == 0:
        return "Heading error: no valid heading"
    text = f"Heading error: mean {valid.mean():+.2f}°, std {valid.std(ddof=1) if valid.size > 1 else 0.0:.2f}°"
    dropped = error.size - valid.size
    return text + (f" ({dropped} undefined left out)" if dropped else "")


def heading_error(reference_deg: Any, measured_deg: Any, ax: Any = None) -> Any:
    """Heading error (measured − reference, wrapped to ±180°) against the reference heading.

    A constant error is a declination or mounting offset; a sine over one turn is a
    hard-iron residue, two periods per turn soft iron. NaN headings are left out and
    counted in the title.

    Examples
    --------
    >>> ax = heading_error([0.0, 90.0, 180.0, 270.0], [1.0, 91.0, 181.0, float("nan")])
    >>> ax.get_title()
    'Heading error: mean +1.00°, std 0.00° (1 undefined left out)'
    """
    reference, measured = _arrays([("reference_deg", reference_deg), ("measured_deg", measured_deg)])
    error = wrap180(np.asarray(measured, dtype=float) - np.asarray(reference, dtype=float))
    valid = np.isfinite(error)
    ax = new_axes(ax, size=(6.0, 3.4))
    points = ax.scatter(np.mod(reference[valid], 360.0), error[valid], s=8, color="tab:purple", linewidths=0)
    points.set_gid("samples")
    ax.axhline(0.0, color="gray", linewidth=0.8)
    ax.set_xlim(0.0, 360.0)
    ax.set_xticks(range(0, 361, 45))
    ax.set_xlabel("reference heading [deg]")
    ax.set_ylabel("heading error [deg]")
    ax.set_title(_errors_title(error))
    return ax


def heading_error_vs_tilt(tilt_deg: Any, reference_deg: Any, measured_deg: Any, ax: Any = None) -> Any:
    """Heading error against the tilt of the sensor (angle between its z axis and down).

    Errors that grow with tilt point at the vertical field component: an offset or scale
    error in z, or a wrong tilt (an accelerometer read while moving).

    Examples
    --------
    >>> ax = heading_error_vs_tilt([0.0, 30.0], [10.0, 20.0], [12.0, 16.0])
    >>> ax.get_xlabel()
    'tilt [deg]'
    """
    tilt, reference, measured = _arrays(
        [("tilt_deg", tilt_deg), ("reference_deg", reference_deg), ("measured_deg", measured_deg)]
    )
    error = wrap180(np.asarray(measured, dtype=float) - np.asarray(reference, dtype=float))
    valid = np.isfinite(error) & np.isfinite(tilt)
    ax = new_axes(ax, size=(6.0, 3.4))
    points = ax.scatter(tilt[valid], error[valid], s=8, color="tab:purple", linewidths=0)
    points.set_gid("samples")
    ax.axhline(0.0, color="gray", linewidth=0.8)
    largest = float(np.nanmax(tilt)) if np.isfinite(tilt).any() else 0.0
    ax.set_xlim(0.0, 1.03 * max(90.0, largest))  # a little room so samples at the limit show
    ax.set_xlabel("tilt [deg]")
    ax.set_ylabel("heading error [deg]")
    ax.set_title(_errors_title(error))
    return ax


def pose_field_error(
    direction_error_deg: Any,
    magnitude_error_percent: Any = None,
    ax: Any = None,
    *,
    labels: Sequence[str] | None = None,
) -> Any:
    """Per-pose field error of a known-orientation run: one bar per pose.

    Bars give the angle between the calibrated field and the field expected in that pose
    (degrees, left axis); dots, when given, the magnitude error in percent (right axis).

    Examples
    --------
    >>> ax = pose_field_error([1.0, 2.5, 0.5], [0.1, -0.3, 0.2])
    >>> len(ax.patches)
    3
    """
    direction = np.array(direction_error_deg, dtype=float, copy=True).reshape(-1)
    if direction.size == 0:
        raise InputError("direction_error_deg is empty; give one value per pose")
    if labels is None:
        labels = [str(i + 1) for i in range(direction.size)]
    if len(labels) != direction.size:
        raise InputError(f"labels has {len(labels)} entries for {direction.size} poses; give one per pose")
    ax = new_axes(ax, size=(6.5, 3.4))
    positions = np.arange(direction.size)
    bars = ax.bar(positions, direction, color="tab:orange", label="direction error")
    for bar in bars:
        bar.set_gid("direction-error")
    ax.set_xticks(positions, list(labels), fontsize="small")
    ax.set_xlabel("pose")
    ax.set_ylabel("direction error [deg]")
    if magnitude_error_percent is not None:
        magnitude = np.array(magnitude_error_percent, dtype=float, copy=True).reshape(-1)
        if magnitude.size != direction.size:
            raise InputError(
                f"magnitude_error_percent has {magnitude.size} values for {direction.size} poses; give one per pose"
            )
        right = ax.twinx()
        dots = right.plot(positions, magnitude, "o", color="tab:blue", label="magnitude error")[0]
        dots.set_gid("magnitude-error")
        right.axhline(0.0, color="tab:blue", linewidth=0.5, alpha=0.5)
        right.set_ylabel("magnitude error [%]", color="tab:blue")
    worst = int(np.nanargmax(direction)) if np.isfinite(direction).any() else 0
    ax.set_title(f"Field error per pose: worst {direction[worst]:.2f}° at pose {labels[worst]}")
    return ax
