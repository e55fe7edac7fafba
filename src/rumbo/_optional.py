"""Optional dependencies: import a field library or say exactly which extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import RumboError

__all__ = ["MissingExtraError", "require"]


class MissingExtraError(RumboError, ImportError):
    """A feature needs an optional dependency that is not installed."""


def require(module: str, extra: str, feature: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingExtraError` naming ``pip install rumbo[extra]``.

    Examples
    --------
    >>> require("json", "none", "tests").__name__
    'json'
    >>> require("no_such_module_rumbo", "ulog", "reading PX4 ULog files")
    Traceback (most recent call last):
    ...
    rumbo._optional.MissingExtraError: reading PX4 ULog files needs the no_such_module_rumbo package; install it with: pip install 'rumbo[ulog]'
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        package = module.split(".")[0]
        raise MissingExtraError(
            f"{feature} needs the {package} package; install it with: pip install 'rumbo[{extra}]'"
        ) from None
