"""Two calibrations on the same data, side by side (the seed's §1.4.3, as a function).

Each calibration is applied to the same raw samples, the result normalised by its field
strength and a sphere fitted to it (centre, radius, mean and spread of the radius
error, as the seed reports them). Then what separates them: the rotation between their
calibrated frames, and what it does to heading on these samples.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from .._validate import as_vectors
from ..errors import InputError
from ..model import Calibration
from ..orientation.heading import tilt_compensated
from .angle_errors import AngleErrorStats, angle_error_stats
from .quality import SphereFit, fit_sphere

__all__ = ["Comparison", "compare", "relative_rotation"]


@dataclasses.dataclass(frozen=True, eq=False)
class Comparison:
    """What :func:`compare` found.

    Attributes
    ----------
    spheres : tuple of SphereFit
        Sphere fit of each calibration's normalised output (A, B).
    rotation : ndarray, shape (3, 3)
        Rotation from B's calibrated frame to A's (the orthogonal part of
        ``(K_A / F_A)(K_B / F_B)⁻¹``).
    angle_deg : float
        Its angle.
    axis : ndarray, shape (3,)
        Its unit axis (zeros when the angle is 0).
    heading : AngleErrorStats
        Heading with A minus heading with B, per sample, wrapped to (−180, 180].
    heading_basis : str
        ``"accelerometer"`` (tilt from the log's accelerometer) or ``"level"`` (the board
        assumed level, when the log has no accelerometer).
    """

    spheres: tuple[SphereFit, SphereFit]
    rotation: np.ndarray
    angle_deg: float
    axis: np.ndarray
    heading: AngleErrorStats
    heading_basis: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "sphere_fit": [sphere.to_dict() for sphere in self.spheres],
            "rotation_b_to_a": self.rotation.tolist(),
            "rotation_angle_deg": self.angle_deg,
            "rotation_axis": self.axis.tolist(),
            "heading_a_minus_b": self.heading.to_dict(),
            "heading_basis": self.heading_basis,
        }


def relative_rotation(calibration_a: Calibration, calibration_b: Calibration) -> np.ndarray:
    """The rotation taking B's calibrated frame to A's (scale and shape removed).

    Examples
    --------
    >>> turn = Rotation.from_euler("z", 5, degrees=True).as_matrix()
    >>> a = Calibration(np.zeros(3), 2.0 * turn @ np.diag([1.0, 1.1, 0.9]), field_strength=2.0)
    >>> b = Calibration(np.zeros(3), np.diag([1.0, 1.1, 0.9]))
    >>> round(float(np.degrees(Rotation.from_matrix(relative_rotation(a, b)).magnitude())), 6)
    5.0
    """
    matrix_a = calibration_a.soft_iron_matrix / calibration_a.field_strength
    matrix_b = calibration_b.soft_iron_matrix / calibration_b.field_strength
    rotation, _ = Calibration(np.zeros(3), matrix_a @ np.linalg.inv(matrix_b)).polar()
    if np.linalg.det(rotation) < 0:
        raise InputError("the two calibrations differ by a reflection (one mirrors the sensor frame); refit that one")
    return rotation


def compare(
    calibration_a: Calibration,
    calibration_b: Calibration,
    raw: Any,
    accelerometer: Any = None,
    *,
    sources: Mapping[str, Any] | None = None,
) -> Comparison:
    """Apply both calibrations to ``raw`` (N×3) and compare them.

    ``accelerometer`` (N×3, optional) gives the tilt for the heading comparison;
    without it the board is assumed level. ``sources`` maps ``"current"`` and
    ``"throttle"`` to the samples' values, for a calibration with a motors' field.

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> rec = simulate_recording(Magnetometer(hard_iron=[5, 0, 0]), n=500, seed=0)
    >>> truth = rec.truth
    >>> turned = Calibration(truth.hard_iron_offset,
    ...                      Rotation.from_euler("z", 3, degrees=True).as_matrix() @ truth.soft_iron_matrix)
    >>> result = compare(turned, truth, rec.magnetometer)
    >>> round(result.angle_deg, 6), round(result.heading.mean_deg, 6), result.heading_basis
    (3.0, -3.0, 'level')
    """
    samples = as_vectors(raw, "raw samples", min_samples=4)
    if accelerometer is None:
        tilt = np.tile([0.0, 0.0, -1.0], (len(samples), 1))
        basis = "level"
    else:
        tilt = as_vectors(accelerometer, "accelerometer")
        if len(tilt) != len(samples):
            raise InputError(f"raw samples has {len(samples)} rows but accelerometer has {len(tilt)}")
        basis = "accelerometer"
    given = sources or {}
    calibrated = [
        calibration.apply(samples, given.get(calibration.interference_source))
        for calibration in (calibration_a, calibration_b)
    ]
    spheres = tuple(fit_sphere(c / cal.field_strength) for c, cal in zip(calibrated, (calibration_a, calibration_b)))
    with warnings.catch_warnings():  # samples with no heading (nose vertical, field along gravity) are undefined
        warnings.simplefilter("ignore")
        headings = [tilt_compensated(tilt, c) for c in calibrated]
    rotation = relative_rotation(calibration_a, calibration_b)
    vector = Rotation.from_matrix(rotation).as_rotvec()
    angle = float(np.linalg.norm(vector))
    return Comparison(
        spheres=spheres,  # type: ignore[arg-type]
        rotation=rotation,
        angle_deg=float(np.degrees(angle)),
        axis=vector / angle if angle > 0 else np.zeros(3),
        heading=angle_error_stats(headings[1], headings[0]),
        heading_basis=basis,
    )
