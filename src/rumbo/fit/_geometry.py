"""Small vector helpers and the statistics the alignments share."""

from __future__ import annotations

import numpy as np

__all__ = ["unit", "angle_between", "axis_angle", "covariance", "uncertainty_deg"]


def unit(vectors: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length."""
    return vectors / np.linalg.norm(vectors, axis=1, keepdims=True)


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle in radians between rows of ``a`` and ``b`` (accurate near 0 and π)."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def axis_angle(rotation: np.ndarray) -> tuple[float, np.ndarray]:
    """Angle (degrees) and unit axis of a rotation matrix (zero axis for no rotation)."""
    from scipy.spatial.transform import Rotation

    vector = Rotation.from_matrix(rotation).as_rotvec()
    angle = float(np.linalg.norm(vector))
    return float(np.degrees(angle)), vector / angle if angle > 0 else np.zeros(3)


def covariance(jacobian: np.ndarray, residuals: np.ndarray) -> np.ndarray:
    """Least-squares parameter covariance ``s² (JᵀJ)⁻¹``; infinite when ``JᵀJ`` is singular."""
    n, p = jacobian.shape
    variance = float(residuals @ residuals) / max(n - p, 1)
    information = jacobian.T @ jacobian
    eigenvalues = np.linalg.eigvalsh(information)
    if not eigenvalues[0] > 1e-12 * max(eigenvalues[-1], 1e-300):
        return np.full((p, p), np.inf)
    return variance * np.linalg.inv(information)


def uncertainty_deg(covariance: np.ndarray) -> tuple[np.ndarray, float]:
    """Standard deviations (degrees) about x, y, z of a rotation vector whose covariance
    (radians²) is the top-left 3×3 block, and about the worst axis."""
    block = covariance[:3, :3]
    if not np.isfinite(block).all():
        return np.full(3, np.inf), float("inf")
    return np.degrees(np.sqrt(np.diag(block))), float(np.degrees(np.sqrt(np.linalg.eigvalsh(block)[-1])))
