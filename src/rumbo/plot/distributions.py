"""How the calibrated samples are spread: radius errors and coverage of the sphere."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import as_vectors
from ..assess.coverage import DEFAULT_CELLS, SphereCells
from ..model import Calibration
from ._figure import MAX_POINTS, new_axes, subsample

__all__ = ["radius_error_histogram", "coverage_map", "cell_rectangles"]


def radius_error_histogram(raw: Any, calibration: Calibration, ax: Any = None, *, bins: int = 40) -> Any:
    """Histogram of the calibrated field magnitude error ``|c| / F - 1``, in percent.

    Every sample is counted (the bar heights add up to N). Dashed lines mark the mean and
    the mean ± one standard deviation.

    Examples
    --------
    >>> cal = Calibration(np.zeros(3), np.eye(3))
    >>> ax = radius_error_histogram([[1.0, 0, 0], [0, 1.01, 0], [0, 0, 0.99]], cal, bins=3)
    >>> float(sum(patch.get_height() for patch in ax.patches))
    3.0
    """
    calibrated = calibration.apply(raw) / calibration.field_strength
    error = 100.0 * (np.linalg.norm(calibrated, axis=1) - 1.0)
    ax = new_axes(ax)
    ax.hist(error, bins=bins, color="tab:blue", alpha=0.8, label=f"{len(error)} samples")
    mean, std = float(error.mean()), float(error.std())
    ax.axvline(mean, color="black", linestyle="--", linewidth=1, label=f"mean {mean:+.2f} %", gid="mean")
    for edge in (mean - std, mean + std):
        ax.axvline(edge, color="gray", linestyle=":", linewidth=1, gid="std")
    ax.set_xlabel("field magnitude error |c| − 1 [% of the field]")
    ax.set_ylabel("samples")
    ax.set_title(f"Radius error: standard deviation {std:.2f} %")
    ax.legend(fontsize="small")
    return ax


def cell_rectangles(cells: SphereCells) -> list[tuple[float, float, float, float]]:
    """Each cell of ``cells`` as ``(azimuth_start_deg, z_low, width_deg, height)``.

    In (azimuth, z) coordinates — Lambert's cylindrical equal-area map — the zonal
    partition's cells are rectangles of equal area, in the order of
    :meth:`~rumbo.assess.coverage.SphereCells.index`.

    Examples
    --------
    >>> rectangles = cell_rectangles(SphereCells(100))
    >>> len(rectangles), round(sum(w * h for _, _, w, h in rectangles), 9)
    (100, 720.0)
    """
    rectangles = []
    for zone, count in enumerate(cells.counts):
        top, bottom = float(cells.boundaries[zone]), float(cells.boundaries[zone + 1])
        width = 360.0 / count
        rectangles += [(sector * width, bottom, width, top - bottom) for sector in range(count)]
    return rectangles


def coverage_map(
    directions: Any,
    ax: Any = None,
    *,
    cells: int = DEFAULT_CELLS,
    max_points: int | None = MAX_POINTS,
    counts: Any = None,
) -> Any:
    """Equal-area map of the sphere of field directions, empty cells marked.

    ``directions`` are calibrated samples (any length) in sensor axes. The map is
    Lambert's cylindrical equal-area projection: azimuth ``atan2(y, x)`` across, the
    direction's ``z`` component up, so every cell of the :class:`~rumbo.assess.coverage.SphereCells`
    partition is a rectangle of the same area. Cells holding samples are shaded by their
    count; empty cells are hatched red. The title gives the coverage percentage.
    ``counts``, the samples in each cell as the quality counted them
    (``Quality.coverage_counts``), shades the cells and gives the title instead of
    counting ``directions`` again, so the map says the coverage the numbers say.

    Examples
    --------
    >>> ax = coverage_map(np.tile([0.0, 0.0, 1.0], (10, 1)))
    >>> ax.get_title()
    'Coverage: 1% of 100 equal-area cells'
    """
    vectors = as_vectors(directions, "directions")
    if counts is None:
        partition = SphereCells(cells)
        occupancy = partition.occupancy(vectors)
    else:
        occupancy = np.asarray(counts)
        partition = SphereCells(occupancy.size)
    ax = new_axes(ax, size=(6.5, 3.6))
    from matplotlib import colormaps
    from matplotlib.patches import Rectangle

    colours = colormaps["Blues"]
    peak = max(int(occupancy.max()), 1)
    for (left, bottom, width, height), count in zip(cell_rectangles(partition), occupancy):
        if count:
            patch = Rectangle(
                (left, bottom),
                width,
                height,
                facecolor=colours(0.25 + 0.75 * np.sqrt(count / peak)),
                edgecolor="white",
                linewidth=0.5,
                gid="cell-filled",
            )
        else:
            patch = Rectangle(
                (left, bottom),
                width,
                height,
                facecolor="#fde0dd",
                edgecolor="tab:red",
                hatch="xx",
                linewidth=0.5,
                gid="cell-empty",
            )
        ax.add_patch(patch)
    shown = subsample(vectors, max_points)
    unit = shown / np.linalg.norm(shown, axis=1, keepdims=True)
    azimuth = np.degrees(np.mod(np.arctan2(unit[:, 1], unit[:, 0]), 2 * np.pi))
    points = ax.scatter(azimuth, unit[:, 2], s=1.5, color="black", alpha=0.4, linewidths=0, label="samples")
    points.set_gid("samples")
    fraction = np.count_nonzero(occupancy) / partition.n
    ax.set_xlim(0.0, 360.0)
    ax.set_ylim(-1.0, 1.0)
    ax.set_xticks([0, 90, 180, 270, 360], ["+x", "+y", "−x", "−y", "+x"])
    ax.set_yticks([-1, 0, 1], ["−z", "0", "+z"])
    ax.set_xlabel("azimuth of the field in the sensor's x–y plane")
    ax.set_ylabel("z of the field direction\n(+z: out of the underside)")
    ax.set_title(f"Coverage: {fraction:.0%} of {partition.n} equal-area cells")
    return ax
