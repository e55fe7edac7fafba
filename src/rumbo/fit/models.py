"""The one table of models: every name, calibrator, shape and parameter count, in one place.

``rumbo fit --method NAME``, ``--method auto`` (:mod:`rumbo.fit.select`), the trust
checks and the uncertainty (:mod:`rumbo.assess`) all read :data:`MODELS`. Adding a model
is one row here plus its calibrator class.

A model's ``shape`` says how it is parametrised — ``"identity"`` (one scale, no offset),
``"sphere"`` (offset and one scale), ``"diagonal"`` (offset and a scale per axis) or
``"full"`` (offset and a symmetric 3×3 shape) — which is what the uncertainty needs to
know about it. The ``motion`` model (:mod:`rumbo.fit.motion`) also fits the rotation of
``K`` and needs a gyroscope; it brings its own covariance.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from ..errors import InputError
from ..model import Calibration
from .base import BaseCalibrator
from .ellipsoid import EllipsoidCalibrator
from .identity import IdentityCalibrator
from .motion import MotionCalibrator
from .sphere import SphereCalibrator

__all__ = ["Model", "MODELS", "MODEL_NAMES", "model", "make_calibrator", "model_of", "model_of_calibration"]


@dataclasses.dataclass(frozen=True)
class Model:
    """One model of the calibrated field.

    Attributes
    ----------
    name : str
        What ``rumbo fit --method`` calls it; also the first part of a calibration's ``method``.
    calibrator : type
        Its calibrator class (the estimator contract of :mod:`rumbo.fit.base`).
    fixed : mapping
        Constructor settings the model fixes (e.g. ``shape="diagonal"``).
    shape : {"identity", "sphere", "diagonal", "full"}
        How the offset and soft iron are parametrised.
    parameters : int
        Free parameters: the offset's (3, none for the identity) plus the shape's.
    when : str
        When to use it, in one phrase.
    """

    name: str
    calibrator: type
    fixed: Mapping[str, Any]
    shape: str
    parameters: int
    when: str

    @property
    def simplicity(self) -> int:
        """Rank from the simplest (0) to the richest model."""
        return MODELS.index(self)

    @property
    def settings(self) -> tuple[str, ...]:
        """The settings its calibrator takes besides the fixed ones."""
        return tuple(name for name in self.calibrator._parameter_names() if name not in self.fixed)

    def calibrator_for(self, **settings: Any) -> BaseCalibrator:
        """A calibrator of this model with ``settings``; a setting it does not take is an error."""
        unknown = sorted(set(settings) - set(self.settings))
        if unknown:
            raise InputError(
                f"the {self.name} model takes no {', '.join(unknown)} setting{'s' if len(unknown) > 1 else ''}; "
                f"its settings are {', '.join(self.settings)}"
            )
        return self.calibrator(**self.fixed, **settings)


#: From the simplest to the richest.
MODELS: tuple[Model, ...] = (
    Model("identity", IdentityCalibrator, {}, "identity", 1, "sensors already calibrated: raw magnitude constant"),
    Model("sphere", SphereCalibrator, {}, "sphere", 4, "factory-calibrated sensors, or too few directions for more"),
    Model("diagonal", EllipsoidCalibrator, {"shape": "diagonal"}, "diagonal", 6, "orthogonal axes, unequal gains"),
    Model("ellipsoid", EllipsoidCalibrator, {"shape": "full"}, "full", 9, "the general case: the seed's second method"),
    Model(
        "motion", MotionCalibrator, {}, "full", 12, "a log with a gyroscope: K with its rotation, the mounting found"
    ),
)
#: The names, for option choices.
MODEL_NAMES = tuple(m.name for m in MODELS)


def model(name: str) -> Model:
    """The model called ``name``.

    Examples
    --------
    >>> model("diagonal").parameters
    6
    """
    for candidate in MODELS:
        if candidate.name == name:
            return candidate
    raise InputError(f"unknown model {name!r}; use one of {', '.join(MODEL_NAMES)}")


def make_calibrator(name: str, **settings: Any) -> BaseCalibrator:
    """The calibrator for a model name, with ``settings`` (an error for one it does not take).

    Examples
    --------
    >>> make_calibrator("diagonal", matrix="cholesky")
    EllipsoidCalibrator(shape='diagonal', matrix='cholesky')
    >>> make_calibrator("sphere", matrix="cholesky")
    Traceback (most recent call last):
    ...
    rumbo.errors.InputError: the sphere model takes no matrix setting; its settings are field_strength, units, raw_units, estimator, refine, robust, known_radius
    """
    return model(name).calibrator_for(**settings)


def model_of(calibrator: BaseCalibrator) -> Model:
    """The model of a calibrator (fitted or not)."""
    params = calibrator.get_params()
    for candidate in MODELS:
        if type(calibrator) is candidate.calibrator and all(params.get(k) == v for k, v in candidate.fixed.items()):
            return candidate
    raise InputError(f"{type(calibrator).__name__} with {params} is no model of rumbo.fit.models.MODELS")


def model_of_calibration(calibration: Calibration) -> Model | None:
    """The model a calibration was fitted with (the first part of its ``method``), or None
    for one fitted otherwise (known poses, another tool).

    Examples
    --------
    >>> from rumbo import Calibration
    >>> import numpy as np
    >>> model_of_calibration(Calibration(np.zeros(3), np.eye(3), method="diagonal/li-griffiths/symmetric")).name
    'diagonal'
    """
    first = calibration.method.split("/")[0].split("+")[0]
    return next((m for m in MODELS if m.name == first), None)
