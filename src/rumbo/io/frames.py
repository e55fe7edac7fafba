"""Body-frame conventions other logs use, turned into rumbo's FRD at the reader boundary."""

from __future__ import annotations

import numpy as np

__all__ = ["FLU_TO_FRD", "flu_to_frd"]

#: A z-up body frame (x forward, y left, z up: ROS REP 103, BROAD's IMU) expressed in FRD:
#: a 180° turn about x, so x (and the heading it defines) is unchanged.
FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])


def flu_to_frd(vectors: np.ndarray | None) -> np.ndarray | None:
    """Vectors (N×3) in a z-up FLU body frame, expressed in FRD (None stays None).

    Examples
    --------
    >>> flu_to_frd(np.array([[1.0, 2.0, 9.81]]))
    array([[ 1.  , -2.  , -9.81]])
    """
    return None if vectors is None else np.asarray(vectors, dtype=float) @ FLU_TO_FRD.T
