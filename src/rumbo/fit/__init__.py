"""Calibrators: one module per estimator, all following :mod:`rumbo.fit.base`'s contract;
:mod:`rumbo.fit.models` is the table of models they fit."""

from __future__ import annotations

from .base import BaseCalibrator
from .ellipsoid import EllipsoidCalibrator
from .known_orientations import OrientationCalibrator
from .models import MODEL_NAMES, MODELS, Model, make_calibrator, model
from .moments import DesignMoments
from .sphere import SphereCalibrator

__all__ = [
    "BaseCalibrator",
    "SphereCalibrator",
    "EllipsoidCalibrator",
    "OrientationCalibrator",
    "DesignMoments",
    "Model",
    "MODELS",
    "MODEL_NAMES",
    "model",
    "make_calibrator",
]
