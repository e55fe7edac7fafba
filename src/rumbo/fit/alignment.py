"""Aligning an ellipsoid calibration to the body frame.

An ellipsoid fit fixes only ``KᵀK``: any rotation ``Q K`` maps the samples onto the same
sphere, so the calibrated frame may be turned from the body by the sensor's mounting
error (or, for the Cholesky form, by more). Two ways to find ``Q``:

- :func:`align_to_gravity`: at rest, the accelerometer gives the body's down direction
  ``d``, and the angle between down and the Earth's field is the same in every
  orientation (90° minus the dip ``I``). ``Q`` is the rotation that makes
  ``angle(d_i, Q ĉ_i)`` constant over the quasi-static samples (or equal to the World
  Magnetic Model's ``90° - I`` when the location is known). The rotation about the body
  axis that stays vertical is unobservable when the board is not tilted, so tilt
  diversity and the resulting uncertainty are checked before an answer is given.
- :func:`align_to_poses`: a few samples in known poses give the field the sensor should
  read, ``h = Rᵀ F``; the rotation and scale that best map the calibrated samples onto
  them is Wahba's problem (solved by :meth:`scipy.spatial.transform.Rotation.align_vectors`).

Both return an :class:`Alignment` whose ``calibration`` is ``Q K`` (and, for poses,
scaled to the physical field).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validate import as_vector, as_vectors
from ..errors import DegenerateDataError, InputError
from ..model import Calibration
from ._geometry import angle_between, axis_angle, covariance, uncertainty_deg, unit
from .joint import refine_jointly
from .known_orientations import attitudes_from_euler
from .rest import check_accelerometer, static_mask

__all__ = ["Alignment", "align_to_gravity", "align_to_poses", "static_mask", "check_accelerometer", "MIN_STATIC"]

#: Fewest quasi-static samples a gravity alignment accepts.
MIN_STATIC = 20
# Residuals beyond this many robust standard deviations are dropped before the final fit.
_OUTLIER_SIGMA = 5.0
# A fitted dip this close to ±90° means the solver made the field parallel to gravity.
_DEGENERATE_DIP_DEG = 85.0


@dataclasses.dataclass(frozen=True, eq=False)
class Alignment:
    """The rotation (and scale) found between the calibrated frame and the body frame.

    Attributes
    ----------
    calibration : Calibration
        The aligned calibration, ``K' = scale · rotation · K``.
    rotation : ndarray, shape (3, 3)
        ``Q``, applied on top of the input calibration's ``K``.
    angle_deg : float
        Angle of ``Q``.
    axis : ndarray, shape (3,)
        Unit axis of ``Q`` in the body frame (``[0, 0, 0]`` when the angle is 0).
    uncertainty_deg : ndarray, shape (3,)
        Standard deviation of the rotation about the body x, y and z axes.
    worst_uncertainty_deg : float
        Standard deviation about the least well determined axis.
    scale : float
        Scale applied with the rotation (1 for gravity).
    method : str
        ``"gravity"`` or ``"poses"``.
    n_samples, n_used : int
        Samples given and samples the final fit used (quasi-static inliers or pose rows).
    residual_rms_deg : float
        RMS angle residual of the fit.
    dip_deg, dip_std_deg : float
        Gravity only: mean and spread of the dip measured over the used samples after
        alignment (NaN for poses).
    dip_source : str
        ``"given"`` (held at ``inclination_deg``, e.g. the World Magnetic Model's),
        ``"fitted"``, or ``"poses"`` for a pose alignment.
    tilt_spread_deg : float
        Gravity only: RMS angle of the static down directions from their mean, in the body.
    rate_limit_dps : float or None
        Gravity only: the turn-rate limit applied to quasi-static samples (None when the
        samples had no times or no limit was set).
    """

    calibration: Calibration
    rotation: np.ndarray
    angle_deg: float
    axis: np.ndarray
    uncertainty_deg: np.ndarray
    worst_uncertainty_deg: float
    scale: float
    method: str
    n_samples: int
    n_used: int
    residual_rms_deg: float
    dip_deg: float = float("nan")
    dip_std_deg: float = float("nan")
    dip_source: str = "poses"
    tilt_spread_deg: float = float("nan")
    rate_limit_dps: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "rotation": self.rotation.tolist(),
            "angle_deg": self.angle_deg,
            "axis": self.axis.tolist(),
            "uncertainty_deg": self.uncertainty_deg.tolist(),
            "worst_uncertainty_deg": self.worst_uncertainty_deg,
            "scale": self.scale,
            "n_samples": self.n_samples,
            "n_used": self.n_used,
            "residual_rms_deg": self.residual_rms_deg,
            "dip_deg": None if np.isnan(self.dip_deg) else self.dip_deg,
            "dip_std_deg": None if np.isnan(self.dip_std_deg) else self.dip_std_deg,
            "dip_source": self.dip_source,
            "tilt_spread_deg": None if np.isnan(self.tilt_spread_deg) else self.tilt_spread_deg,
            "rate_limit_dps": self.rate_limit_dps,
        }


def align_to_gravity(
    calibration: Calibration,
    magnetometer: Any,
    accelerometer: Any,
    *,
    inclination_deg: float | None = None,
    accelerometer_calibration: Calibration | None = None,
    gravity: float | None = None,
    magnitude_tolerance: float = 0.05,
    time: Any = None,
    max_rate_dps: float | None = 10.0,
    min_tilt_deg: float = 10.0,
    max_uncertainty_deg: float = 1.0,
    refine: bool = True,
) -> Alignment:
    """Rotate ``calibration`` so its frame is the accelerometer's (body) frame.

    Parameters
    ----------
    calibration : Calibration
        An ellipsoid (or any) magnetometer calibration.
    magnetometer, accelerometer : array_like, shape (N, 3)
        Simultaneous raw magnetometer and accelerometer samples.
    inclination_deg : float, optional
        The dip at the site (e.g. ``rumbo.earth.geomag.field(...).inclination_deg``). When
        given, the angle between down and the field is held at ``90° - I``; otherwise
        it is fitted.
    accelerometer_calibration : Calibration, optional
        Applied to the accelerometer first (``rumbo fit --sensor accelerometer``).
    gravity : float, optional
        1 g in the accelerometer's units; default the median ``|a|``.
    magnitude_tolerance : float, default 0.05
        Quasi-static samples have ``|a|`` within this fraction of ``g``.
    time : array_like, optional
        Sample times in seconds; with ``max_rate_dps`` they reject samples taken while
        the board turned quickly (the accelerometer is then off by degrees).
    max_rate_dps : float or None, default 10
        Fastest turn rate, in degrees per second, of a quasi-static sample (used when
        ``time`` is given; None keeps every sample whose ``|a|`` is near 1 g). On BROAD's
        real recordings the accelerometer's vertical agrees with the optical reference
        to 0.7° (90th percentile) below 10°/s, but only to 2° below 30°/s.
    min_tilt_deg : float, default 10
        Refuse when the static down directions spread by less than this (RMS, in the
        body): the rotation about the vertical is then unobservable.
    max_uncertainty_deg : float, default 1
        Refuse when the rotation about the least well determined axis has a larger
        standard deviation.
    refine : bool, default True
        After the rotation, refine ``K`` and ``b`` jointly on both constraints (the field's
        magnitude on every sample, its angle to gravity on the quasi-static ones). This
        also corrects the shape an ellipsoid fit gets wrong from a partial sweep (a
        vehicle that tilts ±30°), which no rotation can.

    Returns
    -------
    Alignment

    Raises
    ------
    DegenerateDataError
        Too few quasi-static samples, too little tilt, an uncertainty above the limit, or
        a fitted field parallel to gravity.

    Examples
    --------
    >>> from rumbo.fit import EllipsoidCalibrator
    >>> from rumbo.sim import Accelerometer, Magnetometer, simulate_recording
    >>> sensor = Magnetometer(hard_iron=[30, -12, 5], misalignment_deg=[1, -2, 4], noise=0.005)
    >>> rec = simulate_recording(sensor, n=1000, accelerometer=Accelerometer(noise=0.003), seed=2)
    >>> fitted = EllipsoidCalibrator().fit(rec.magnetometer).calibration_
    >>> result = align_to_gravity(fitted, rec.magnetometer, rec.accelerometer, inclination_deg=-39.9)
    >>> round(result.angle_deg, 1)
    4.6
    >>> bool(result.worst_uncertainty_deg < 0.1)
    True
    """
    from scipy.spatial.transform import Rotation

    m = as_vectors(magnetometer, "magnetometer", min_samples=MIN_STATIC)
    a = check_accelerometer(accelerometer, min_samples=MIN_STATIC)
    if a.shape[0] != m.shape[0]:
        raise InputError(
            f"magnetometer has {m.shape[0]} rows but accelerometer has {a.shape[0]}; give simultaneous samples"
        )
    sin_dip = None
    if inclination_deg is not None:
        dip_given = float(inclination_deg)
        if not (np.isfinite(dip_given) and -90.0 <= dip_given <= 90.0):
            raise InputError(f"inclination_deg must be between -90 and 90; got {inclination_deg!r}")
        sin_dip = float(np.sin(np.radians(dip_given)))
    if accelerometer_calibration is not None:
        a = accelerometer_calibration.apply(a)
        gravity = accelerometer_calibration.field_strength if gravity is None else gravity
    directions = unit(calibration.apply(m))
    static = static_mask(
        a,
        gravity=gravity,
        magnitude_tolerance=magnitude_tolerance,
        time=None if time is None else np.asarray(time, dtype=float),
        max_rate_dps=max_rate_dps,
        directions=directions,
    )
    n_static = int(static.sum())
    rate_note = f" and turning slower than {max_rate_dps:g} deg/s" if time is not None and max_rate_dps else ""
    if n_static < MIN_STATIC:
        raise DegenerateDataError(
            f"only {n_static} of {len(m)} samples are quasi-static (|a| within {magnitude_tolerance:.0%} of g"
            f"{rate_note}); at least {MIN_STATIC} are needed: pause in several tilted orientations while recording"
            + (", or allow faster turns (max_rate_dps, rumbo fit --max-rate-dps) if the rows are separate static poses"
               if rate_note else "")
        )  # fmt: skip
    down = unit(-a[static])
    mean_down = down.mean(axis=0)
    spread = float(np.degrees(np.sqrt(np.mean(angle_between(down, np.tile(mean_down, (len(down), 1))) ** 2))))
    if spread < min_tilt_deg:
        raise DegenerateDataError(
            f"the quasi-static samples tilt by only {spread:.1f} deg RMS (at least {min_tilt_deg:g} deg is needed): "
            "the rotation about the vertical cannot be seen from gravity; tilt the board (nose up and down, each "
            "side down) while recording, or align to known poses (--align poses LOG2)"
        )
    used, solution = _fit_rotation(down, directions[static], sin_dip)
    used = np.flatnonzero(static)[used]
    rotation = Rotation.from_rotvec(solution.x[:3]).as_matrix()
    dip = 90.0 - np.degrees(angle_between(unit(-a[used]), directions[used] @ rotation.T))
    if sin_dip is None and abs(float(dip.mean())) > _DEGENERATE_DIP_DEG:
        raise DegenerateDataError(
            f"the fit made the field nearly parallel to gravity (dip {dip.mean():.1f} deg): the data cannot "
            "determine the alignment; give the location and date so the dip is held at the World Magnetic "
            "Model's, or record more tilted orientations"
        )
    uncertainty, worst = uncertainty_deg(covariance(solution.jac, solution.fun))
    if not worst <= max_uncertainty_deg:
        raise DegenerateDataError(
            f"the alignment is too uncertain ({worst:.2g} deg standard deviation about its weakest axis, limit "
            f"{max_uncertainty_deg:g} deg): record more quasi-static samples at varied tilts"
            + ("" if sin_dip is not None else ", or give the location and date to hold the dip at the WMM's")
        )
    aligned = dataclasses.replace(
        calibration,
        soft_iron_matrix=rotation @ calibration.soft_iron_matrix,
        method=f"{calibration.method}/gravity-aligned".lstrip("/"),
    )
    if refine:
        try:
            aligned, rotation, uncertainty, worst, dip = refine_jointly(
                calibration, aligned, m, unit(-a[used]), used, sin_dip
            )
        except DegenerateDataError:  # the rotation alone stands: the joint refinement needs more than it
            pass
    angle, axis = axis_angle(rotation)
    return Alignment(
        calibration=aligned,
        rotation=rotation,
        angle_deg=angle,
        axis=axis,
        uncertainty_deg=uncertainty,
        worst_uncertainty_deg=worst,
        scale=1.0,
        method="gravity",
        n_samples=int(len(m)),
        n_used=int(len(used)),
        residual_rms_deg=float(np.degrees(np.sqrt(np.mean(solution.fun**2)))),
        dip_deg=float(dip.mean()),
        dip_std_deg=float(dip.std(ddof=1)),
        dip_source="fitted" if sin_dip is None else "given",
        tilt_spread_deg=spread,
        rate_limit_dps=float(max_rate_dps) if time is not None and max_rate_dps else None,
    )


def _fit_rotation(down: np.ndarray, directions: np.ndarray, sin_dip: float | None):
    """The rotation ``Q`` making ``angle(d, Q u)`` equal to ``90° - I`` (``I`` fitted when
    ``sin_dip`` is None), starting from no rotation; residuals beyond
    ``_OUTLIER_SIGMA`` robust standard deviations (samples taken in motion) are dropped
    and the fit repeated. Returns (mask of samples used, scipy result)."""
    import scipy.optimize
    from scipy.spatial.transform import Rotation

    target = None if sin_dip is None else float(np.pi / 2 - np.arcsin(sin_dip))

    def residuals(theta: np.ndarray, down: np.ndarray, directions: np.ndarray) -> np.ndarray:
        turned = Rotation.from_rotvec(theta[:3]).apply(directions)
        return angle_between(down, turned) - (theta[3] if target is None else target)

    start = (
        np.zeros(3)
        if target is not None
        else np.array([0.0, 0.0, 0.0, float(np.median(angle_between(down, directions)))])
    )
    solution = scipy.optimize.least_squares(residuals, start, args=(down, directions), method="lm", xtol=1e-12)
    robust_sigma = 1.4826 * np.median(np.abs(solution.fun - np.median(solution.fun)))
    used = np.abs(solution.fun) <= _OUTLIER_SIGMA * max(robust_sigma, 1e-12)
    if used.sum() < MIN_STATIC or used.all():
        return np.ones(len(down), dtype=bool), solution
    solution = scipy.optimize.least_squares(
        residuals, solution.x, args=(down[used], directions[used]), method="lm", xtol=1e-12
    )
    return used, solution


def align_to_poses(
    calibration: Calibration,
    magnetometer: Any,
    attitudes: Any,
    field_ned: Any,
    *,
    units: str = "uT",
) -> Alignment:
    """Rotate and scale ``calibration`` so it reproduces the field in known poses.

    Solves Wahba's problem between the calibrated directions and ``h = Rᵀ F`` for the
    poses (ZYX yaw, pitch, roll in degrees, or a scipy ``Rotation``), then the scale
    that maps the calibrated magnitude onto ``|F|``. The result outputs ``units``.

    Examples
    --------
    >>> from rumbo.fit import EllipsoidCalibrator
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> sensor = Magnetometer(hard_iron=[30, -12, 5], misalignment_deg=[0, 0, 5], noise=0.05)
    >>> sweep = simulate_recording(sensor, n=1000, seed=1)
    >>> poses = simulate_recording(sensor, n=18 * 5, attitude="table", seed=2)
    >>> fitted = EllipsoidCalibrator().fit(sweep.magnetometer).calibration_
    >>> result = align_to_poses(fitted, poses.magnetometer, poses.attitude, poses.field_ned)
    >>> round(result.angle_deg, 1), round(result.calibration.field_strength, 2)
    (5.0, 23.06)
    """
    from scipy.spatial.transform import Rotation

    m = as_vectors(magnetometer, "pose samples", min_samples=2)
    rotation = attitudes_from_euler(attitudes, "poses")
    if len(rotation) != len(m):
        raise InputError(f"pose samples has {len(m)} rows but poses has {len(rotation)}; give one pose per sample")
    reference = as_vector(field_ned, "field_ned")
    strength = float(np.linalg.norm(reference))
    if not strength > 0:
        raise InputError("field_ned has zero length; give the Earth's field (north, east, down), not zeros")
    calibrated = calibration.apply(m) / calibration.field_strength
    expected = rotation.inv().apply(np.tile(reference, (len(m), 1)))
    singular = np.linalg.svd(unit(expected).T @ unit(calibrated), compute_uv=False)
    if not singular[1] > 1e-3 * singular[0]:
        raise DegenerateDataError(
            "every pose gives the same field direction in the body: the rotation about it is unobservable; "
            "add poses that differ by a tilt or a turn"
        )
    turn, _ = Rotation.align_vectors(expected, calibrated)
    turned = turn.apply(calibrated)
    scale = float(np.einsum("ij,ij->", expected, turned) / np.einsum("ij,ij->", turned, turned))
    error = angle_between(turned, expected)
    sigma = float(np.sqrt(np.sum(error**2) / max(len(m) - 3, 1)))
    unit_expected = unit(expected)
    information = np.einsum("ij,ik->jk", unit_expected, unit_expected)
    information = len(m) * np.eye(3) - information
    rotation_covariance = (
        sigma**2 * np.linalg.inv(information) if np.linalg.eigvalsh(information)[0] > 0 else np.full((3, 3), np.inf)
    )
    uncertainty, worst = uncertainty_deg(rotation_covariance)
    matrix = turn.as_matrix()
    angle, axis = axis_angle(matrix)
    aligned = dataclasses.replace(
        calibration,
        soft_iron_matrix=(scale / calibration.field_strength) * matrix @ calibration.soft_iron_matrix,
        field_strength=strength,
        units=units,
        method=f"{calibration.method}/pose-aligned".lstrip("/"),
    )
    return Alignment(
        calibration=aligned,
        rotation=matrix,
        angle_deg=angle,
        axis=axis,
        uncertainty_deg=uncertainty,
        worst_uncertainty_deg=worst,
        scale=scale / calibration.field_strength,
        method="poses",
        n_samples=int(len(m)),
        n_used=int(len(m)),
        residual_rms_deg=float(np.degrees(np.sqrt(np.mean(error**2)))),
    )
