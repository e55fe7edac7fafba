"""The constant rotations between a reference orientation and an estimate: the reference's
world against the estimate's (NED, magnetic north), and the reference's body against the sensor's.

A motion-capture reference tracks markers, not the sensor, in a room's frame, not the Earth's:
even in the right convention its attitudes differ from the sensor's by a constant turn on each
side, ``R_est ≈ W · R_ref · B``. BROAD's evaluation removes both before comparing
(Laidig et al. 2021 estimate them from the recording); :func:`align_reference` does the same by
least squares over the samples (``min Σ ‖R_est,i − W R_ref,i B‖²_F``): alternating Procrustes
(Kabsch) solves for ``W`` with ``B`` fixed and for ``B`` with ``W`` fixed, started from each of the 24
turns that map axes onto axes (so a reference in FLU read as FRD, or in ENU read as NED, is found
whatever its size), the best kept, then refitted once without samples whose residual is over three
times the median (a filter's transient, a tracking glitch).

What it cannot tell: a motion with turns about one axis only leaves ``W`` and ``B`` free to trade a
turn about that axis (``identifiable`` is False and the split is arbitrary, their product is not);
a wrong scalar position or direction (``xyzw`` for ``wxyz``, world → body for body → world) is no
constant turn and leaves a large residual: :mod:`rumbo.io.reference` tells those.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

__all__ = ["ReferenceAlignment", "align_reference", "aligned_reference"]


@dataclasses.dataclass(frozen=True, eq=False)
class ReferenceAlignment:
    """The constant rotations with ``R_est ≈ W · R_ref · B``.

    Attributes
    ----------
    world_wxyz, body_wxyz : ndarray, shape (4,)
        ``W`` (the reference's world → NED) and ``B`` (the sensor's body → the reference's body).
    world_angle_deg, world_tilt_deg, world_heading_deg : float
        ``W``'s whole angle, and its split as BROAD splits an error: the turn about the vertical
        ``2 atan2(z, w)`` (clockwise seen from above) and the tilt left, ``2 acos √(w² + z²)``
        (a level reference world has none).
    body_angle_deg : float
        ``B``'s angle.
    residual_rms_deg : float
        RMS angle of ``(W R_ref B)ᵀ R_est`` over the samples used.
    n : int
        Samples used (both known, not rejected); ``n_rejected`` were left out as outliers.
    identifiable : bool
        Whether the motion turned about more than one axis (else the split between ``W`` and ``B``
        about that axis is arbitrary).
    """

    world_wxyz: np.ndarray
    body_wxyz: np.ndarray
    world_angle_deg: float
    world_tilt_deg: float
    world_heading_deg: float
    body_angle_deg: float
    residual_rms_deg: float
    n: int
    n_rejected: int
    identifiable: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        out: dict[str, Any] = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            out[field.name] = [float(v) for v in value] if isinstance(value, np.ndarray) else value
        return out


def _rotations(quaternions_wxyz: Any) -> tuple[np.ndarray, np.ndarray]:
    from scipy.spatial.transform import Rotation

    q = np.asarray(quaternions_wxyz, dtype=float).reshape(-1, 4)
    with np.errstate(invalid="ignore", over="ignore"):
        norm = np.linalg.norm(q, axis=1)
    known = np.isfinite(q).all(axis=1) & np.isfinite(norm) & (norm > 0.5)
    matrices = np.full((len(q), 3, 3), np.nan)
    if known.any():
        matrices[known] = Rotation.from_quat(q[known][:, [1, 2, 3, 0]] / norm[known, None]).as_matrix()
    return matrices, known


def _wxyz(rotation: Rotation) -> np.ndarray:
    q = rotation.as_quat()[[3, 0, 1, 2]]
    return q if q[0] >= 0 else -q


def _procrustes(m: np.ndarray) -> np.ndarray:
    """The rotation ``C`` maximising ``trace(Cᵀ m)``."""
    u, _, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    return u @ np.diag([1.0, 1.0, d]) @ vt


def _solve(est: np.ndarray, ref: np.ndarray, body: np.ndarray, iterations: int = 30) -> tuple[np.ndarray, np.ndarray]:
    world = np.eye(3)
    for _ in range(iterations):
        world = _procrustes(np.einsum("nij,nkj->ik", est, ref @ body))  # Σ R_est (R_ref B)ᵀ
        new = _procrustes(np.einsum("nji,njk->ik", world @ ref, est))  # Σ (W R_ref)ᵀ R_est
        if np.allclose(new, body, atol=1e-12):
            body = new
            break
        body = new
    return world, body


def _residuals(est: np.ndarray, ref: np.ndarray, world: np.ndarray, body: np.ndarray) -> np.ndarray:
    """Angles (rad) of ``(W R_ref B)ᵀ R_est``."""
    modelled = world @ ref @ body
    trace = np.einsum("nij,nij->n", modelled, est)  # trace(Mᵀ E)
    return np.arccos(np.clip((trace - 1.0) / 2.0, -1.0, 1.0))


def _axis_turns() -> list[np.ndarray]:
    """The 24 rotations that map the axes onto axes."""
    turns = []
    for perm in ([0, 1, 2], [1, 2, 0], [2, 0, 1], [0, 2, 1], [2, 1, 0], [1, 0, 2]):
        for signs in np.ndindex(2, 2, 2):
            matrix = np.zeros((3, 3))
            matrix[range(3), perm] = np.where(np.array(signs) == 1, -1.0, 1.0)
            if np.linalg.det(matrix) > 0:
                turns.append(matrix)
    return turns


def align_reference(estimate: Any, reference: Any, *, max_samples: int = 20000) -> ReferenceAlignment:
    """The constant rotations ``W`` and ``B`` with ``estimate ≈ W · reference · B`` (N×4 body → world
    quaternions, w x y z; NaN rows left out), by least squares (see the module notes).

    Examples
    --------
    A reference in a world turned 30° about down, of a body mounted 10° off about x:

    >>> from scipy.spatial.transform import Rotation
    >>> turns = Rotation.random(200, random_state=0)
    >>> world, body = Rotation.from_euler("z", 30, degrees=True), Rotation.from_euler("x", 10, degrees=True)
    >>> reference = (world.inv() * turns * body.inv()).as_quat()[:, [3, 0, 1, 2]]
    >>> a = align_reference(turns.as_quat()[:, [3, 0, 1, 2]], reference)
    >>> round(a.world_heading_deg, 6), round(a.world_tilt_deg, 6), round(a.body_angle_deg, 6), a.identifiable
    (30.0, 0.0, 10.0, True)
    """
    from scipy.spatial.transform import Rotation

    est, known_est = _rotations(estimate)
    ref, known_ref = _rotations(reference)
    if est.shape != ref.shape:
        raise InputError(f"estimate has {len(est)} attitudes, the reference {len(ref)}; they must match")
    rows = np.flatnonzero(known_est & known_ref)
    if rows.size < 3:
        raise InputError(
            "fewer than three samples have both an estimated and a reference orientation; nothing to align"
        )
    rows = rows[:: max(1, int(np.ceil(rows.size / max_samples)))]
    est, ref = est[rows], ref[rows]
    best = None
    for start in _axis_turns():
        world, body = _solve(est, ref, start, iterations=8)
        cost = float(np.mean(_residuals(est, ref, world, body) ** 2))
        if best is None or cost < best[0]:
            best = (cost, world, body)
    _, world, body = best  # type: ignore[misc]
    world, body = _solve(est, ref, body)
    residual = _residuals(est, ref, world, body)
    keep = residual <= max(3.0 * float(np.median(residual)), np.radians(1.0))
    if np.count_nonzero(keep) >= 3 and not keep.all():
        world, body = _solve(est[keep], ref[keep], body)
        residual = _residuals(est[keep], ref[keep], world, body)
    # identifiable: the reference's rotation axes (relative to the first sample) span more than one direction
    relative = Rotation.from_matrix(ref[:1].transpose(0, 2, 1) @ ref).as_rotvec()
    spread = np.linalg.svd(relative - relative.mean(axis=0), compute_uv=False) / np.sqrt(len(relative))
    identifiable = bool(len(spread) >= 2 and spread[1] > np.radians(5.0))
    w = _wxyz(Rotation.from_matrix(world))
    b = _wxyz(Rotation.from_matrix(body))
    return ReferenceAlignment(
        world_wxyz=w,
        body_wxyz=b,
        world_angle_deg=float(np.degrees(2.0 * np.arccos(np.clip(w[0], -1.0, 1.0)))),
        world_tilt_deg=float(np.degrees(2.0 * np.arccos(np.clip(np.hypot(w[0], w[3]), 0.0, 1.0)))),
        world_heading_deg=float(np.degrees(2.0 * np.arctan2(w[3], w[0]))),
        body_angle_deg=float(np.degrees(2.0 * np.arccos(np.clip(b[0], -1.0, 1.0)))),
        residual_rms_deg=float(np.degrees(np.sqrt(np.mean(residual**2)))),
        n=int(np.count_nonzero(keep)) if np.count_nonzero(keep) >= 3 else int(rows.size),
        n_rejected=int(rows.size - np.count_nonzero(keep)) if np.count_nonzero(keep) >= 3 else 0,
        identifiable=identifiable,
    )


def aligned_reference(reference: Any, alignment: ReferenceAlignment) -> np.ndarray:
    """``W · R_ref · B`` of every row (N×4, w x y z, ``w >= 0``; NaN rows stay NaN)."""
    from scipy.spatial.transform import Rotation

    q = np.asarray(reference, dtype=float).reshape(-1, 4)
    out = np.full(q.shape, np.nan)
    _, known = _rotations(q)
    if known.any():
        world = Rotation.from_quat(alignment.world_wxyz[[1, 2, 3, 0]])
        body = Rotation.from_quat(alignment.body_wxyz[[1, 2, 3, 0]])
        turned = (world * Rotation.from_quat(q[known][:, [1, 2, 3, 0]]) * body).as_quat()[:, [3, 0, 1, 2]]
        turned *= np.where(turned[:, :1] < 0, -1.0, 1.0)
        out[known] = turned
    return out
