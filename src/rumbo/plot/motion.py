"""Heading error over time against a reference orientation, one line per estimate (a fusion filter
or the per-sample heading, on the raw or the calibrated field)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InputError
from ._figure import new_axes

__all__ = ["heading_error_over_time", "MAX_LINE_POINTS", "LINEAR_LIMIT_DEG"]

#: Errors within this many degrees are drawn on a linear scale.
LINEAR_LIMIT_DEG = 5.0

#: Each line is thinned to at most this many points (every k-th sample): enough for a page's width.
MAX_LINE_POINTS = 4000


def heading_error_over_time(time_s: Any, errors_deg: Mapping[str, Any], ax: Any = None) -> Any:
    """Signed heading error (degrees) of each named estimate against time (seconds); NaN samples are gaps.

    When an error exceeds :data:`LINEAR_LIMIT_DEG` the axis is linear only within it and
    logarithmic beyond (a per-sample heading tens of degrees off beside a fused one within a
    degree: both stay readable).

    Examples
    --------
    >>> t = np.arange(100) / 10.0
    >>> ax = heading_error_over_time(t, {"vqf, calibrated": 0.5 * np.sin(t), "none, raw": 3 * np.cos(t)})
    >>> [line.get_label() for line in ax.get_lines()][:2], ax.get_xlabel()
    (['vqf, calibrated (RMS 0.34°)', 'none, raw (RMS 2.17°)'], 'time [s]')
    """
    time = np.array(time_s, dtype=float, copy=True).reshape(-1)
    if not errors_deg:
        raise InputError("give at least one estimate's heading errors")
    ax = new_axes(ax, size=(7.0, 3.4))
    step = max(1, int(np.ceil(time.size / MAX_LINE_POINTS)))
    largest = 0.0
    for name, values in errors_deg.items():
        error = np.array(values, dtype=float, copy=True).reshape(-1)
        if error.size != time.size:
            raise InputError(f"{name} has {error.size} heading errors for {time.size} times; give one per sample")
        known = error[np.isfinite(error)]
        rms = float(np.sqrt(np.mean(known**2))) if known.size else float("nan")
        largest = max(largest, float(np.abs(known).max(initial=0.0)))
        (line,) = ax.plot(time[::step], error[::step], linewidth=0.8, label=f"{name} (RMS {rms:.2f}°)")
        line.set_gid(name)
    ax.axhline(0.0, color="gray", linewidth=0.8)
    if largest > LINEAR_LIMIT_DEG:
        ax.set_yscale("symlog", linthresh=LINEAR_LIMIT_DEG)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("heading error [deg]")
    ax.set_title("Heading error against the reference orientation (offset removed)")
    ax.legend(fontsize="small", loc="upper right")
    return ax
