"""How much of the sphere of field directions the samples visit.

The unit sphere is cut into ``n`` cells of exactly equal area: two polar caps and
collars of cells between them (a zonal equal-area partition after Leopardi, 2006).
Coverage is the fraction of cells that hold at least one sample.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

__all__ = ["SphereCells", "coverage_fraction", "occupied_fraction", "DEFAULT_CELLS"]

#: Cells of the default partition; about 20° across each.
DEFAULT_CELLS = 100


@dataclasses.dataclass(frozen=True)
class SphereCells:
    """An equal-area partition of the unit sphere into ``n`` cells (``n >= 2``).

    Attributes
    ----------
    boundaries : ndarray
        Values of ``z`` (cosine of the colatitude) at the zone edges, from +1 down to −1.
    counts : tuple of int
        Cells in each zone, from the north cap to the south cap.
    """

    n: int = DEFAULT_CELLS
    boundaries: np.ndarray = dataclasses.field(init=False, repr=False)
    counts: tuple[int, ...] = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = int(self.n)
        if n < 2:
            raise ValueError("a partition needs at least 2 cells")
        if n == 2:
            counts = [1, 1]
        else:
            cap = 2.0 * math.asin(math.sqrt(1.0 / n))
            side = math.sqrt(4.0 * math.pi / n)
            collars = max(1, round((math.pi - 2 * cap) / side))
            edges = np.linspace(cap, math.pi - cap, collars + 1)
            ideal = [(math.cos(edges[i]) - math.cos(edges[i + 1])) * n / 2.0 for i in range(collars)]
            counts, carry = [1], 0.0
            for value in ideal:
                whole = round(value + carry)
                carry += value - whole
                counts.append(max(int(whole), 1))
            counts[-1] += (n - 2) - sum(counts[1:])
            counts.append(1)
        cumulative = np.cumsum([0] + counts)
        object.__setattr__(self, "boundaries", 1.0 - 2.0 * cumulative / n)
        object.__setattr__(self, "counts", tuple(int(c) for c in counts))

    def index(self, directions: np.ndarray) -> np.ndarray:
        """Cell index (0 … n−1) of each direction (N×3, need not be unit length)."""
        v = np.asarray(directions, dtype=float)
        norm = np.linalg.norm(v, axis=1)
        norm = np.where(norm > 0, norm, 1.0)
        z = np.clip(v[:, 2] / norm, -1.0, 1.0)
        zone = np.clip(np.searchsorted(-self.boundaries, -z, side="right") - 1, 0, len(self.counts) - 1)
        counts = np.asarray(self.counts)
        first = np.concatenate([[0], np.cumsum(counts)[:-1]])
        longitude = np.mod(np.arctan2(v[:, 1], v[:, 0]), 2 * np.pi)
        sector = np.minimum((longitude / (2 * np.pi) * counts[zone]).astype(int), counts[zone] - 1)
        return first[zone] + sector

    def occupancy(self, directions: np.ndarray) -> np.ndarray:
        """Number of samples in each cell (length ``n``)."""
        v = np.asarray(directions, dtype=float).reshape(-1, 3)
        return np.bincount(self.index(v), minlength=self.n) if len(v) else np.zeros(self.n, dtype=np.int64)

    def centres(self) -> np.ndarray:
        """The (n, 3) unit vector at the middle of each cell (mid ``z`` and mid longitude of its zone)."""
        return _centres(self.n)


@functools.lru_cache(maxsize=8)
def _centres(n: int) -> np.ndarray:
    cells = SphereCells(n)
    out = []
    for zone, count in enumerate(cells.counts):
        top, bottom = cells.boundaries[zone], cells.boundaries[zone + 1]
        z = 0.5 * (top + bottom) if count > 1 else float(np.sign(top + bottom))
        ring = math.sqrt(max(0.0, 1.0 - z * z))
        for sector in range(count):
            longitude = 2 * math.pi * (sector + 0.5) / count
            out.append((ring * math.cos(longitude), ring * math.sin(longitude), z))
    centres = np.array(out)
    centres.flags.writeable = False
    return centres


def occupied_fraction(counts: np.ndarray) -> float:
    """Fraction of the cells of an occupancy (samples per cell) that hold a sample."""
    counts = np.asarray(counts)
    return float(np.count_nonzero(counts) / counts.size)


def coverage_fraction(directions: np.ndarray, cells: int = DEFAULT_CELLS) -> float:
    """Fraction of ``cells`` equal-area cells of the sphere that hold a sample.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> coverage_fraction(rng.normal(size=(5000, 3)))
    1.0
    >>> coverage_fraction(np.tile([0.0, 0.0, 1.0], (50, 1)))
    0.01
    """
    return occupied_fraction(SphereCells(cells).occupancy(directions))
