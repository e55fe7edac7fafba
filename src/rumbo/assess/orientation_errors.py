"""Orientation errors against a reference orientation, as BROAD reports them.

BROAD (Laidig et al. 2021, ``broad_utils.py``) splits the error of an estimate into a
rotation about the vertical and the rest: with both attitudes body → world, the error
quaternion in the world frame is ``q_e = q_est ⊗ q_ref⁻¹``, and

- **heading error** ``2·atan(|z/w|)`` — the rotation about the vertical axis;
- **inclination error** ``2·acos(√(w² + z²))`` — the tilt left when that is taken out.

In NED the vertical is z as in BROAD's ENU (pointing down instead of up), so the same
formulas hold. A reference whose frame is aligned with magnetic north only approximately
(BROAD's optical frame: to about ±1.5°) gives every sample the same extra heading error;
:func:`orientation_errors` removes that constant first — the circular mean of the signed
heading error ``2·atan2(z, w)``, reported as ``heading_offset_deg`` — turning the estimate
about the vertical by it, which leaves the inclination error unchanged. Samples where either
attitude is unknown (NaN rows: tracking lost, a degenerate sample) are left out and counted.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["OrientationErrors", "orientation_errors", "error_quaternion"]


@dataclasses.dataclass(frozen=True, eq=False)
class OrientationErrors:
    """Heading and inclination errors of an estimated orientation, in degrees.

    Attributes
    ----------
    heading_rms_deg, heading_max_deg : float
        RMS and largest heading error after removing the offset.
    heading_offset_deg : float
        The constant heading error removed (estimate minus reference, clockwise positive).
    inclination_rms_deg, inclination_max_deg : float
        RMS and largest inclination error.
    n : int
        Samples where both attitudes are known.
    n_undefined : int
        Samples left out.
    heading_error_deg : ndarray, shape (N,)
        Signed heading error of every sample after removing the offset, in ``(-180, 180]``; NaN where left out.
    inclination_error_deg : ndarray, shape (N,)
        Inclination error of every sample; NaN where left out.
    """

    heading_rms_deg: float
    heading_max_deg: float
    heading_offset_deg: float
    inclination_rms_deg: float
    inclination_max_deg: float
    n: int
    n_undefined: int
    heading_error_deg: np.ndarray
    inclination_error_deg: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        """The summary numbers, JSON-ready (not the per-sample errors)."""
        return {
            field.name: getattr(self, field.name)
            for field in dataclasses.fields(self)
            if field.name not in ("heading_error_deg", "inclination_error_deg")
        }


def _quaternions(values: Any, name: str) -> np.ndarray:
    try:
        q = np.array(values, dtype=float, copy=True)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be quaternions (w, x, y, z) shaped (N, 4); could not convert: {exc}") from None
    q = q.reshape(1, 4) if q.shape == (4,) else q
    if q.ndim != 2 or q.shape[1] != 4:
        raise InputError(f"{name} must have shape (N, 4) as (w, x, y, z); got shape {q.shape}")
    with np.errstate(invalid="ignore", over="ignore"):
        norm = np.linalg.norm(q, axis=1)
        q = q / norm[:, None]
    q[~(np.isfinite(norm) & (norm > 0.5))] = np.nan  # no attitude: left out
    return q


def error_quaternion(estimate: Any, reference: Any) -> np.ndarray:
    """``q_est ⊗ q_ref⁻¹`` row by row (w, x, y, z): the estimate's error as a rotation of the world.

    Examples
    --------
    An estimate turned 10° clockwise (about down) from the reference:

    >>> from rumbo.orientation.quaternion import from_euler_zyx
    >>> e = error_quaternion(from_euler_zyx(40.0, 5.0, 0.0), from_euler_zyx(30.0, 5.0, 0.0))
    >>> np.degrees(2 * np.arctan2(e[:, 3], e[:, 0])).round(6).tolist()
    [10.0]
    """
    q = _quaternions(estimate, "estimate")
    r = _quaternions(reference, "reference")
    if q.shape != r.shape:
        raise InputError(f"estimate has {q.shape[0]} attitudes, the reference {r.shape[0]}; they must match")
    w1, x1, y1, z1 = q.T
    w2, x2, y2, z2 = r.T * np.array([[1.0], [-1.0], [-1.0], [-1.0]])  # the inverse of a unit quaternion
    return np.column_stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def orientation_errors(estimate: Any, reference: Any, *, remove_offset: bool = True) -> OrientationErrors:
    """BROAD's heading and inclination errors of body → world ``estimate`` against ``reference``
    (N×4 quaternions, w x y z), with the constant heading offset removed unless ``remove_offset=False``.

    Examples
    --------
    An estimate 2° off in heading everywhere and, at one sample, tilted 3° as well:

    >>> from rumbo.orientation.quaternion import from_euler_zyx
    >>> reference = from_euler_zyx([0.0, 90.0, 180.0, 270.0], 0.0, 0.0)
    >>> estimate = from_euler_zyx([2.0, 92.0, 182.0, 272.0], [0.0, 0.0, 3.0, 0.0], 0.0)
    >>> e = orientation_errors(estimate, reference)
    >>> round(e.heading_offset_deg, 6), round(e.heading_max_deg, 2), round(e.inclination_max_deg, 6), e.n
    (2.0, 0.0, 3.0, 4)
    """
    e = error_quaternion(estimate, reference)
    known = np.isfinite(e).all(axis=1)
    n = int(np.count_nonzero(known))
    if n == 0:
        raise InputError("no sample has both an estimated and a reference orientation; nothing to compare")
    w, z = e[known, 0], e[known, 3]
    heading = 2.0 * np.arctan2(z, w)  # signed, clockwise about down positive; q and −q give the same angle mod 2π
    offset = float(np.angle(np.mean(np.exp(1j * heading)))) if remove_offset else 0.0
    heading = np.angle(np.exp(1j * (heading - offset)))
    inclination = 2.0 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0.0, 1.0))
    heading_all = np.full(len(e), np.nan)
    inclination_all = np.full(len(e), np.nan)
    heading_all[known] = np.degrees(heading)
    inclination_all[known] = np.degrees(inclination)
    return OrientationErrors(
        heading_rms_deg=float(np.degrees(np.sqrt(np.mean(heading**2)))),
        heading_max_deg=float(np.degrees(np.max(np.abs(heading)))),
        heading_offset_deg=float(np.degrees(offset)),
        inclination_rms_deg=float(np.degrees(np.sqrt(np.mean(inclination**2)))),
        inclination_max_deg=float(np.degrees(np.max(inclination))),
        n=n,
        n_undefined=int(len(e) - n),
        heading_error_deg=heading_all,
        inclination_error_deg=inclination_all,
    )
