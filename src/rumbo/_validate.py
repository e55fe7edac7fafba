"""Input checks shared by the library: one place that turns user arrays into float64."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InputError

__all__ = ["as_vectors", "as_vector", "as_matrix", "as_series"]


def as_vectors(values: Any, name: str, *, min_samples: int = 1) -> np.ndarray:
    """Return ``values`` as a new C-contiguous float64 array of shape (N, 3).

    Accepts lists, ints, float32 and a single 3-vector (N = 1). Never returns a view of
    the caller's array, so nothing downstream can mutate it.
    """
    try:
        array = np.array(values, dtype=np.float64, copy=True, order="C")
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers shaped (N, 3); could not convert: {exc}") from None
    if array.ndim == 1 and array.shape[0] == 3:
        array = array.reshape(1, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise InputError(f"{name} must have shape (N, 3); got shape {array.shape}")
    n = array.shape[0]
    if n < min_samples:
        raise InputError(
            f"{name} has {n} sample{'s' if n != 1 else ''}; at least {min_samples} are needed "
            "(record more orientations)"
        )
    finite = np.isfinite(array).all(axis=1)
    if not finite.all():
        bad = np.flatnonzero(~finite)
        raise InputError(
            f"{name} has {bad.size} sample{'s' if bad.size != 1 else ''} with NaN or infinite values "
            f"(first at index {bad[0]}); remove or repair them"
        )
    return array


def as_vector(values: Any, name: str, size: int = 3) -> np.ndarray:
    """Return a finite float64 vector of length ``size``."""
    try:
        array = np.array(values, dtype=np.float64, copy=True).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be {size} numbers; could not convert: {exc}") from None
    if array.shape != (size,):
        raise InputError(f"{name} must be {size} numbers; got {array.size}")
    if not np.isfinite(array).all():
        raise InputError(f"{name} must be finite; got {array.tolist()}")
    return array


def as_matrix(values: Any, name: str) -> np.ndarray:
    """Return a finite float64 3×3 matrix."""
    try:
        array = np.array(values, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a 3×3 matrix of numbers; could not convert: {exc}") from None
    if array.shape != (3, 3):
        raise InputError(f"{name} must be a 3×3 matrix; got shape {array.shape}")
    if not np.isfinite(array).all():
        raise InputError(f"{name} must be finite")
    return array


def as_series(values: Any, name: str, count: int) -> np.ndarray:
    """Return ``count`` finite float64 values, one per sample (a new array), or a clear error."""
    try:
        array = np.array(values, dtype=np.float64, copy=True).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"the {name} must be numbers, one per sample; could not convert: {exc}") from None
    if array.shape != (count,):
        raise InputError(f"the {name} must have one value per sample ({count}); got {array.size}")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise InputError(
            f"the {name} is unknown (NaN or infinite) at {bad.size} sample{'s' if bad.size != 1 else ''} "
            f"(first at index {bad[0]}); drop those samples"
        )
    return array
