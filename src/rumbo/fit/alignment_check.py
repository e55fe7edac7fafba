"""Is a gravity alignment worth applying? Judged on data it was not fitted to.

:func:`~rumbo.fit.alignment.align_to_gravity` finds the rotation that makes the dip (the
angle between gravity and the field) constant over the quasi-static samples. On a real
log the accelerometer also measures motion, and a rotation fitted to that motion makes
headings worse while its residual-based uncertainty looks tiny (its errors are not
independent). :func:`check_gravity_alignment` therefore cuts the log into :data:`FOLDS`
consecutive time blocks and, for each, fits the alignment on the others and measures the
dip spread of the block's own quasi-static samples with and without it. The alignment
is applied only when

- it reduces the held-out dip spread by more than that reduction's standard error
  (over the blocks), and
- its rotation is known to :data:`MAX_UNCERTAINTY_DEG` on its weakest axis, taking the
  larger of the fit's own standard deviation and the block jackknife's (the spread of the
  rotations fitted without each block), which also sees errors that are not independent.

Otherwise the unaligned calibration is kept and the reason is one sentence.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..errors import DegenerateDataError
from ..model import Calibration
from ._geometry import angle_between, unit
from .alignment import MIN_STATIC, Alignment, align_to_gravity
from .rest import static_mask

__all__ = ["AlignmentCheck", "check_gravity_alignment", "FOLDS", "MAX_UNCERTAINTY_DEG", "MIN_HELD_OUT"]

#: Consecutive time blocks.
FOLDS = 5
#: Largest standard deviation of the rotation about its weakest axis that is applied, degrees.
MAX_UNCERTAINTY_DEG = 0.5
#: Fewest quasi-static samples a held-out block needs to count.
MIN_HELD_OUT = 10


@dataclasses.dataclass(frozen=True, eq=False)
class AlignmentCheck:
    """The verdict on a gravity alignment.

    Attributes
    ----------
    applied : bool
        Whether the alignment passed both tests.
    reason : str
        One sentence: why it was applied or refused.
    alignment : Alignment or None
        The alignment fitted on every sample (None when it could not be fitted).
    reduction_deg, reduction_error_deg : float
        Mean reduction of the held-out dip spread (unaligned minus aligned, degrees) and
        its standard error over the blocks (NaN when not measured).
    uncertainty_deg : float
        Standard deviation of the rotation about its weakest axis: the larger of the fit's
        own and the block jackknife's (NaN when not measured).
    blocks : int
        Blocks whose quasi-static samples were judged.
    """

    applied: bool
    reason: str
    alignment: Alignment | None
    reduction_deg: float = math.nan
    reduction_error_deg: float = math.nan
    uncertainty_deg: float = math.nan
    blocks: int = 0

    def to_dict(self) -> dict[str, Any]:
        def number(value: float) -> float | None:
            return None if math.isnan(value) else value

        return {
            "applied": self.applied,
            "reason": self.reason,
            "held_out_dip_spread_reduction_deg": number(self.reduction_deg),
            "reduction_std_error_deg": number(self.reduction_error_deg),
            "uncertainty_deg": number(self.uncertainty_deg),
            "blocks": self.blocks,
        }


def _dips(calibration: Calibration, magnetometer: np.ndarray, down: np.ndarray) -> np.ndarray:
    return 90.0 - np.degrees(angle_between(down, unit(calibration.apply(magnetometer))))


def check_gravity_alignment(
    calibration: Calibration,
    magnetometer: Any,
    accelerometer: Any,
    *,
    time: Any = None,
    max_rate_dps: float | None = 10.0,
    **options: Any,
) -> AlignmentCheck:
    """Fit the gravity alignment of ``calibration`` and judge it on held-out time blocks.

    ``options`` go to :func:`~rumbo.fit.alignment.align_to_gravity` (``inclination_deg``,
    ``accelerometer_calibration``, ...).

    Examples
    --------
    A board mounted 4° off its magnetometer, turned through many poses at rest:

    >>> from rumbo.fit import EllipsoidCalibrator
    >>> from rumbo.sim import Accelerometer, Magnetometer, simulate_recording
    >>> sensor = Magnetometer(hard_iron=[30, -12, 5], misalignment_deg=[1, -2, 4], noise=0.05)
    >>> rec = simulate_recording(sensor, n=3000, accelerometer=Accelerometer(noise=0.003), seed=2)
    >>> fitted = EllipsoidCalibrator().fit(rec.magnetometer).calibration_
    >>> check = check_gravity_alignment(fitted, rec.magnetometer, rec.accelerometer, max_rate_dps=None)
    >>> check.applied, round(check.alignment.angle_deg, 0)
    (True, 5.0)
    """
    from scipy.spatial.transform import Rotation

    m = np.asarray(magnetometer, dtype=float)
    a = np.asarray(accelerometer, dtype=float)
    t = None if time is None else np.asarray(time, dtype=float)
    try:
        full = align_to_gravity(calibration, m, a, time=t, max_rate_dps=max_rate_dps, **options)
    except DegenerateDataError as exc:
        return AlignmentCheck(False, f"the alignment cannot be fitted: {exc}", None)
    used_a = a if options.get("accelerometer_calibration") is None else options["accelerometer_calibration"].apply(a)
    down = unit(-used_a)
    static = static_mask(used_a, time=t, max_rate_dps=max_rate_dps, directions=unit(calibration.apply(m)))
    blocks = np.minimum((np.arange(len(m)) * FOLDS) // len(m), FOLDS - 1)
    reductions, rotations = [], []
    for block in range(FOLDS):
        held = blocks == block
        judged = held & static
        if np.count_nonzero(~held) < MIN_STATIC:
            continue
        try:
            fold = align_to_gravity(
                calibration,
                m[~held],
                a[~held],
                time=None if t is None else t[~held],
                max_rate_dps=max_rate_dps,
                **options,
            )
        except DegenerateDataError:
            continue
        rotations.append(Rotation.from_matrix(fold.rotation @ full.rotation.T).as_rotvec())
        if np.count_nonzero(judged) >= MIN_HELD_OUT:
            before = np.std(_dips(calibration, m[judged], down[judged]), ddof=1)
            after = np.std(_dips(fold.calibration, m[judged], down[judged]), ddof=1)
            reductions.append(before - after)
    if len(rotations) < FOLDS - 1 or len(reductions) < 3:
        return AlignmentCheck(
            False,
            f"the alignment could be fitted without only {len(rotations)} of the {FOLDS} time blocks and judged on "
            f"{len(reductions)}: the quasi-static samples are too few or too alike to trust it; pause in several "
            "tilted orientations while recording",
            full,
            blocks=len(reductions),
        )
    k = len(rotations)
    spread = np.array(rotations) - np.mean(rotations, axis=0)
    jackknife = np.degrees(np.sqrt(max(np.linalg.eigvalsh((k - 1) / k * spread.T @ spread).max(), 0.0)))
    uncertainty = float(max(jackknife, full.worst_uncertainty_deg))
    reduction = float(np.mean(reductions))
    error = float(np.std(reductions, ddof=1) / np.sqrt(len(reductions)))
    numbers = dict(
        reduction_deg=reduction, reduction_error_deg=error, uncertainty_deg=uncertainty, blocks=len(reductions)
    )
    measured = (
        f"held-out dip spread {'reduced' if reduction > 0 else 'changed'} by {reduction:+.2f} ± {error:.2f}° over "
        f"{len(reductions)} time blocks; rotation {full.angle_deg:.2f}° ± {uncertainty:.2g}° on its weakest axis"
    )
    if not reduction > error:
        return AlignmentCheck(
            False,
            f"the alignment does not make the dip steadier on data it was not fitted to ({measured})",
            full,
            **numbers,
        )
    if not uncertainty <= MAX_UNCERTAINTY_DEG:
        return AlignmentCheck(
            False,
            f"the alignment is too uncertain to apply (limit {MAX_UNCERTAINTY_DEG:g}°; {measured}): record more quasi-static "
            "samples at varied tilts",
            full,
            **numbers,
        )
    return AlignmentCheck(
        True, f"the alignment makes the dip steadier on data it was not fitted to ({measured})", full, **numbers
    )
