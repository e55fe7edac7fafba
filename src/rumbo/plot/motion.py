"""Heading error over time against a reference orientation, one line per estimate (a fusion filter
or the per-sample heading, on the raw or the calibrated field)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InputError
from ._figure import new_axes

__all__ = ["heading_error_over_time", "MAX_LINE_SAMPLES", "WINDOWS", "LINEAR_LIMIT_DEG"]

#: Errors within this many degrees are drawn on a linear scale.
LINEAR_LIMIT_DEG = 5.0

#: Up to this many samples an estimate is drawn as its line, sample by sample; a longer log's
#: line would fill the plot's width with a solid block of its noise.
MAX_LINE_SAMPLES = 1500

#: A longer log is cut into this many windows of consecutive samples, and each estimate is drawn
#: as its median per window with the band from its 5th to its 95th percentile.
WINDOWS = 150


def heading_error_over_time(time_s: Any, errors_deg: Mapping[str, Any], ax: Any = None) -> Any:
    """Signed heading error (degrees) of each named estimate against time (seconds); NaN samples are gaps.

    Up to :data:`MAX_LINE_SAMPLES` samples each estimate is a line; a longer log is cut into
    :data:`WINDOWS` windows of consecutive samples and each estimate drawn as its median per
    window (a line) over the band of its 5 % to 95 % percentiles, so that a noisy per-sample
    heading beside a fused one stays readable at any length. When an error exceeds
    :data:`LINEAR_LIMIT_DEG` the axis is linear only within it and logarithmic beyond (a
    per-sample heading tens of degrees off beside a fused one within a degree: both stay readable).

    Examples
    --------
    >>> t = np.arange(100) / 10.0
    >>> ax = heading_error_over_time(t, {"vqf, calibrated": 0.5 * np.sin(t), "none, raw": 3 * np.cos(t)})
    >>> [line.get_label() for line in ax.get_lines()][:2], ax.get_xlabel()
    (['vqf, calibrated (RMS 0.34°)', 'none, raw (RMS 2.17°)'], 'time [s]')
    >>> t = np.arange(50_000) / 100.0
    >>> ax = heading_error_over_time(t, {"none, raw": np.random.default_rng(0).normal(0.0, 5.0, t.size)})
    >>> len(ax.get_lines()[0].get_xdata()), ax.get_title().splitlines()[1]
    (150, 'lines: the median in windows of 3.3 s; bands: 5–95 %')
    """
    time = np.array(time_s, dtype=float, copy=True).reshape(-1)
    if not errors_deg:
        raise InputError("give at least one estimate's heading errors")
    created = ax is None
    ax = new_axes(ax, size=(7.0, 4.4))
    windowed = time.size > MAX_LINE_SAMPLES
    if windowed:
        windows = np.array_split(np.arange(time.size), WINDOWS)
        centres = np.array(
            [np.nanmedian(time[index]) if np.isfinite(time[index]).any() else np.nan for index in windows]
        )
        spans = np.array(
            [np.nanmax(time[index]) - np.nanmin(time[index]) for index in windows if np.isfinite(time[index]).any()]
        )
        per = (
            f"lines: the median in windows of {_seconds(float(np.median(spans)) if spans.size else 0.0)}; bands: 5–95 %"
        )
    largest = 0.0
    for number, (name, values) in enumerate(errors_deg.items()):
        error = np.array(values, dtype=float, copy=True).reshape(-1)
        if error.size != time.size:
            raise InputError(f"{name} has {error.size} heading errors for {time.size} times; give one per sample")
        known = error[np.isfinite(error)]
        rms = float(np.sqrt(np.mean(known**2))) if known.size else float("nan")
        largest = max(largest, float(np.abs(known).max(initial=0.0)))
        colour = f"C{number % 10}"
        if not windowed:
            (line,) = ax.plot(time, error, linewidth=0.8, color=colour, label=f"{name} (RMS {rms:.2f}°)")
        else:
            low, middle, high = _percentiles(error, windows)
            ax.fill_between(centres, low, high, color=colour, alpha=0.18, linewidth=0, zorder=1)
            (line,) = ax.plot(centres, middle, linewidth=1.4, color=colour, label=f"{name} (RMS {rms:.2f}°)", zorder=3)
        line.set_gid(name)
    ax.axhline(0.0, color="gray", linewidth=0.8, zorder=2)
    if largest > LINEAR_LIMIT_DEG:
        from matplotlib.ticker import FuncFormatter

        ax.set_yscale("symlog", linthresh=LINEAR_LIMIT_DEG)
        ax.yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))  # 10, not 10^1
    ax.set_xlabel("time [s]")
    ax.set_ylabel("heading error [deg]")
    title = "Heading error against the reference orientation (offset removed)"
    ax.set_title(f"{title}\n{per}" if windowed else title, fontsize="medium")
    if created:  # the legend below the plot, where it hides none of it
        ax.figure.subplots_adjust(left=0.12, right=0.96, bottom=0.27, top=0.88)
        ax.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, frameon=False)
    else:
        ax.legend(fontsize="small", loc="upper right")
    return ax


def _percentiles(error: np.ndarray, windows: list[np.ndarray]) -> np.ndarray:
    """The 5th, 50th and 95th percentiles of ``error`` in each window (NaN where it has none)."""
    rows = np.full((3, len(windows)), np.nan)
    for k, index in enumerate(windows):
        known = error[index]
        known = known[np.isfinite(known)]
        if known.size:
            rows[:, k] = np.percentile(known, [5.0, 50.0, 95.0])
    return rows


def _seconds(span: float) -> str:
    """A window's length for the legend: ``2 s``, ``0.5 s``, ``3 min``."""
    if span >= 120.0:
        return f"{span / 60.0:.2g} min"
    return f"{span:.2g} s"
