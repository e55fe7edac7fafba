"""The one grading table: every graded number's limits, and the verdicts.

Each graded quantity has a *marginal* and a *poor* limit; :func:`grade` places a value
against them (0 good, 1 marginal, 2 poor) and a verdict is the worst grade of all.
"""

from __future__ import annotations

import dataclasses

__all__ = ["Limit", "LIMITS", "VERDICTS", "grade", "verdict_of"]

#: Grade names, by grade.
VERDICTS = ("good", "marginal", "poor")


@dataclasses.dataclass(frozen=True)
class Limit:
    """Marginal and poor limits of one number; ``higher_is_better`` for coverage-like ones."""

    marginal: float
    poor: float
    higher_is_better: bool = False


#: Every graded number, by its key in :mod:`rumbo.assess.reported_numbers`.
LIMITS = {
    # share of the sphere of field directions holding samples
    "coverage_fraction": Limit(0.65, 0.40, higher_is_better=True),
    # std of |calibrated| in % of the field: a good sensor is near 1 %
    "radial_spread_percent": Limit(2.0, 5.0),
    # |centre of the sphere through the calibrated samples|, in field units
    "centre_offset": Limit(0.02, 0.05),
    # share of samples a robust fit set aside as disturbed
    "rejected_fraction": Limit(0.2, 0.5),
    # RMS heading error the calibration's own uncertainty causes, degrees
    "heading_error_deg": Limit(1.0, 3.0),
    # the hard-iron offset's largest standard error, % of the field
    "offset_std_percent": Limit(1.0, 3.0),
    # the motors' field at the log's largest current (or throttle), % of the Earth's field:
    # ArduPilot's compassmot grades below 30 % acceptable and above 60 % bad
    "interference_percent": Limit(30.0, 60.0),
}


def grade(key: str, value: float) -> int:
    """0 (good), 1 (marginal) or 2 (poor) for ``value`` against ``LIMITS[key]``.

    Examples
    --------
    >>> grade("coverage_fraction", 0.9), grade("coverage_fraction", 0.5), grade("radial_spread_percent", 6.0)
    (0, 1, 2)
    """
    limit = LIMITS[key]
    if limit.higher_is_better:
        return 2 if value < limit.poor else 1 if value < limit.marginal else 0
    return 2 if value > limit.poor else 1 if value > limit.marginal else 0


def verdict_of(grades: list[int] | tuple[int, ...]) -> str:
    """The verdict of several grades: the worst one (``"good"`` for none)."""
    return VERDICTS[max(grades, default=0)]
