"""Which way to turn the board next: the coverage cells and their gaps in the board's words.

The sphere of field directions (body FRD) is cut into the equal-area cells of
:class:`rumbo.assess.coverage.SphereCells`, the cells the coverage number counts. A gap
is an empty cell; :func:`next_turns` groups the gaps around the 26 directions of the board
— its six faces (nose, tail, right side, left side, underside, top), twelve edges and
eight corners — and names the ones with the most empty cells, each with what to do:
point that part of the board along the Earth's field. Where the field is steep
(|inclination| ≥ 45°) that is "nose down" (or up, in the southern hemisphere); where it
is shallow, "nose toward magnetic north".
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any

import numpy as np

from ..assess.coverage import DEFAULT_CELLS, SphereCells
from ..assess.directions import BODY_DIRECTIONS

__all__ = ["Turn", "cell_centres", "occupancy", "next_turns", "BOARD_DIRECTIONS", "GAP_CONE_DEG"]

#: A gap counts toward a board direction within this angle of its centre.
GAP_CONE_DEG = 60.0


@dataclasses.dataclass(frozen=True)
class BoardDirection:
    """A face, edge or corner of the board: a unit body vector and its name."""

    axis: tuple[float, float, float]
    parts: tuple[str, ...]

    @property
    def name(self) -> str:
        """E.g. ``"nose"``, ``"nose and top"``, ``"nose, right side and top"``."""
        if len(self.parts) == 1:
            return self.parts[0]
        return ", ".join(self.parts[:-1]) + " and " + self.parts[-1]


def _board_directions() -> tuple[BoardDirection, ...]:
    """The 6 faces, 12 edges and 8 corners, from :data:`rumbo.assess.directions.BODY_DIRECTIONS`."""
    pairs = [BODY_DIRECTIONS[i : i + 2] for i in range(0, 6, 2)]  # (+x, -x), (+y, -y), (+z, -z)
    out = []
    for size in (1, 2, 3):
        for axes in itertools.combinations(range(3), size):
            for signs in itertools.product((0, 1), repeat=size):
                chosen = [pairs[axis][sign] for axis, sign in zip(axes, signs)]
                vector = np.sum([d.axis for d in chosen], axis=0)
                vector = vector / np.linalg.norm(vector)
                out.append(BoardDirection(tuple(float(v) for v in vector), tuple(d.part for d in chosen)))
    return tuple(out)


#: The board's faces, edges and corners.
BOARD_DIRECTIONS = _board_directions()


def cell_centres(cells: SphereCells) -> np.ndarray:
    """The (n, 3) unit vector at the middle of each cell (mid ``z`` and mid longitude of its zone).

    Examples
    --------
    >>> centres = cell_centres(SphereCells(100))
    >>> centres.shape, bool(np.allclose(np.linalg.norm(centres, axis=1), 1.0))
    ((100, 3), True)
    >>> bool(np.all(SphereCells(100).index(centres) == np.arange(100)))
    True
    """
    return cells.centres()


def occupancy(calibrated: Any, cells: SphereCells | None = None) -> np.ndarray:
    """Samples in each cell for calibrated field directions (N×3, any scale)."""
    cells = SphereCells(DEFAULT_CELLS) if cells is None else cells
    return cells.occupancy(calibrated)


@dataclasses.dataclass(frozen=True)
class Turn:
    """One way to turn the board next."""

    direction: BoardDirection
    empty_cells: int
    words: str
    advice: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "part": self.direction.name,
            "axis": list(self.direction.axis),
            "empty_cells": self.empty_cells,
            "words": self.words,
            "advice": self.advice,
        }


def _words(direction: BoardDirection, inclination_deg: float | None) -> tuple[str, str]:
    part = direction.name
    the = f"the {part}" if len(direction.parts) == 1 else f"between the {part}"
    if inclination_deg is None:
        return (
            f"{part} along the field",
            f"point {the} along the Earth's field — toward magnetic north, tipped down by the local dip "
            "(up in the southern hemisphere) — and turn the board slowly about it",
        )
    tip = "down" if inclination_deg >= 0 else "up"
    steep = abs(inclination_deg) >= 45.0
    words = f"{part} {tip}" if steep else f"{part} toward north"
    advice = (
        f"point {the} toward magnetic north and {abs(inclination_deg):.0f}° {tip} (the dip here), "
        "then turn the board slowly about that line"
    )
    return words, advice


def next_turns(
    counts: Any, *, inclination_deg: float | None = None, cells: SphereCells | None = None, limit: int = 3
) -> tuple[Turn, ...]:
    """The board directions the empty cells gather around, the largest gap first (at most ``limit``).

    ``counts`` is the occupancy of each cell (:func:`occupancy`). Each board direction
    scores the empty cells within :data:`GAP_CONE_DEG` of it, each weighted by its cosine
    to it (so the direction at the middle of a gap beats its neighbours); the best one is
    named, its cells are taken, and the next is chosen among the rest.

    Examples
    --------
    >>> cells = SphereCells(100)
    >>> u = np.random.default_rng(0).normal(size=(5000, 3))
    >>> u /= np.linalg.norm(u, axis=1, keepdims=True)
    >>> counts = occupancy(u[u[:, 0] < 0.5], cells)      # never with the field out of the nose
    >>> [turn.words for turn in next_turns(counts, inclination_deg=60.0)][:1]
    ['nose down']
    >>> next_turns(occupancy(u, cells))
    ()
    """
    cells = SphereCells(DEFAULT_CELLS) if cells is None else cells
    empty = np.asarray(counts).reshape(-1) == 0
    if not empty.any():
        return ()
    gaps = cell_centres(cells)[empty]
    cone = math.cos(math.radians(GAP_CONE_DEG))
    axes = np.array([d.axis for d in BOARD_DIRECTIONS])
    cosine = gaps @ axes.T  # (gaps, directions)
    weight = np.where(cosine > cone, cosine, 0.0)
    left = np.ones(len(gaps), dtype=bool)
    turns: list[Turn] = []
    while left.any() and len(turns) < limit:
        k = int(np.argmax((weight * left[:, None]).sum(axis=0)))
        mine = left & (weight[:, k] > 0)
        if not mine.any():
            break
        left &= ~mine
        words, advice = _words(BOARD_DIRECTIONS[k], inclination_deg)
        turns.append(Turn(BOARD_DIRECTIONS[k], int(mine.sum()), words, advice))
    return tuple(turns)
