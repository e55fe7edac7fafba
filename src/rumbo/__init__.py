"""rumbo: magnetometer calibration and heading you can trust.

The model, written once: ``calibrated = soft_iron_matrix @ (raw - hard_iron_offset)``
(see :class:`rumbo.Calibration`). The package's folders are the steps of the data's way:
``io`` (logs in) → ``fit`` (calibrators and the model table) → ``assess`` (quality,
trust, uncertainty) → ``orientation`` and ``earth`` (heading, attitude, the Earth's
field) → ``export``, ``report``, ``plot``, ``cli``; :func:`rumbo.pipeline.calibrate`
runs the whole way for every command.

The names below are imported when first used, so ``import rumbo`` (and ``rumbo --version``)
costs almost nothing.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: Public name → (module, attribute or None for the module itself).
_PUBLIC = {
    "Calibration": ("rumbo.model", "Calibration"),
    "SphereCalibrator": ("rumbo.fit", "SphereCalibrator"),
    "EllipsoidCalibrator": ("rumbo.fit", "EllipsoidCalibrator"),
    "OrientationCalibrator": ("rumbo.fit", "OrientationCalibrator"),
    "Settings": ("rumbo.pipeline", "Settings"),
    "calibrate": ("rumbo.pipeline", "calibrate"),
    "attitude": ("rumbo.orientation.attitude", None),
    "heading": ("rumbo.orientation.heading", None),
    "errors": ("rumbo.errors", None),
}

__all__ = [*_PUBLIC, "__version__"]


def __getattr__(name: str) -> Any:
    try:
        module, attribute = _PUBLIC[name]
    except KeyError:
        raise AttributeError(f"module 'rumbo' has no attribute {name!r}") from None
    value = importlib.import_module(module)
    if attribute is not None:
        value = getattr(value, attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
