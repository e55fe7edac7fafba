"""The field seen from the world: what a reference orientation says about a calibration.

Where the Earth's field is undisturbed it is one fixed vector in the world frame. Turned
into the world frame by a reference orientation (an optical motion capture, say), a
perfect calibration's samples all point the same way; whatever the calibration leaves
wrong, they scatter. :func:`world_field` measures that scatter as a **heading spread**
(circular standard deviation of the horizontal direction, ``sqrt(-2 ln R)`` with ``R``
the mean resultant length) and a **dip spread** (standard deviation of the angle below
the horizontal). Both are blind to the reference frame's own heading (BROAD's optical
frame is aligned with magnetic north only to about ±1.5°) and to the field's scale, so
raw and calibrated samples are compared on equal terms.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validate import as_vectors
from ..errors import InputError
from ..orientation.quaternion import as_quaternions, quaternion_to_matrix

__all__ = ["WorldField", "world_field"]


@dataclasses.dataclass(frozen=True)
class WorldField:
    """The calibrated field in the world frame of a reference orientation.

    Attributes
    ----------
    heading_spread_deg : float
        Circular standard deviation of the field's horizontal direction, degrees.
    heading_deg : float
        Its circular mean (clockwise from the reference frame's north).
    dip_deg, dip_spread_deg : float
        Mean and standard deviation of the dip (positive down), degrees.
    n_samples : int
        Samples with a reference orientation.
    """

    heading_spread_deg: float
    heading_deg: float
    dip_deg: float
    dip_spread_deg: float
    n_samples: int

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def world_field(field: Any, attitude: Any) -> WorldField:
    """The spread of body-frame ``field`` samples (N×3, any scale) turned into the world
    frame by ``attitude`` (N×4 quaternions w, x, y, z, body → NED; NaN rows are left out).

    Examples
    --------
    A field fixed in the world, seen by a board turning about every axis, has no spread:

    >>> from scipy.spatial.transform import Rotation
    >>> turns = Rotation.random(500, random_state=0)
    >>> q = turns.as_quat()[:, [3, 0, 1, 2]]
    >>> body = turns.inv().apply([20.0, 2.0, 15.0])
    >>> result = world_field(body, q)
    >>> round(result.heading_spread_deg, 6), round(result.dip_spread_deg, 6), round(result.dip_deg, 2)
    (0.0, 0.0, 36.73)
    """
    vectors = as_vectors(field, "field")
    quaternions, _ = as_quaternions(attitude, "attitude")
    quaternions = np.atleast_2d(quaternions)
    if quaternions.shape[0] != vectors.shape[0]:
        raise InputError(f"attitude has {quaternions.shape[0]} rows, the field {vectors.shape[0]}; they must match")
    known = np.isfinite(quaternions).all(axis=1) & np.isfinite(vectors).all(axis=1)
    known &= np.linalg.norm(vectors, axis=1) > 0
    if np.count_nonzero(known) < 2:
        raise InputError("fewer than two samples have a reference orientation; nothing to compare")
    world = np.einsum("nij,nj->ni", quaternion_to_matrix(quaternions[known]), vectors[known])
    heading = np.arctan2(world[:, 1], world[:, 0])
    resultant = np.exp(1j * heading).mean()
    spread = np.sqrt(max(-2.0 * np.log(max(abs(resultant), 1e-300)), 0.0))
    dip = np.degrees(np.arctan2(world[:, 2], np.hypot(world[:, 0], world[:, 1])))
    return WorldField(
        heading_spread_deg=float(np.degrees(spread)),
        heading_deg=float(np.degrees(np.angle(resultant)) % 360.0),
        dip_deg=float(dip.mean()),
        dip_spread_deg=float(dip.std(ddof=1)),
        n_samples=int(np.count_nonzero(known)),
    )
