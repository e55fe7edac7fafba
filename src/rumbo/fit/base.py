"""The estimator contract every calibrator follows (scikit-learn's, in small).

``__init__`` only stores keyword settings; ``fit(X)`` validates, learns and returns
``self``; learned attributes end in ``_``; ``calibration_`` holds the resulting
:class:`~rumbo.model.Calibration`; using an unfitted calibrator raises
:class:`~rumbo.errors.NotFittedError`.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Any

import numpy as np

from .._validate import as_vectors
from ..conventions import Sensitivity
from ..errors import InputError, NotFittedError
from ..model import Calibration

__all__ = [
    "BaseCalibrator",
    "MIN_SAMPLES",
    "MAX_MAGNITUDE",
    "MIN_MAGNITUDE",
    "as_fit_samples",
    "fit_input",
    "with_sensitivity",
]

#: Fewest samples any fit accepts (the full ellipsoid has 9 free parameters).
MIN_SAMPLES = 10

#: Largest sample component a fit accepts: the fits square the samples before scaling
#: them, which overflows float64 beyond about 1e154; no magnetometer in any unit comes near 1e100.
MAX_MAGNITUDE = 1e100
#: Smallest largest-component a fit accepts (the same reasoning, for underflow).
MIN_MAGNITUDE = 1e-100


def as_fit_samples(samples: Any) -> np.ndarray:
    """Validated raw samples for a fit: float64 (N, 3), finite, N >= MIN_SAMPLES, of sane size."""
    x = as_vectors(samples, "samples")
    if x.shape[0] < MIN_SAMPLES:
        raise InputError(
            f"samples has {x.shape[0]} sample{'s' if x.shape[0] != 1 else ''}; at least {MIN_SAMPLES} are needed "
            "(record more orientations: turn the sensor nose up and down, each side down and upside down "
            "while logging)"
        )
    largest = float(np.abs(x).max())
    if largest > MAX_MAGNITUDE:
        raise InputError(
            f"samples reach {largest:.3g}, far beyond any magnetometer's range; check the log's columns and units"
        )
    if largest < MIN_MAGNITUDE:
        raise InputError(
            f"samples are all below {MIN_MAGNITUDE:g} (largest {largest:.3g}): no magnetometer reads that little; "
            "check the log's columns and units"
        )
    return x


def fit_input(samples: Any, raw_units: str) -> tuple[Any, str, Sensitivity | None]:
    """What a calibrator fits: a log's magnetometer with its unit and stated sensitivity
    (a :class:`~rumbo.io.SensorLog` or anything with ``magnetometer`` and
    ``magnetometer_units``), or samples as given with the calibrator's ``raw_units``.

    A calibrator whose ``raw_units`` was set to another unit than the log's is refused.
    """
    units = getattr(samples, "magnetometer_units", None)
    if units is None or not hasattr(samples, "magnetometer"):
        return samples, raw_units, None
    if raw_units not in ("counts", units):
        raise InputError(
            f"the calibrator's raw_units is {raw_units!r}, but the log holds the magnetometer in {units}; "
            "leave raw_units out (the log's unit is used) or read the log in that unit"
        )
    return samples.magnetometer, units, getattr(samples, "magnetometer_sensitivity", None)


def with_sensitivity(calibration: Calibration, sensitivity: Sensitivity | None) -> Calibration:
    """``calibration`` with the raw counts' stated size (unchanged when None)."""
    return calibration if sensitivity is None else dataclasses.replace(calibration, raw_sensitivity=sensitivity)


class BaseCalibrator:
    """Shared parameter handling, ``transform`` and the fitted check."""

    calibration_: Calibration

    @classmethod
    def _parameter_names(cls) -> list[str]:
        signature = inspect.signature(cls.__init__)
        return [name for name in signature.parameters if name != "self"]

    def get_params(self) -> dict[str, Any]:
        """The constructor settings, by name."""
        return {name: getattr(self, name) for name in self._parameter_names()}

    def set_params(self, **params: Any) -> BaseCalibrator:
        """Change settings; returns ``self``."""
        valid = self._parameter_names()
        for name, value in params.items():
            if name not in valid:
                raise InputError(f"{type(self).__name__} has no setting {name!r}; settings are {', '.join(valid)}")
            setattr(self, name, value)
        return self

    def __repr__(self) -> str:
        defaults = {
            name: parameter.default for name, parameter in inspect.signature(type(self).__init__).parameters.items()
        }
        changed = [f"{k}={v!r}" for k, v in self.get_params().items() if defaults.get(k) != v]
        return f"{type(self).__name__}({', '.join(changed)})"

    def _check_fitted(self) -> Calibration:
        calibration = getattr(self, "calibration_", None)
        if calibration is None:
            raise NotFittedError(f"this {type(self).__name__} is not fitted yet; call fit(samples) first")
        return calibration

    def _forget(self) -> None:
        for name in [name for name in vars(self) if name.endswith("_") and not name.startswith("_")]:
            delattr(self, name)

    def transform(self, samples: Any) -> np.ndarray:
        """Calibrate ``samples`` with the fitted calibration."""
        return self._check_fitted().apply(samples)

    def fit_transform(self, samples: Any) -> np.ndarray:
        """``fit(samples)`` then ``transform(samples)``."""
        return self.fit(samples).transform(samples)

    def fit(self, samples: Any) -> BaseCalibrator:  # pragma: no cover - abstract
        raise NotImplementedError
