"""Which field directions a recording never visited, and which way to turn the board.

An ellipsoid fit sees the sensor only where the field pointed: a direction of the body
(FRD: x nose, y right, z down) that the field never took is where the fit extrapolates.
There is one rule (:func:`unvisited`): a body direction is visited when at least
:data:`VISITS` samples lie within :data:`CONE_DEG` of it. :func:`missing_directions`
applies it to the calibrated field's directions and says, for each missing one, which way
to turn the board: point that part of it along the Earth's field — toward magnetic north,
tipped down by the site's inclination (up in the southern hemisphere).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._validate import as_vectors

__all__ = [
    "BodyDirection",
    "BODY_DIRECTIONS",
    "MissingDirection",
    "unvisited",
    "missing_directions",
    "VISITS",
    "CONE_DEG",
]

#: A direction counts as visited when this many samples lie within :data:`CONE_DEG` of it.
VISITS = 3
#: Half-angle of the cone around a direction, in degrees.
CONE_DEG = 45.0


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


def unvisited(vectors: Any) -> tuple[BodyDirection, ...]:
    """The body directions that fewer than :data:`VISITS` of ``vectors`` (N×3, any length)
    lie within :data:`CONE_DEG` of.

    Examples
    --------
    >>> u = np.random.default_rng(0).normal(size=(3000, 3))
    >>> unvisited(u)
    ()
    >>> [d.name for d in unvisited(u[u[:, 0] < 0.2])]      # never out of the nose
    ['+x']
    """
    x = as_vectors(vectors, "vectors")
    length = np.linalg.norm(x, axis=1)
    unit = x[length > 0] / length[length > 0, None]
    cone = math.cos(math.radians(CONE_DEG))
    return tuple(d for d in BODY_DIRECTIONS if np.count_nonzero(unit @ np.asarray(d.axis) > cone) < VISITS)


def _advice(direction: BodyDirection, inclination_deg: float | None) -> str:
    if inclination_deg is None:
        along = "toward magnetic north, tipped down by the local dip angle (up in the southern hemisphere)"
    else:
        tip = "down" if inclination_deg >= 0 else "up"
        along = f"toward magnetic north, tipped {tip} {abs(inclination_deg):.0f}° (the dip here)"
    return f"point the board's {direction.part} along the Earth's field — {along} — and turn slowly about it while recording"


def missing_directions(calibrated: Any, *, inclination_deg: float | None = None) -> tuple[MissingDirection, ...]:
    """The field directions calibrated samples (body frame, any scale) never took, with advice.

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
    return tuple(MissingDirection(d, _advice(d, inclination_deg)) for d in unvisited(calibrated))
