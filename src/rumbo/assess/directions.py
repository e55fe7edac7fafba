"""Which field directions a recording never visited, and which way to turn the board.

An ellipsoid fit sees the sensor only where the field pointed: a direction of the body
(FRD: x nose, y right, z down) that the field never took is where the fit extrapolates.
There is one rule (:func:`unvisited`), on the cells the coverage counts
(:class:`rumbo.assess.coverage.SphereCells`): each cell belongs to the body direction
nearest its centre (six faces of a cube, 16 to 18 cells each), and a direction is missing
when fewer than :data:`VISITED_SHARE` of its cells hold a sample — the coverage's own
"poor" limit, so a coverage graded poor always names where it is short (the coverage is
the cells' average over the six). :func:`missing_directions` applies it to the calibrated
field's directions and says, for each missing one, which way to turn the board: point
that part of it along the Earth's field — toward magnetic north, tipped down by the site's
inclination (up in the southern hemisphere).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validate import as_vectors
from .coverage import DEFAULT_CELLS, SphereCells
from .grading import LIMITS

__all__ = [
    "BodyDirection",
    "BODY_DIRECTIONS",
    "MissingDirection",
    "unvisited",
    "missing_directions",
    "unvisited_cells",
    "direction_cells",
    "VISITED_SHARE",
]

#: A direction counts as visited when at least this share of its coverage cells hold a sample
#: (the coverage's "poor" limit).
VISITED_SHARE = LIMITS["coverage_fraction"].poor


@dataclasses.dataclass(frozen=True)
class BodyDirection:
    """A body axis direction (FRD) and the part of the board that faces along it."""

    name: str
    axis: tuple[float, float, float]
    part: str


#: The six body axis directions, in the order they are reported.
BODY_DIRECTIONS = (
    BodyDirection("+x", (1.0, 0.0, 0.0), "nose"),
    BodyDirection("-x", (-1.0, 0.0, 0.0), "tail"),
    BodyDirection("+y", (0.0, 1.0, 0.0), "right side"),
    BodyDirection("-y", (0.0, -1.0, 0.0), "left side"),
    BodyDirection("+z", (0.0, 0.0, 1.0), "underside"),
    BodyDirection("-z", (0.0, 0.0, -1.0), "top"),
)


@dataclasses.dataclass(frozen=True)
class MissingDirection:
    """A field direction the recording never visited, in words, with what to do."""

    direction: BodyDirection
    advice: str

    @property
    def words(self) -> str:
        """E.g. ``"the field along the nose (+x)"``."""
        return f"the field along the {self.direction.part} ({self.direction.name})"


def direction_cells(cells: SphereCells | None = None) -> np.ndarray:
    """For each cell of ``cells`` (default :data:`~rumbo.assess.coverage.DEFAULT_CELLS`), the
    index in :data:`BODY_DIRECTIONS` of the direction nearest its centre.

    Examples
    --------
    >>> np.bincount(direction_cells()).tolist()
    [16, 16, 16, 16, 18, 18]
    """
    centres = (SphereCells(DEFAULT_CELLS) if cells is None else cells).centres()
    return np.argmax(centres @ np.array([d.axis for d in BODY_DIRECTIONS]).T, axis=1)


def unvisited_cells(counts: Any) -> tuple[BodyDirection, ...]:
    """The body directions fewer than :data:`VISITED_SHARE` of whose cells hold a sample, for
    ``counts``, the samples in each coverage cell (``Quality.coverage_counts``)."""
    counts = np.asarray(counts)
    owner = direction_cells(SphereCells(counts.size))
    share = np.bincount(owner, weights=counts > 0, minlength=6) / np.bincount(owner, minlength=6)
    return tuple(d for d, visited in zip(BODY_DIRECTIONS, share) if visited < VISITED_SHARE)


def unvisited(vectors: Any) -> tuple[BodyDirection, ...]:
    """The body directions ``vectors`` (N×3, any length) leave short of samples: fewer than
    :data:`VISITED_SHARE` of the coverage cells nearest each hold one.

    Examples
    --------
    >>> u = np.random.default_rng(0).normal(size=(3000, 3))
    >>> unvisited(u)
    ()
    >>> [d.name for d in unvisited(u[u[:, 0] < 0.2])]      # never out of the nose
    ['+x']
    """
    x = as_vectors(vectors, "vectors")
    return unvisited_cells(SphereCells(DEFAULT_CELLS).occupancy(x))


def _advice(direction: BodyDirection, inclination_deg: float | None) -> str:
    if inclination_deg is None:
        along = "toward magnetic north, tipped down by the local dip angle (up in the southern hemisphere)"
    else:
        tip = "down" if inclination_deg >= 0 else "up"
        along = f"toward magnetic north, tipped {tip} {abs(inclination_deg):.0f}° (the dip here)"
    return f"point the board's {direction.part} along the Earth's field — {along} — and turn slowly about it while recording"


def missing_directions(
    calibrated: Any, *, inclination_deg: float | None = None, counts: Any = None
) -> tuple[MissingDirection, ...]:
    """The field directions calibrated samples (body frame, any scale) left short, with advice.

    ``counts``, the samples in each coverage cell when they are already counted
    (``Quality.coverage_counts``), is used instead of counting ``calibrated`` again.

    ``inclination_deg``, the site's dip (measured with the accelerometer, or from the World
    Magnetic Model), makes the advice say how far to tip the board.

    Examples
    --------
    >>> u = np.random.default_rng(0).normal(size=(3000, 3))
    >>> u /= np.linalg.norm(u, axis=1, keepdims=True)
    >>> (gap,) = missing_directions(u[u[:, 2] > -0.3], inclination_deg=-35.0)
    >>> gap.words
    'the field along the top (-z)'
    >>> print(gap.advice)
    point the board's top along the Earth's field — toward magnetic north, tipped up 35° (the dip here) — and turn slowly about it while recording
    """
    directions = unvisited(calibrated) if counts is None else unvisited_cells(counts)
    return tuple(MissingDirection(d, _advice(d, inclination_deg)) for d in directions)
