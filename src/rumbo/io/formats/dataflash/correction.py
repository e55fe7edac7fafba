"""ArduPilot's compass correction, ``MAG = s·D·(m + OFS) + MOT``, and its undoing."""

from __future__ import annotations

import numpy as np

__all__ = ["undo_correction", "correction_matrix"]


def undo_correction(field: np.ndarray, offsets: np.ndarray, motor: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """Raw field from ArduPilot's corrected one: ``(s·D)⁻¹ (MAG − MOT) − OFS``, row by row.

    Examples
    --------
    >>> undo_correction(np.array([[110.0, 0.0, 0.0]]), np.array([[-10.0, 0.0, 0.0]]),
    ...                 np.zeros((1, 3)), np.diag([0.5, 1.0, 1.0]))
    array([[230.,   0.,   0.]])
    """
    difference = np.asarray(field, dtype=float) - motor
    matrices = np.broadcast_to(matrix, (difference.shape[0], 3, 3))
    return np.linalg.solve(matrices, difference[..., None])[..., 0] - offsets


def correction_matrix(parameters: dict[str, float], suffix: str) -> np.ndarray:
    """``s·D`` of compass ``suffix`` (``""``, ``"2"``, ``"3"``) from the parameters in force.

    Examples
    --------
    >>> correction_matrix({"COMPASS_DIA_X": 2.0, "COMPASS_DIA_Y": 1.0, "COMPASS_DIA_Z": 1.0}, "")[0]
    array([2., 0., 0.])
    """
    diagonal = [parameters.get(f"COMPASS_DIA{suffix}_{axis}", 0.0) for axis in "XYZ"]
    if not any(diagonal):
        diagonal = [1.0, 1.0, 1.0]  # ArduPilot's rule: all-zero diagonals mean the identity
    x, y, z = (parameters.get(f"COMPASS_ODI{suffix}_{axis}", 0.0) for axis in "XYZ")
    matrix = np.array([[diagonal[0], x, y], [x, diagonal[1], z], [y, z, diagonal[2]]])
    scale = parameters.get(f"COMPASS_SCALE{suffix}", 0.0)
    if 0.0 < scale < 1.3:  # ArduPilot ignores scale factors outside this range
        matrix = matrix * scale
    return matrix
