"""The demo job: the seed's second method on the bundled recording, both matrix forms.

The bundled recording is the seed's experiment simulated (so the truth is known): a
hand-tumbled sweep and the 18 table positions of an HMC5883 at Montevideo, 2012.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .data import demo_path
from .fit import EllipsoidCalibrator
from .io import SensorLog, read_log
from .model import Calibration
from .quality import Quality, assess
from .simulate import SEED_MAGNETOMETER, MONTEVIDEO_2012_FIELD_NED_UT

__all__ = ["DemoFit", "DemoResult", "run_demo", "rotation_between"]


def rotation_between(fitted: Calibration, truth: Calibration) -> float:
    """Angle in degrees of ``K_fit K_true⁻¹``'s rotation: how far the fitted calibrated
    frame is turned from the true body frame (after removing scale)."""
    relative = fitted.soft_iron_matrix @ np.linalg.inv(truth.soft_iron_matrix)
    return Calibration(np.zeros(3), relative).rotation_deg


@dataclasses.dataclass(frozen=True)
class DemoFit:
    """One matrix form's result."""

    form: str
    calibration: Calibration
    quality_sweep: Quality
    quality_table: Quality
    rotation_from_truth_deg: float


@dataclasses.dataclass(frozen=True)
class DemoResult:
    """Everything the demo prints and writes."""

    sweep: SensorLog
    table: SensorLog
    truth: Calibration
    fits: tuple[DemoFit, ...]


def run_demo() -> DemoResult:
    """Fit the bundled sweep with both matrix forms and evaluate each as the seed does."""
    sweep = read_log(demo_path("sweep"))
    table = read_log(demo_path("table"))
    truth = SEED_MAGNETOMETER.true_calibration(earth_field=float(np.linalg.norm(MONTEVIDEO_2012_FIELD_NED_UT)))
    fits = []
    for form in ("symmetric", "cholesky"):
        calibrator = EllipsoidCalibrator(matrix=form).fit(sweep.magnetometer)
        calibration = calibrator.calibration_
        fits.append(
            DemoFit(
                form=form,
                calibration=calibration,
                quality_sweep=assess(calibration, sweep.magnetometer, condition_number=calibrator.condition_number_),
                quality_table=assess(calibration, table.magnetometer),
                rotation_from_truth_deg=rotation_between(calibration, truth),
            )
        )
    return DemoResult(sweep=sweep, table=table, truth=truth, fits=tuple(fits))
