"""rumbo: magnetometer calibration and heading you can trust.

The model, written once: ``calibrated = soft_iron_matrix @ (raw - hard_iron_offset)``
(see :class:`rumbo.Calibration`).
"""

from . import attitude, errors, heading, stats
from .fit import EllipsoidCalibrator, OrientationCalibrator, SphereCalibrator
from .model import Calibration

__version__ = "0.1.0"

__all__ = [
    "Calibration",
    "SphereCalibrator",
    "EllipsoidCalibrator",
    "OrientationCalibrator",
    "attitude",
    "heading",
    "stats",
    "errors",
    "__version__",
]
