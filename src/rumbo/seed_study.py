"""The demo job: the seed's whole study on the bundled recording, and rumbo's answer to it.

The bundled recording is the seed's experiment simulated (so the truth is known): a
hand-tumbled sweep and the 18 table positions of an HMC5883 at Montevideo, 2012, with
accelerometer readings. The demo calibrates it four ways —

- the seed's second method: an ellipsoid fit with the upper-triangular (Cholesky) K;
- the same ellipsoid with rumbo's default symmetric K;
- the seed's first method: full K from the known table poses and the WMM field;
- rumbo's answer: the ellipsoid aligned to the body with gravity (the dip is constant);

— and evaluates each as the seed does: a sphere fit of the calibrated sweep (§1.4.3, so the
first method is applied to the second's data), and the tilt-compensated true heading at the
table positions against their known yaw (its tables 1.3 and 1.4).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from .assess.angle_errors import AngleErrorStats, angle_error_stats
from .assess.quality import Quality, assess
from .data import demo_path
from .earth.geomag import GeomagneticField, field
from .io import SensorLog, read_log
from .model import Calibration
from .orientation.level_frame import DegenerateSampleWarning
from .orientation.per_sample import orient
from .pipeline import EarthField, Settings, calibrate
from .sim import SEED_MAGNETOMETER

__all__ = ["DemoFit", "DemoResult", "run_demo", "rotation_between", "table_heading_errors", "DEMO_SITE"]

#: Where and when the bundled recording was "taken": Montevideo, sea level, mid 2012.
DEMO_SITE = {"latitude_deg": -34.9011, "longitude_deg": -56.1645, "altitude_m": 0.0, "date": "2012-07-01"}


def rotation_between(fitted: Calibration, truth: Calibration) -> float:
    """Angle in degrees of ``K_fit K_true⁻¹``'s rotation: how far the fitted calibrated
    frame is turned from the true body frame (after removing scale)."""
    relative = fitted.soft_iron_matrix @ np.linalg.inv(truth.soft_iron_matrix)
    return Calibration(np.zeros(3), relative).rotation_deg


def table_heading_errors(calibration: Calibration, table: SensorLog, declination_deg: float) -> AngleErrorStats:
    """True heading at the table positions against their known yaw (the seed's tables 1.3/1.4).

    Where the board stands on end (positions 1–6) the forward heading is undefined; the
    heading of the nose pitched back to level is used there, as the seed's tables do.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DegenerateSampleWarning)
        result = orient(table.accelerometer, calibration.apply(table.magnetometer), declination_deg)
    measured = np.where(np.isnan(result.true_heading_deg), result.true_on_end_heading_deg, result.true_heading_deg)
    return angle_error_stats(table.extra["yaw_deg"], measured)


@dataclasses.dataclass(frozen=True)
class DemoFit:
    """One calibration of the demo and its evaluation."""

    name: str
    label: str
    calibration: Calibration
    quality_sweep: Quality
    rotation_from_truth_deg: float
    heading: AngleErrorStats


@dataclasses.dataclass(frozen=True)
class DemoResult:
    """Everything the demo prints and writes; ``trusted`` is the recommended (gravity-aligned)
    calibration's quality with the trust findings of its ellipsoid fit."""

    sweep: SensorLog
    table: SensorLog
    truth: Calibration
    site: GeomagneticField
    fits: tuple[DemoFit, ...]
    trusted: Quality

    def fit(self, name: str) -> DemoFit:
        """The fit called ``name``: cholesky, symmetric, orientations or gravity."""
        return next(item for item in self.fits if item.name == name)


def run_demo() -> DemoResult:
    """Calibrate the bundled recording four ways and evaluate each as the seed does."""
    sweep = read_log(demo_path("sweep"))
    table = read_log(demo_path("table"))
    site = field(**DEMO_SITE)
    truth = SEED_MAGNETOMETER.true_calibration(earth_field=site.total_nT / 1000.0)
    symmetric = calibrate(sweep, Settings(inclination_deg=site.inclination_deg))
    cholesky = calibrate(sweep, Settings(matrix="cholesky"))
    known = calibrate(table, Settings(method="orientations", earth_field=EarthField.from_model(site, "uT")))
    # the simulated hand never pauses, so every sample with |a| near 1 g counts as static
    aligned = calibrate(sweep, Settings(align="gravity", inclination_deg=site.inclination_deg, max_rate_dps=None))
    condition = symmetric.calibrator.condition_number_
    candidates = (
        (
            "cholesky",
            "seed method 2: ellipsoid, Cholesky K",
            cholesky.calibration,
            cholesky.calibrator.condition_number_,
        ),
        ("symmetric", "ellipsoid, symmetric K (rumbo's default)", symmetric.calibration, condition),
        ("orientations", "seed method 1: known table poses", known.calibration, None),
        ("gravity", "ellipsoid aligned with gravity (rumbo)", aligned.calibration, condition),
    )
    fits = tuple(
        DemoFit(
            name=name,
            label=label,
            calibration=calibration,
            quality_sweep=assess(calibration, sweep.magnetometer, condition_number=number),
            rotation_from_truth_deg=rotation_between(calibration, truth),
            heading=table_heading_errors(calibration, table, site.declination_deg),
        )
        for name, label, calibration, number in candidates
    )
    return DemoResult(sweep=sweep, table=table, truth=truth, site=site, fits=fits, trusted=aligned.quality)
