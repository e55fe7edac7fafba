"""Calibrators: one module per model, all following :mod:`rumbo.fit.base`'s contract."""

from __future__ import annotations

from typing import Any

from ..errors import InputError
from .base import BaseCalibrator
from .ellipsoid import EllipsoidCalibrator
from .moments import DesignMoments
from .orientations import OrientationCalibrator
from .sphere import SphereCalibrator

__all__ = [
    "SphereCalibrator",
    "EllipsoidCalibrator",
    "OrientationCalibrator",
    "DesignMoments",
    "METHODS",
    "make_calibrator",
]

#: Method names accepted by :func:`make_calibrator` and ``rumbo fit --method``.
METHODS = ("sphere", "diagonal", "ellipsoid")


def make_calibrator(method: str, **settings: Any) -> BaseCalibrator:
    """The calibrator for a method name: ``"sphere"``, ``"diagonal"`` or ``"ellipsoid"``.

    ``settings`` go to the calibrator's constructor; ``matrix`` is ignored by the sphere.

    Examples
    --------
    >>> make_calibrator("diagonal", matrix="cholesky")
    EllipsoidCalibrator(shape='diagonal', matrix='cholesky')
    """
    if method == "sphere":
        settings = {k: v for k, v in settings.items() if k not in ("matrix", "outlier_rejection", "rejection_sigma")}
        return SphereCalibrator(**settings)
    if method in ("ellipsoid", "diagonal"):
        return EllipsoidCalibrator(shape="full" if method == "ellipsoid" else "diagonal", **settings)
    raise InputError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
