"""Known orientations: the seed's first method.

Each row carries a raw sample ``m`` and the known attitude ``R`` of the board (body FRD
to NED, from ZYX yaw, pitch, roll). The field the sensor should report in that pose is
the reference field rotated into the body, ``h = Rᵀ F``. Writing the model as
``K m + c = h`` with ``c = -K b`` makes it linear in the 12 unknowns of ``K`` (full 3×3,
not only symmetric) and ``c``, so one least-squares solve gives the calibration in the
units of ``F``, with its rotation: unlike an ellipsoid fit, it aligns the sensor to the
body.

Options:

- **unknown heading offset of the table** (``estimate_heading_offset=True``): the stated
  yaws share an unknown offset ``ψ0`` (the board was aligned to a landmark whose
  bearing is known only roughly). Rotating ``F`` about the vertical by ``-ψ0`` keeps the
  problem linear in ``K, c`` for each ``ψ0`` and the residual is a quadratic form in
  ``(cos, sin)`` of the angle, so the offset is found on the whole circle, not by a
  local search;
- **robust weights** (``robust=True``): Huber weights on each row's residual, so a pose
  stated wrongly (a typo, a board that slipped) cannot drag the fit. Small errors in the
  stated poses (tenths of a degree) act as noise on the targets and average out over the
  poses; the fit stays linear and well conditioned;
- **prior weights** (``fit(..., sample_weight=w)``): rows whose pose is known less well
  (an attitude logged while the vehicle accelerated or turned fast) count less: weight
  ``w`` is the inverse of the row's variance relative to the others'. The Huber weights
  act on the residuals standardised by it, and the final weight is their product.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validate import as_vector, as_vectors
from ..conventions import wrap180
from ..errors import InputError
from ..model import Calibration
from .base import MIN_SAMPLES, BaseCalibrator
from .interference import source_values
from .moments import DesignMoments
from .quadric import check_spread

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

__all__ = ["OrientationCalibrator", "attitudes_from_euler", "EULER_LIMITS_DEG", "FieldError"]

#: Accepted ranges of the ZYX Euler angles (degrees): yaw, pitch, roll.
EULER_LIMITS_DEG = {"yaw_deg": 360.0, "pitch_deg": 90.0, "roll_deg": 360.0}

# Huber threshold in robust standard deviations (1.345 gives 95 % efficiency on Gaussian
# residuals) and the reweighting passes.
_HUBER_K = 1.345
_ROBUST_PASSES = 8


def attitudes_from_euler(angles_deg: Any, name: str = "attitudes") -> Rotation:
    """Body→NED attitudes from rows of ZYX (yaw, pitch, roll) in degrees.

    Accepts a :class:`scipy.spatial.transform.Rotation` unchanged. Refuses missing
    angles (NaN) and angles out of range, naming the first bad row.

    Examples
    --------
    >>> r = attitudes_from_euler([[90.0, 0.0, 0.0]])
    >>> np.round(r.apply([1.0, 0.0, 0.0]), 6) + 0.0  # the nose points east
    array([[0., 1., 0.]])
    """
    from scipy.spatial.transform import Rotation

    if isinstance(angles_deg, Rotation):
        return angles_deg if not angles_deg.single else Rotation.concatenate([angles_deg])
    try:
        array = np.array(angles_deg, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers shaped (N, 3) (yaw, pitch, roll in degrees): {exc}") from None
    if array.ndim == 1 and array.shape[0] == 3:
        array = array.reshape(1, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise InputError(f"{name} must have shape (N, 3) (yaw, pitch, roll in degrees); got shape {array.shape}")
    missing = ~np.isfinite(array).all(axis=1)
    if missing.any():
        rows = np.flatnonzero(missing)
        raise InputError(
            f"{name}: {rows.size} row{'s' if rows.size != 1 else ''} have no pose (NaN or infinite angle, "
            f"first at row {rows[0] + 1}); give yaw_deg, pitch_deg and roll_deg for every row, or drop those rows"
        )
    for column, (label, limit) in enumerate(EULER_LIMITS_DEG.items()):
        bad = np.abs(array[:, column]) > limit
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise InputError(
                f"{name}: {label} must be within ±{limit:g} degrees (ZYX yaw, pitch, roll of body FRD "
                f"relative to NED); row {row + 1} has {array[row, column]:g}"
            )
    return Rotation.from_euler("ZYX", array, degrees=True)


@dataclasses.dataclass(frozen=True)
class FieldError:
    """The seed's statistics of ``K (m - b) - h`` (in the calibration's units), plus the
    angle between the calibrated and the reference field."""

    mean: float
    std: float
    rms_vector: float
    angle_rms_deg: float
    angle_max_deg: float

    @classmethod
    def of(cls, calibrated: np.ndarray, reference: np.ndarray) -> FieldError:
        residual = calibrated - reference
        cosine = np.einsum("ij,ij->i", calibrated, reference) / (
            np.linalg.norm(calibrated, axis=1) * np.linalg.norm(reference, axis=1)
        )
        angle = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
        return cls(
            mean=float(residual.mean()),
            std=float(residual.std(ddof=1)) if residual.size > 1 else 0.0,
            rms_vector=float(np.sqrt(np.mean(np.einsum("ij,ij->i", residual, residual)))),
            angle_rms_deg=float(np.sqrt(np.mean(angle**2))),
            angle_max_deg=float(angle.max()),
        )

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


class OrientationCalibrator(BaseCalibrator):
    """Fit ``K`` (full 3×3) and ``b`` from samples taken in known orientations.

    Parameters
    ----------
    field_ned : 3 floats
        The Earth's field (north, east, down) in the unit the calibration should output,
        e.g. from :func:`rumbo.earth.geomag.field` (``.vector("uT")``). Its north must be the
        north the stated yaws are measured from (true north for a WMM field).
    units : str, default "uT"
        Unit of ``field_ned`` and of the calibrated output.
    raw_units : str, default "counts"
        Unit of the raw samples, recorded in the calibration.
    estimate_heading_offset : bool, default False
        Also estimate a yaw offset common to every pose (true yaw = stated yaw + offset).
    robust : bool, default True
        Down-weight rows whose residual is far above the others (Huber weights).

    Attributes
    ----------
    calibration_ : Calibration
        ``calibrated = K (raw - b)`` in ``units``; ``field_strength`` is ``|field_ned|``.
    heading_offset_deg_ : float
        Estimated yaw offset (0 when not estimated).
    heading_offset_std_deg_ : float
        Its standard deviation from the curvature of the residual (NaN when not estimated).
    field_error_ : FieldError
        The seed's mean and standard deviation of the field error, and more.
    residuals_ : ndarray, shape (N, 3)
        ``K (m - b) - h`` per row.
    weights_ : ndarray, shape (N,)
        Final weights: the prior ``sample_weight`` times the robust weights (the prior
        weights alone when ``robust=False``).
    robust_weights_ : ndarray, shape (N,)
        The Huber weights alone (all 1 when ``robust=False``).
    expected_ : ndarray, shape (N, 3)
        The field expected in each pose, ``Rᵀ F`` (``F`` turned by the heading offset), in ``units``.
    n_samples_, n_poses_ : int
        Rows used and distinct poses among them.
    offset_std_ : ndarray, shape (3,)
        Standard error of each offset component (raw units), to first order from the
        residuals' scatter: what the poses determine of ``b`` (``b = -K⁻¹ c``). It covers
        the error of poses that tilt well; of poses that tilt little it understates it
        (the samples' noise is in the regressors and biases the fit), so it tests whether
        the poses determine the offset rather than giving its uncertainty.
    field_raw_ : float
        The field's size in raw units, ``median |m - b|``, to judge ``offset_std_`` by.

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> sensor = Magnetometer(hard_iron=[30, -120, 5], misalignment_deg=[0, 0, 4], gain=9.2, noise=1.0)
    >>> rec = simulate_recording(sensor, n=18 * 25, attitude="table", seed=1)
    >>> fit = OrientationCalibrator(field_ned=rec.field_ned).fit(rec.magnetometer, rec.attitude)
    >>> np.round(fit.calibration_.hard_iron_offset)
    array([  30., -120.,    5.])
    >>> bool(fit.field_error_.angle_rms_deg < 1.0)
    True
    """

    def __init__(
        self,
        *,
        field_ned: Any = None,
        units: str = "uT",
        raw_units: str = "counts",
        estimate_heading_offset: bool = False,
        robust: bool = True,
    ) -> None:
        self.field_ned = field_ned
        self.units = units
        self.raw_units = raw_units
        self.estimate_heading_offset = estimate_heading_offset
        self.robust = robust

    def _reference(self) -> np.ndarray:
        if self.field_ned is None:
            raise InputError(
                "field_ned is required: give the Earth's field (north, east, down), e.g. from rumbo.earth.geomag.field"
            )
        reference = as_vector(self.field_ned, "field_ned")
        if not np.linalg.norm(reference) > 0:
            raise InputError("field_ned has zero length; give the Earth's field (north, east, down), not zeros")
        return reference

    def fit(
        self,
        samples: Any,
        attitudes: Any,
        sample_weight: Any = None,
        *,
        source: Any = None,
        source_name: str = "current",
    ) -> OrientationCalibrator:
        """Fit to raw samples (N×3) and their attitudes (N×3 ZYX yaw, pitch, roll in
        degrees, or a scipy ``Rotation``), each row weighted by ``sample_weight`` (N
        non-negative numbers, default all 1); returns ``self``.

        ``source`` (N values of ``source_name``, ``"current"`` or ``"throttle"``) adds the
        motors' field: the design gains a column ``s``, ``[K | c | e] [m; 1; s] = h``, and
        the calibration carries ``d = -K⁻¹ e`` (:mod:`rumbo.fit.interference`).
        """
        self._forget()
        reference = self._reference()
        x = as_vectors(samples, "samples", min_samples=MIN_SAMPLES)
        rotation = attitudes_from_euler(attitudes)
        if len(rotation) != x.shape[0]:
            raise InputError(
                f"samples has {x.shape[0]} rows but attitudes has {len(rotation)}; give one pose per sample"
            )
        prior = _prior_weights(sample_weight, x.shape[0])
        extra = [] if source is None else [source_values(source, source_name, x.shape[0])]
        check_spread(DesignMoments.from_samples(x[prior > 0]))
        # Body-frame images of the NED unit axes, scaled: h(β) = cosβ·north + sinβ·east + down.
        horizontal = float(np.hypot(reference[0], reference[1]))
        inverse = rotation.inv()
        basis = (
            inverse.apply(np.tile([horizontal, 0.0, 0.0], (len(x), 1))),
            inverse.apply(np.tile([0.0, horizontal, 0.0], (len(x), 1))),
            inverse.apply(np.tile([0.0, 0.0, reference[2]], (len(x), 1))),
        )
        declination = float(np.arctan2(reference[1], reference[0]))
        estimate = bool(self.estimate_heading_offset)
        if estimate and horizontal == 0:
            raise InputError("the field has no horizontal part (at a magnetic pole): a heading offset is undefined")
        design = np.column_stack([x, np.ones(len(x)), *extra])
        robust = np.ones(len(x))
        solution = _solve(design, basis, prior, declination, estimate)
        for _ in range(_ROBUST_PASSES if self.robust else 0):
            standardised = np.linalg.norm(solution.residuals, axis=1) * np.sqrt(prior)
            scale = 1.4826 * np.median(standardised[prior > 0])
            if not scale > 0:
                break
            updated = np.minimum(1.0, _HUBER_K * scale / np.maximum(standardised, 1e-300))
            if np.allclose(updated, robust, atol=1e-6):
                break
            robust = updated
            solution = _solve(design, basis, prior * robust, declination, estimate)
        weights = prior * robust
        matrix, constant = solution.parameters[:, :3], solution.parameters[:, 3]
        if not np.isfinite(np.linalg.cond(matrix)) or abs(np.linalg.det(matrix)) == 0:
            raise InputError("the poses do not determine K (singular solution); record more, different poses")
        offset = -np.linalg.solve(matrix, constant)
        interference = None if source is None else -np.linalg.solve(matrix, solution.parameters[:, 4])
        method = (
            "orientations/least-squares" + ("+heading-offset" if estimate else "") + ("/huber" if self.robust else "")
        )
        self.calibration_ = Calibration(
            hard_iron_offset=offset,
            soft_iron_matrix=matrix,
            field_strength=float(np.linalg.norm(reference)),
            units=self.units,
            raw_units=self.raw_units,
            method=method + ("" if source is None else f"+interference-{source_name}"),
            interference=interference,
            interference_source=None if source is None else source_name,
        )
        target = solution.target
        self.heading_offset_deg_ = float(np.degrees(declination - solution.angle)) if estimate else 0.0
        self.heading_offset_deg_ = float(wrap180(self.heading_offset_deg_))
        self.heading_offset_std_deg_ = solution.angle_std_deg if estimate else float("nan")
        self.residuals_ = solution.residuals
        self.field_error_ = FieldError.of(target + solution.residuals, target)
        self.weights_ = weights
        self.robust_weights_ = robust
        self.expected_ = target
        self.n_samples_ = int(len(x))
        self.n_poses_ = int(len(np.unique(np.round(rotation.as_quat(canonical=True), 9), axis=0)))
        self.condition_number_ = float(np.linalg.cond(design * np.sqrt(weights)[:, None]))
        self.offset_std_ = _offset_std(design, weights, solution.residuals, matrix, offset)
        self.field_raw_ = float(np.median(np.linalg.norm(x - offset, axis=1)))
        return self


def _prior_weights(sample_weight: Any, n: int) -> np.ndarray:
    """``sample_weight`` as N finite non-negative numbers, enough of them above zero (all 1 when None)."""
    if sample_weight is None:
        return np.ones(n)
    weights = as_vector(sample_weight, "sample_weight", size=n)
    if weights.min(initial=0.0) < 0:
        raise InputError("sample_weight must be non-negative")
    if np.count_nonzero(weights) < MIN_SAMPLES:
        raise InputError(f"sample_weight leaves fewer than {MIN_SAMPLES} samples with a weight above zero")
    return weights


@dataclasses.dataclass(frozen=True)
class _Solution:
    parameters: np.ndarray  # 3×4: [K | c]
    target: np.ndarray
    residuals: np.ndarray
    angle: float
    angle_std_deg: float


def _offset_std(
    design: np.ndarray, weights: np.ndarray, residuals: np.ndarray, matrix: np.ndarray, offset: np.ndarray
) -> np.ndarray:
    """First-order standard errors of ``b = -K⁻¹ c`` from the weighted least squares of each
    rows of ``[K | c]``: ``db = -K⁻¹ u`` with ``u_i = [b; 1] · dp_i``, the rows' parameters of
    covariance ``S_ij (DᵀWD)⁻¹`` (the heading offset, when estimated, taken as known)."""
    kept = weights > 0
    dof = int(np.count_nonzero(kept)) - design.shape[1]
    if dof <= 0:
        return np.full(3, np.inf)
    root = np.sqrt(weights)[:, None]
    information = (design * root).T @ (design * root)
    try:
        inverse = np.linalg.inv(information)
        k_inverse = np.linalg.inv(matrix)
    except np.linalg.LinAlgError:
        return np.full(3, np.inf)
    g = np.zeros(design.shape[1])
    g[:3], g[3] = offset, 1.0
    # The rows' residuals are correlated (each is K times the same sample's noise): their 3×3
    # covariance S, and cov(u) = (gᵀ (DᵀWD)⁻¹ g) S.
    scatter = (residuals * weights[:, None]).T @ residuals / dof
    covariance = float(g @ inverse @ g) * (k_inverse @ scatter @ k_inverse.T)
    return np.sqrt(np.maximum(np.diag(covariance), 0.0))


def _solve(
    design: np.ndarray, basis: tuple[np.ndarray, ...], weights: np.ndarray, angle: float, estimate: bool
) -> _Solution:
    """Weighted least squares of ``[K | c] [m; 1] = h(β)``, with β fixed or optimal."""
    import scipy.optimize

    root = np.sqrt(weights)[:, None]
    q, r = np.linalg.qr(design * root)

    def residual(target: np.ndarray) -> np.ndarray:
        weighted = target * root
        return weighted - q @ (q.T @ weighted)

    angle_std = float("nan")
    if estimate:
        parts = [residual(part).reshape(-1) for part in basis]
        gram = np.array([[a @ b for b in parts] for a in parts])

        def cost(beta: float) -> float:
            v = np.array([np.cos(beta), np.sin(beta), 1.0])
            return float(v @ gram @ v)

        grid = np.linspace(-np.pi, np.pi, 721)
        start = grid[int(np.argmin([cost(beta) for beta in grid]))]
        step = grid[1] - grid[0]
        angle = float(scipy.optimize.minimize_scalar(cost, bounds=(start - step, start + step), method="bounded",
                                                     options={"xatol": 1e-12}).x)  # fmt: skip
        v = np.array([np.cos(angle), np.sin(angle), 1.0])
        dv = np.array([-np.sin(angle), np.cos(angle), 0.0])
        ddv = np.array([-np.cos(angle), -np.sin(angle), 0.0])
        curvature = 2.0 * (dv @ gram @ dv + ddv @ gram @ v)
        dof = max(parts[0].size - design.shape[1] * 3 - 1, 1)
        variance = max(cost(angle), 0.0) / dof
        angle_std = float(np.degrees(np.sqrt(2.0 * variance / curvature))) if curvature > 0 else float("inf")
    target = np.cos(angle) * basis[0] + np.sin(angle) * basis[1] + basis[2]
    parameters = np.linalg.solve(r, q.T @ (target * root)).T
    residuals = design @ parameters.T - target
    return _Solution(parameters=parameters, target=target, residuals=residuals, angle=angle, angle_std_deg=angle_std)
