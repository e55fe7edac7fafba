"""Joint refinement of ``K`` and ``b`` on the field's magnitude and its angle to gravity.

An ellipsoid fit uses only ``|K (m - b)| = F``; where the sweep covers few directions
(a vehicle that tilts ±30°) the shape it finds is wrong in a way no rotation can mend.
With an accelerometer each quasi-static sample adds ``d · K (m - b) = F sin I``, which
pins the shape in the directions the magnitude leaves loose.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import DegenerateDataError
from ..model import Calibration
from ._geometry import angle_between, covariance, uncertainty_deg

__all__ = ["refine_jointly"]


def _polar_rotation(matrix: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(matrix)
    return u @ vt


def refine_jointly(
    original: Calibration,
    start: Calibration,
    magnetometer: np.ndarray,
    down: np.ndarray,
    static: np.ndarray,
    sin_dip: float | None,
) -> tuple[Calibration, np.ndarray, np.ndarray, float, np.ndarray]:
    """Refine ``K`` and ``b`` on both constraints: ``|c| = F`` on every sample and
    ``d · c = F sin I`` on the quasi-static ones; each group weighted by its own noise.

    Returns the calibration, the rotation of ``K K_original⁻¹`` (polar part), its
    standard deviations about x, y, z and the worst axis, and the per-sample dip.
    """
    import scipy.optimize
    from scipy.spatial.transform import Rotation

    strength = original.field_strength
    scale = float(np.linalg.norm(start.soft_iron_matrix, 2))
    free_dip = sin_dip is None
    x0 = np.concatenate([start.soft_iron_matrix.ravel() / scale, start.hard_iron_offset])
    if free_dip:
        x0 = np.append(x0, np.median(np.einsum("ij,ij->i", down, start.apply(magnetometer[static]))) / strength)
    weights = np.ones(2)

    def unpack(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return theta[:9].reshape(3, 3) * scale, theta[9:12]

    def residuals(theta: np.ndarray) -> np.ndarray:
        matrix, offset = unpack(theta)
        calibrated = (magnetometer - offset) @ matrix.T / strength
        vertical = np.einsum("ij,ij->i", down, calibrated[static]) - (theta[12] if free_dip else sin_dip)
        return np.concatenate([weights[0] * (np.linalg.norm(calibrated, axis=1) - 1.0), weights[1] * vertical])

    n = len(magnetometer)
    solution = scipy.optimize.least_squares(residuals, x0, method="lm", x_scale="jac")
    spreads = np.array([np.std(solution.fun[:n]), np.std(solution.fun[n:])])
    weights = 1.0 / np.maximum(spreads, 1e-12)
    solution = scipy.optimize.least_squares(residuals, solution.x, method="lm", x_scale="jac")
    matrix, offset = unpack(solution.x)
    if not (np.isfinite(solution.x).all() and np.linalg.det(matrix @ np.linalg.inv(original.soft_iron_matrix)) > 0):
        raise DegenerateDataError(
            "the joint refinement of K and b on the magnitude and the dip diverged (it mirrored the frame): "
            "the quasi-static samples do not determine it"
        )
    entries_covariance = covariance(solution.jac, solution.fun)[:9, :9] * scale**2
    inverse = np.linalg.inv(original.soft_iron_matrix)

    def rotation_vector(entries: np.ndarray) -> np.ndarray:
        return Rotation.from_matrix(_polar_rotation(entries.reshape(3, 3) @ inverse)).as_rotvec()

    centre = rotation_vector(matrix.ravel())
    step = 1e-7 * scale
    gradient = np.column_stack([(rotation_vector(matrix.ravel() + step * e) - centre) / step for e in np.eye(9)])
    finite = np.isfinite(entries_covariance).all()
    uncertainty, worst = uncertainty_deg(gradient @ entries_covariance @ gradient.T if finite else entries_covariance)
    aligned = dataclasses.replace(
        start, soft_iron_matrix=matrix, hard_iron_offset=offset, method=f"{start.method}+joint"
    )
    calibrated = aligned.apply(magnetometer[static])
    dip = 90.0 - np.degrees(angle_between(down, calibrated))
    return aligned, Rotation.from_rotvec(centre).as_matrix(), uncertainty, worst, dip
