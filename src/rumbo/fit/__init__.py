"""Calibrators: one module per model, all following :mod:`rumbo.fit.base`'s contract."""

from .ellipsoid import EllipsoidCalibrator
from .moments import DesignMoments
from .sphere import SphereCalibrator

__all__ = ["SphereCalibrator", "EllipsoidCalibrator", "DesignMoments"]
