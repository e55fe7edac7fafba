"""Statistics of angle errors, as the seed reports them (tables 1.3 and 1.4).

An error is ``measured - reference`` wrapped to ``(-180°, 180°]``, so that 179.66° against
a reference of 180° is −0.34°, not 359.66°. Angles are degrees (``docs/conventions.md``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..conventions import wrap180
from ..errors import InputError

__all__ = ["AngleErrorStats", "angle_errors", "angle_error_stats"]


def _angles(values: Any, name: str) -> np.ndarray:
    try:
        array = np.array(values, dtype=float, copy=True).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be angles in degrees; could not convert: {exc}") from None
    if np.any(np.isinf(array)):
        raise InputError(f"{name} has infinite values; use NaN for a missing angle")
    return array


def angle_errors(reference_deg: Any, measured_deg: Any) -> np.ndarray:
    """``measured - reference`` per sample, wrapped to ``(-180, 180]`` degrees.

    Examples
    --------
    >>> angle_errors([180.0, 10.0], [-179.33, 355.0]).round(6)
    array([  0.67, -15.  ])
    """
    reference = _angles(reference_deg, "reference_deg")
    measured = _angles(measured_deg, "measured_deg")
    if reference.shape != measured.shape:
        raise InputError(
            f"reference_deg and measured_deg must have the same length; got {reference.size} and {measured.size}"
        )
    return wrap180(measured - reference)


@dataclasses.dataclass(frozen=True)
class AngleErrorStats:
    """Summary of angle errors in degrees.

    Attributes
    ----------
    mean_deg : float
        Mean error (the bias; the seed's μ).
    std_deg : float
        Sample standard deviation (n − 1; the seed's σ); NaN when n < 2.
    rms_deg : float
        Root mean square error (bias and spread together).
    max_abs_deg : float
        Largest |error|.
    n : int
        Number of pairs used (both angles defined).
    n_undefined : int
        Pairs skipped because an angle was NaN (e.g. heading at gimbal lock).
    bias_removed : bool
        Whether the mean was subtracted before ``rms_deg`` and ``max_abs_deg``.
    """

    mean_deg: float
    std_deg: float
    rms_deg: float
    max_abs_deg: float
    n: int
    n_undefined: int = 0
    bias_removed: bool = False

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready mapping."""
        return dataclasses.asdict(self)


def angle_error_stats(reference_deg: Any, measured_deg: Any, *, remove_bias: bool = False) -> AngleErrorStats:
    """Mean, sample standard deviation, RMS, max |error| and n of ``measured - reference``.

    Errors are wrapped to ``(-180, 180]``; pairs with a NaN angle are skipped and counted
    in ``n_undefined``. With ``remove_bias=True`` the mean is subtracted first (the seed's
    suggestion: "restar a la medida realizada el error promedio"), so ``rms_deg`` and
    ``max_abs_deg`` describe what remains, wrapped to ``(-180, 180]`` again (an error of
    170° less a bias of −85° is −105°, not 255°); ``mean_deg`` still reports the bias removed.

    Examples
    --------
    >>> s = angle_error_stats([0.0, 90.0, 180.0], [-2.0, 87.0, -178.0])
    >>> s.mean_deg, round(s.std_deg, 6), s.n
    (-1.0, 2.645751, 3)
    >>> angle_error_stats([0.0] * 4, [-170.0, -170.0, -170.0, 170.0], remove_bias=True).max_abs_deg  # 255 unwrapped
    105.0
    """
    errors = angle_errors(reference_deg, measured_deg)
    defined = ~np.isnan(errors)
    errors = errors[defined]
    n = int(errors.size)
    if n == 0:
        raise InputError("no pair of reference and measured angles is defined (all are NaN or the lists are empty)")
    mean = float(np.mean(errors))
    std = float(np.std(errors, ddof=1)) if n > 1 else float("nan")
    residual = wrap180(errors - mean) if remove_bias else errors
    return AngleErrorStats(
        mean_deg=mean,
        std_deg=std,
        rms_deg=float(np.sqrt(np.mean(residual**2))),
        max_abs_deg=float(np.max(np.abs(residual))),
        n=n,
        n_undefined=int(np.count_nonzero(~defined)),
        bias_removed=bool(remove_bias),
    )
