"""The motors' field as multicopter builders know it: a percentage of the Earth's field.

ArduPilot's ``compassmot`` reports the interference at the largest current it saw as a
percentage of the expected field (``|COMPASS_MOT| · I_max / |B_earth|``) and calls below
30 % acceptable and above 60 % bad (``LIMITS["interference_percent"]``). rumbo reports the
same number for a fitted term, ``|K d s_peak| / F`` with ``s_peak`` the log's largest
current (or throttle), per calibrated axis and in total, with advice when it is large
and its standard error when the fit gave one.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..model import Calibration
from .grading import VERDICTS, grade
from .quality import Quality

__all__ = ["InterferenceReport", "interference_report", "with_interference", "SOURCE_UNITS"]

#: How each source is written after a number: amperes, or the throttle's fraction.
SOURCE_UNITS = {"current": "A", "throttle": "throttle"}
_WORDS = {"current": "battery current", "throttle": "throttle"}


@dataclasses.dataclass(frozen=True, eq=False)
class InterferenceReport:
    """The motors' field of a calibration on a log.

    Attributes
    ----------
    source : {"current", "throttle"}
    per_unit : ndarray, shape (3,)
        ``d``, raw units per ampere (or per full throttle).
    per_unit_std : ndarray or None
        Its standard errors (None for a calibration judged on a log it was not fitted to).
    raw_units : str
    source_peak, source_min, source_max, source_std : float
        The log's largest ``|s|``, its range and its standard deviation.
    at_peak_percent : ndarray, shape (3,)
        ``K d s_peak / F`` per calibrated axis, percent of the Earth's field (signed).
    std_percent : float or None
        Largest standard error of the interference at the peak, percent of the field.
    offset_correlation : float or None
        Largest correlation of ``d`` with the hard-iron offset (at zero source).
    condition_number : float or None
        Of the joint fit's information matrix.
    """

    source: str
    per_unit: np.ndarray
    per_unit_std: np.ndarray | None
    raw_units: str
    source_peak: float
    source_min: float
    source_max: float
    source_std: float
    at_peak_percent: np.ndarray
    std_percent: float | None = None
    offset_correlation: float | None = None
    condition_number: float | None = None

    @property
    def percent(self) -> float:
        """``|K d s_peak| / F`` in percent: compassmot's interference number."""
        return float(np.linalg.norm(self.at_peak_percent))

    @property
    def peak_words(self) -> str:
        """The peak source, e.g. ``"38.2 A"`` or ``"throttle 0.92"``."""
        if self.source == "current":
            return f"{self.source_peak:.1f} A"
        return f"throttle {self.source_peak:.2f}"

    @property
    def significant(self) -> bool:
        """Whether the interference is larger than twice its standard error (True without one)."""
        return self.std_percent is None or self.percent > 2.0 * self.std_percent

    def warning(self) -> tuple[int, str] | None:
        """``(grade, message)`` when the interference is marginal or poor, else None."""
        level = grade("interference_percent", self.percent)
        if not level:
            return None
        where = f"the motors' field reaches {self.percent:.0f}% of the Earth's field at {self.peak_words}"
        if level == 1:
            verdict = "marginal (ArduPilot's compassmot accepts below 30%, calls above 60% bad)"
            rest = (
                "the compensation removes it only as far as the field is linear in the "
                f"{_WORDS[self.source]} and the {_WORDS[self.source]} is measured"
            )
        else:
            verdict = "bad (above 60%, as ArduPilot's compassmot grades it)"
            rest = "no compensation makes such a compass trustworthy in flight"
        return level, (
            f"{where}: {verdict}; {rest}: move the compass away from the power leads, ESCs and motors (on a GPS "
            "mast), twist each battery and motor lead pair together and route them away from it"
        )

    def note(self) -> str | None:
        """A note when the interference is no larger than its own uncertainty."""
        if self.significant:
            return None
        return (
            f"the motors' field is not distinguishable from zero in this log ({self.percent:.2g}% ± "
            f"{self.std_percent:.2g}% of the field at {self.peak_words}): compensating it changes little"
        )


def interference_report(calibration: Calibration, source: Any, estimate: Any = None) -> InterferenceReport:
    """The report of ``calibration``'s interference term on a log whose source values are
    ``source``; ``estimate`` (a :class:`rumbo.fit.interference.InterferenceEstimate`) adds
    the fit's uncertainty.

    Examples
    --------
    >>> cal = Calibration(np.zeros(3), np.eye(3) / 500.0, interference=[2.0, 0.0, 4.0], interference_source="current")
    >>> report = interference_report(cal, np.linspace(0.5, 40.0, 100))
    >>> np.round(report.at_peak_percent, 1), round(report.percent, 1), report.warning()[0]
    (array([16.,  0., 32.]), 35.8, 1)
    """
    values = np.asarray(source, dtype=float).reshape(-1)
    peak = float(np.abs(values).max()) if values.size else 0.0
    per_unit = np.asarray(calibration.interference, dtype=float)
    at_peak = 100.0 * peak * (calibration.soft_iron_matrix @ per_unit) / calibration.field_strength
    return InterferenceReport(
        source=str(calibration.interference_source),
        per_unit=per_unit,
        per_unit_std=None if estimate is None else estimate.std,
        raw_units=calibration.raw_units,
        source_peak=peak,
        source_min=float(values.min()) if values.size else 0.0,
        source_max=float(values.max()) if values.size else 0.0,
        source_std=float(values.std()) if values.size else 0.0,
        at_peak_percent=at_peak,
        std_percent=None if estimate is None else estimate.std_percent,
        offset_correlation=None if estimate is None else estimate.offset_correlation,
        condition_number=None if estimate is None else estimate.condition_number,
    )


def with_interference(quality: Quality, report: InterferenceReport) -> Quality:
    """``quality`` carrying ``report``, its warning and the worse verdict."""
    warning = report.warning()
    if warning is None:
        return dataclasses.replace(quality, interference=report)
    level, message = warning
    return dataclasses.replace(
        quality,
        interference=report,
        warnings=quality.warnings + (message,),
        verdict=VERDICTS[max(VERDICTS.index(quality.verdict), level)],
    )
