"""What to do when the recording missed directions: which way to turn the sensor.

The coverage map is in sensor axes (body FRD: x nose, y right, z down). A direction the
field never took is filled by pointing that part of the sensor along the Earth's field,
which points to magnetic north and dips down in the northern hemisphere (up in the
southern).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import as_vectors
from ..coverage import DEFAULT_CELLS, SphereCells

__all__ = ["coverage_gaps", "missing_axes", "AXIS_PARTS", "GAP_FRACTION"]

#: Body axis directions and the part of the board that faces along them (FRD).
AXIS_PARTS = {
    "+x": "nose",
    "-x": "tail",
    "+y": "right side",
    "-y": "left side",
    "+z": "underside",
    "-z": "top",
}

#: A direction is reported when at least this fraction of the cells within 45° of it is
#: empty: half the neighbourhood unseen leaves the ellipsoid unconstrained there.
GAP_FRACTION = 0.5

_AXES = {
    "+x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0),
}  # fmt: skip


def _cell_centres(cells: SphereCells) -> np.ndarray:
    """Unit vectors at the middle of each cell (in the partition's index order)."""
    centres = []
    for zone, count in enumerate(cells.counts):
        z = (cells.boundaries[zone] + cells.boundaries[zone + 1]) / 2.0
        if zone in (0, len(cells.counts) - 1):
            z = float(np.sign(z))  # a polar cap is centred on its pole
        ring = np.sqrt(max(0.0, 1.0 - z * z))
        for sector in range(count):
            azimuth = (sector + 0.5) * 2.0 * np.pi / count
            centres.append((ring * np.cos(azimuth), ring * np.sin(azimuth), z))
    return np.array(centres)


def missing_axes(directions: Any, cells: int = DEFAULT_CELLS) -> list[str]:
    """The sensor axis directions (``"+x"`` … ``"-z"``) the field (nearly) never took.

    ``directions`` are calibrated samples in sensor axes.

    Examples
    --------
    >>> u = np.random.default_rng(0).normal(size=(3000, 3))
    >>> missing_axes(u)
    []
    >>> missing_axes(u[u[:, 0] < 0.2])      # the field never pointed out of the nose
    ['+x']
    """
    vectors = as_vectors(directions, "directions")
    partition = SphereCells(cells)
    empty = partition.occupancy(vectors) == 0
    centres = _cell_centres(partition)
    missing = []
    for name, axis in _AXES.items():
        near = centres @ np.array(axis) >= np.cos(np.radians(45.0))
        if near.any() and empty[near].mean() >= GAP_FRACTION:
            missing.append(name)
    return missing


def coverage_gaps(directions: Any, cells: int = DEFAULT_CELLS) -> list[str]:
    """What to do about the missing directions: one instruction, or none when all axes are seen.

    Examples
    --------
    >>> u = np.random.default_rng(0).normal(size=(3000, 3))
    >>> print(coverage_gaps(u[u[:, 0] < 0.2])[0][:72])
    The field never pointed along the sensor's +x axis (its nose): point it
    """
    missing = missing_axes(directions, cells)
    if not missing:
        return []
    named = [f"{name} axis (its {AXIS_PARTS[name]})" for name in missing]
    listed = named[0] if len(named) == 1 else ", ".join(named[:-1]) + " or " + named[-1]
    which = "it" if len(named) == 1 else "each of these in turn"
    return [
        f"The field never pointed along the sensor's {listed}: point {which} along the Earth's field — "
        "toward magnetic north, tipped down by the local dip angle (up in the southern hemisphere) — and "
        "record while turning slowly about that direction"
    ]
