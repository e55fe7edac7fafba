"""The estimator contract every calibrator follows (scikit-learn's, in small).

``__init__`` only stores keyword settings; ``fit(X)`` validates, learns and returns
``self``; learned attributes end in ``_``; ``calibration_`` holds the resulting
:class:`~rumbo.model.Calibration`; using an unfitted calibrator raises
:class:`~rumbo.errors.NotFittedError`.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from ..errors import InputError, NotFittedError
from ..model import Calibration

__all__ = ["BaseCalibrator", "MIN_SAMPLES"]

#: Fewest samples any fit accepts (the full ellipsoid has 9 free parameters).
MIN_SAMPLES = 10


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

    def set_params(self, **params: Any) -> "BaseCalibrator":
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

    def fit(self, samples: Any) -> "BaseCalibrator":  # pragma: no cover - abstract
        raise NotImplementedError
