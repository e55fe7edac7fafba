"""The uQuad project's ``imu_calib.txt`` magnetometer block: the full 3×3 matrix and ``b``.

uQuad's ``imu_comm_load_calib`` reads, for the accelerometer, gyroscope and
magnetometer in turn, a 3×3 matrix ``TK_inv`` (row by row) and a 3×1 offset ``b``,
whitespace-separated, and corrects as ``conv = TK_inv · (raw - b)``: rumbo's model with
``TK_inv = K``. Replace the third block of your ``imu_calib.txt`` with a magnetometer
calibration's, the first with an accelerometer calibration's (:data:`BLOCKS`).
"""

from __future__ import annotations

from ..model import Calibration
from ._common import refuse_interference

__all__ = ["format_uquad", "BLOCKS"]

#: Which block of ``imu_calib.txt`` holds each sensor's calibration (accelerometer, gyroscope, magnetometer).
BLOCKS = {"accelerometer": "first", "magnetometer": "third"}


def format_uquad(calibration: Calibration) -> str:
    """The sensor's block: three rows of ``K``, a blank line, then ``b`` one value a line.

    Examples
    --------
    >>> import numpy as np
    >>> print(format_uquad(Calibration([24.0, -119.0, -33.5], np.eye(3) * 0.004)), end="")
                       0.004                        0                        0
                           0                    0.004                        0
                           0                        0                    0.004
    <BLANKLINE>
                          24
                        -119
                       -33.5
    """
    refuse_interference(calibration, "uQuad's imu_calib.txt")
    rows = ["".join(f"{value:25.15g}" for value in row) for row in calibration.soft_iron_matrix]
    offsets = [f"{value:25.15g}" for value in calibration.hard_iron_offset]
    return "\n".join([*rows, "", *offsets]) + "\n"
