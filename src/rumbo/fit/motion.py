"""Calibration from motion: the gyroscope turns the field, the magnetometer must follow.

Where the Earth's field is one fixed vector in the world, the calibrated field of two
samples ``Δ`` apart obeys the kinematic constraint

.. math::  K (m_j - b) = \\Delta R_{ij}^\\top\\, K (m_i - b)

with ``ΔR_ij`` the body's rotation from sample ``i`` to ``j`` integrated from the
gyroscope (rates minus their bias ``b_g``). Unlike the magnitude an ellipsoid fits, this
constraint sees directions: it determines the rotation of ``K`` as well as its shape, so
the calibrated field comes out in the gyroscope's frame and the magnetometer's mounting on
the IMU is found without any known pose (Kok & Schön 2016; Huang, Hendeby & Skog 2025).
Only the scale of ``K`` and the sign of the field are left open: the scale is set so the
field's median magnitude is ``field_strength``, the sign so ``K`` is a proper mounting
(``det K > 0``).

The fit, in three steps:

1. **Linear** (the prototype): the constraint is linear in ``(K, c = K b)``; ``c`` is
   eliminated and the smallest eigenvector of the remaining 9×9 normal matrix is ``K``
   up to scale. Its least squares carries the noise's σ² bias, so it only starts step 2.
2. **Maximum likelihood** of ``(K, b, b_g)``: each pair's residual is whitened by its own
   covariance ``σ² (K Kᵀ + ΔRᵀ K Kᵀ ΔR)``. The residual is linear in the noisy samples,
   so this is the exact likelihood with the true field eliminated, and its estimating
   equation has zero mean at the truth for every ``Δ``: no bias that grows with σ²
   (``tests/fit/test_motion.py`` shows it at several noise levels). The gyroscope's bias
   enters through the preintegration Jacobian (``ΔR(b_g) ≈ ΔR Exp(-J b_g)``).
3. **Delay**: a magnetometer that lags the gyroscope (BROAD's by about 14 ms) breaks the
   constraint in proportion to the angular acceleration; the lag in whole samples that
   minimises the linear residual is used (``lag_``).

A reading identical to the one before it is a held sample, not a new measurement (BROAD
repeats 29 %): pairs with one at either end are left out. With rotations about one axis
only (a vehicle turning on flat ground) the component of the offset along that axis and
the scale of ``K`` across it are not observable; a weak prior (``K`` a scaled rotation,
worth :data:`PRIOR_WEIGHT` of the pairs) keeps the fit defined there, and the parameter
covariance says how little the data determine it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._validate import as_vectors
from ..errors import DegenerateDataError, InputError
from ..model import Calibration
from .base import BaseCalibrator, as_fit_samples, fit_input, with_sensitivity
from .forms import resolve_units

__all__ = [
    "MotionCalibrator",
    "MotionPairs",
    "motion_pairs",
    "kinematic_residual_deg",
    "INTERVAL_S",
    "MAX_LAG_S",
    "MAX_PAIRS",
    "PRIOR_WEIGHT",
]

#: Time between the two samples of a pair, seconds: long enough that the body turns, short
#: enough that the gyroscope's bias and noise integrate to little.
INTERVAL_S = 0.2
#: Largest magnetometer delay searched, seconds.
MAX_LAG_S = 0.05
#: Pairs the maximum-likelihood step uses at most (evenly spread over the log).
MAX_PAIRS = 6000
#: Weight of the prior that K is a scaled rotation, as a share of the pairs (it only
#: decides what the motion leaves undetermined).
PRIOR_WEIGHT = 1e-3
#: A step between samples longer than this many typical steps is a gap in the log.
GAP_STEPS = 5.0
#: Length of the time blocks of the covariance, in pair intervals.
BLOCK_INTERVALS = 5
#: Width of the offset's vague prior, in fields.
OFFSET_PRIOR_FIELDS = 10.0
#: Fewest pairs turning by at least 2° for a fit.
MIN_PAIRS = 30


def _quaternion_product(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton products of (…, 4) quaternions w, x, y, z."""
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def _integrated(gyroscope: np.ndarray, time: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The attitude ``P_k`` (N×3×3) of every sample relative to the first, by the
    zero-order hold ``P_{k+1} = P_k Exp(ω_k dt_k)``, and ``C_k = Σ_{l<k} P_{l+1} dt_l``
    (the bias Jacobian's running sum)."""
    from scipy.spatial.transform import Rotation  # scipy only for a fit that needs it (a plain fit starts fast)

    dt = np.diff(time)
    steps = Rotation.from_rotvec(gyroscope[:-1] * dt[:, None]).as_quat()[:, [3, 0, 1, 2]]
    prefix = np.concatenate([[[1.0, 0.0, 0.0, 0.0]], steps])
    shift = 1
    while shift < len(prefix):  # an inclusive prefix product by doubling (Hillis–Steele)
        prefix[shift:] = _quaternion_product(prefix[:-shift], prefix[shift:])
        prefix[shift:] /= np.linalg.norm(prefix[shift:], axis=1, keepdims=True)
        shift *= 2
    attitude = Rotation.from_quat(prefix[:, [1, 2, 3, 0]]).as_matrix()
    running = np.zeros_like(attitude)
    running[1:] = np.cumsum(attitude[1:] * dt[:, None, None], axis=0)
    return attitude, running


class MotionPairs:
    """Sample pairs ``Δ`` apart with their body rotation ``ΔR`` and bias Jacobian ``J``.

    ``first``, ``second``: sample indices; ``rotation`` (P×3×3) maps body vectors at the
    second sample's time to... see :func:`motion_pairs`; ``jacobian`` (P×3×3).
    """

    def __init__(self, first: np.ndarray, second: np.ndarray, rotation: np.ndarray, jacobian: np.ndarray, lag: int):
        self.first, self.second, self.rotation, self.jacobian, self.lag = first, second, rotation, jacobian, lag

    def __len__(self) -> int:
        return len(self.first)

    def angles(self) -> np.ndarray:
        """Each pair's rotation angle, radians."""
        cosine = (np.trace(self.rotation, axis1=1, axis2=2) - 1.0) / 2.0
        return np.arccos(np.clip(cosine, -1.0, 1.0))

    def subset(self, mask: np.ndarray) -> MotionPairs:
        return MotionPairs(self.first[mask], self.second[mask], self.rotation[mask], self.jacobian[mask], self.lag)

    def transposed(self, gyroscope_bias: np.ndarray | None = None) -> np.ndarray:
        """``ΔR(b_g)ᵀ`` of each pair (P×3×3): calibrated field at ``i`` → at ``j``."""
        if gyroscope_bias is None or not np.any(gyroscope_bias):
            return np.transpose(self.rotation, (0, 2, 1))
        from scipy.spatial.transform import Rotation

        correction = Rotation.from_rotvec(self.jacobian @ gyroscope_bias).as_matrix()  # Exp(J b_g) = Exp(-J b_g)ᵀ
        return correction @ np.transpose(self.rotation, (0, 2, 1))


def _fresh(samples: np.ndarray) -> np.ndarray:
    """Samples that differ from the one before (a repeated reading is a held one)."""
    fresh = np.ones(len(samples), dtype=bool)
    fresh[1:] = np.any(samples[1:] != samples[:-1], axis=1)
    return fresh


def motion_pairs(
    samples: np.ndarray,
    gyroscope: np.ndarray,
    time: np.ndarray,
    *,
    interval: float = INTERVAL_S,
    lag: int = 0,
    attitude: tuple[np.ndarray, np.ndarray] | None = None,
    limit: int | None = None,
) -> MotionPairs:
    """The pairs of :class:`MotionPairs` for a log (held samples left out), the gyroscope
    read ``lag`` samples earlier than the magnetometer; at most ``limit`` evenly spread."""
    p, c = _integrated(gyroscope, time) if attitude is None else attitude
    n = len(samples)
    second = np.searchsorted(time, time + interval)
    first = np.arange(n)
    keep = (second < n) & (first - lag >= 0) & (second - lag < n) & (second - lag >= 0)
    # A gap in the log (joined logs, dropped rows) breaks the integration: no pair spans one.
    step = np.diff(time)
    stretch = np.concatenate([[0], np.cumsum(step > GAP_STEPS * np.median(step))])
    keep &= stretch[np.minimum(second, n - 1)] == stretch[first]
    first, second = first[keep], second[keep]
    if limit is not None and len(first) > limit:
        chosen = np.unique(np.linspace(0, len(first) - 1, limit).round().astype(int))
        first, second = first[chosen], second[chosen]
    gi, gj = first - lag, second - lag
    pj_t = np.transpose(p[gj], (0, 2, 1))
    rotation = np.transpose(p[gi], (0, 2, 1)) @ p[gj]
    jacobian = pj_t @ (c[gj] - c[gi])
    return MotionPairs(first, second, rotation, jacobian, lag)


def _linear(samples: np.ndarray, pairs: MotionPairs) -> tuple[np.ndarray, np.ndarray, float]:
    """The prototype: K (up to scale) and c = K b from the constraint, linear in both;
    also the smallest eigenvalue relative to the trace (the fit's linear residual)."""
    q = pairs.transposed()
    mi, mj = samples[pairs.first], samples[pairs.second]
    eye = np.eye(3)
    # Row r of a pair: Σ_c K_rc m_j,c − Σ_s q_rs Σ_c K_sc m_i,c − Σ_s (I − q)_rs c_s.
    a_k = np.einsum("rs,pc->prsc", eye, mj) - np.einsum("prs,pc->prsc", q, mi)
    a_k = a_k.reshape(len(pairs), 3, 9)
    a_c = -(eye - q)
    a = np.concatenate([a_k, a_c], axis=2).reshape(-1, 12)
    scale = np.sqrt(np.mean(np.sum(samples**2, axis=1)))
    a[:, :9] /= scale
    normal = a.T @ a
    kk, kc, cc = normal[:9, :9], normal[:9, 9:], normal[9:, 9:]
    schur = kk - kc @ np.linalg.pinv(cc) @ kc.T
    values, vectors = np.linalg.eigh(schur)
    k = vectors[:, 0]
    c = -np.linalg.pinv(cc) @ kc.T @ k
    matrix = k.reshape(3, 3) / scale
    if np.linalg.det(matrix) < 0:
        matrix, c = -matrix, -c
    return matrix, c, float(values[0] / max(np.trace(schur), 1e-300))


def _whitened(
    theta: np.ndarray, samples: np.ndarray, pairs: MotionPairs, k_norm: float, prior: float, vague: tuple[float, float]
) -> np.ndarray:
    """Whitened pair residuals, then the gauge, the shape prior and the offset's vague prior
    (``vague``: the noise scale and the raw field, so the prior is ten fields wide)."""
    k = theta[:9].reshape(3, 3)
    b = theta[9:12]
    q = pairs.transposed(theta[12:15])
    ci = (samples[pairs.first] - b) @ k.T
    cj = (samples[pairs.second] - b) @ k.T
    residual = cj - np.einsum("prs,ps->pr", q, ci)
    kkt = k @ k.T
    covariance = kkt + q @ kkt @ np.transpose(q, (0, 2, 1))
    lower = np.linalg.cholesky(covariance)
    white = np.linalg.solve(lower, residual[:, :, None])[:, :, 0]
    # The gauge (the scale of K, which the constraint leaves free) and the weak prior that
    # K is a scaled rotation, which decides only what the motion does not.
    s = np.linalg.svd(k, compute_uv=False)
    shape = (s / s.mean() - 1.0) * math.sqrt(prior * len(pairs))
    gauge = (np.sum(k * k) / k_norm - 1.0) * math.sqrt(len(pairs))
    # A vague prior on the offset (centred on zero, ten fields wide) keeps the covariance
    # honest where the motion leaves it free: large, not the zero a pseudo-inverse gives.
    noise, field = vague
    return np.concatenate([white.ravel(), shape, [gauge], noise * b / (OFFSET_PRIOR_FIELDS * field)])


def gyroscope_bias_for(calibrated: np.ndarray, pairs: MotionPairs) -> np.ndarray:
    """The gyroscope bias (rad/s) that best explains ``calibrated`` fields' turning over
    ``pairs`` (linearised: ``Exp(J b) q ≈ q + (J b) × q``), by least squares on unit fields."""
    if len(pairs) < 3:
        return np.zeros(3)
    field = calibrated / np.linalg.norm(calibrated, axis=1, keepdims=True)
    predicted = np.einsum("prs,ps->pr", pairs.transposed(), field[pairs.first])
    residual = field[pairs.second] - predicted
    # (J b) × q = -[q]× J b
    cross = np.zeros((len(pairs), 3, 3))
    cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = -predicted[:, 2], predicted[:, 1], -predicted[:, 0]
    cross[:, 1, 0], cross[:, 2, 0], cross[:, 2, 1] = predicted[:, 2], -predicted[:, 1], predicted[:, 0]
    design = -(cross @ pairs.jacobian)
    solution = np.linalg.lstsq(design.reshape(-1, 3), residual.reshape(-1), rcond=None)[0]
    return solution


def kinematic_residual_deg(
    calibrated: np.ndarray, pairs: MotionPairs, gyroscope_bias: np.ndarray | None = None
) -> np.ndarray:
    """Angle (degrees) between each pair's calibrated field at ``j`` and the field at ``i``
    turned by the gyroscope: zero for a perfect calibration in the gyroscope's frame."""
    q = pairs.transposed(gyroscope_bias)
    predicted = np.einsum("prs,ps->pr", q, calibrated[pairs.first])
    measured = calibrated[pairs.second]
    cosine = np.sum(predicted * measured, axis=1) / (
        np.linalg.norm(predicted, axis=1) * np.linalg.norm(measured, axis=1)
    )
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))


def _gyro_input(samples: Any, gyroscope: Any, time: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    if gyroscope is None:
        gyroscope = getattr(samples, "gyroscope", None)
    if time is None:
        time = getattr(samples, "time", None)
    if gyroscope is None:
        raise InputError(
            "a calibration from motion needs the gyroscope of every sample (gx,gy,gz in rad/s); "
            "fit another model for a log without one"
        )
    if time is None:
        raise InputError("a calibration from motion needs the time of every sample (a time column, in seconds)")
    rates = as_vectors(gyroscope, "gyroscope")
    times = np.asarray(time, dtype=float).reshape(-1)
    if rates.shape[0] != n or times.shape[0] != n:
        raise InputError(
            f"the gyroscope has {rates.shape[0]} rows and the time {times.shape[0]}, the magnetometer {n}; they must match"
        )
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise InputError("the sample times must be finite and increase")
    return rates, times


def _sandwich(jacobian: np.ndarray, residual: np.ndarray, pairs: MotionPairs, time: np.ndarray, interval: float):
    """Parameter covariance robust to the pairs' shared samples and to misfit: the
    Gauss–Newton bread around the scores summed over time blocks :data:`BLOCK_INTERVALS`
    pair intervals long (pairs in different blocks share no sample)."""
    rows = 3 * len(pairs)
    bread = np.linalg.pinv(jacobian.T @ jacobian)
    scores = (jacobian[:rows] * residual[:rows, None]).reshape(len(pairs), 3, -1).sum(axis=1)
    block = np.floor((time[pairs.first] - time[0]) / (BLOCK_INTERVALS * interval)).astype(int)
    _, index = np.unique(block, return_inverse=True)
    summed = np.zeros((index.max() + 1, scores.shape[1]))
    np.add.at(summed, index, scores)
    # The priors' rows count as information at the residuals' own scale, so a direction
    # only they decide keeps their (wide) spread instead of none.
    scale = float(np.mean(residual[:rows] ** 2))
    priors = jacobian[rows:]
    return bread @ (summed.T @ summed + scale * priors.T @ priors) @ bread


def _ellipsoid_theta(offset: np.ndarray, matrix: np.ndarray, strength: float) -> np.ndarray:
    """:mod:`rumbo.fit.uncertainty`'s ``θ = (b, U upper)`` (``Uᵀ U = Kᵀ K / F²``), written
    here as that module imports the model table, which imports this one."""
    k = matrix / strength
    upper = np.linalg.cholesky(k.T @ k).T
    return np.concatenate([offset, upper[np.triu_indices(3)]])


def _ellipsoid_covariance(offset: np.ndarray, matrix: np.ndarray, strength: float, covariance: np.ndarray):
    """``(θ, Σ_θ)`` in :mod:`rumbo.fit.uncertainty`'s parameters ``θ = (b, U)``, from the
    covariance of ``(vec K, b)`` (a numerical Jacobian: the rotation of K drops out of U)."""
    theta = _ellipsoid_theta(offset, matrix, strength)
    jacobian = np.zeros((9, 12))
    step = 1e-7 * max(float(np.abs(matrix).max()), 1e-300)
    for column in range(9):
        moved = matrix.ravel().copy()
        moved[column] += step
        jacobian[:, column] = (_ellipsoid_theta(offset, moved.reshape(3, 3), strength) - theta) / step
    jacobian[:3, 9:12] = np.eye(3)
    return theta, jacobian @ covariance @ jacobian.T


class MotionCalibrator(BaseCalibrator):
    """K, b, the magnetometer's mounting on the IMU and the gyroscope's bias, jointly from
    a log with a gyroscope (see the module notes).

    Parameters
    ----------
    field_strength : float, optional
        Median magnitude of the calibrated field, in ``units`` (default 1, normalised).
    units : str, optional
        Unit of the calibrated output.
    raw_units : str, default "counts"
        Unit of the raw samples.
    interval : float, default :data:`INTERVAL_S`
        Seconds between the two samples of a pair.
    lag : "auto" or float, default "auto"
        The magnetometer's delay behind the gyroscope in seconds, or ``"auto"`` to find it
        (0 to :data:`MAX_LAG_S`).
    max_pairs : int, default :data:`MAX_PAIRS`
        Pairs the maximum-likelihood step uses at most.

    ``fit(samples, gyroscope=None, time=None)`` takes a :class:`~rumbo.io.SensorLog`
    (its gyroscope and time), or raw samples with both.

    Attributes
    ----------
    calibration_ : Calibration
        ``calibrated = K (raw - b)`` in the gyroscope's frame.
    mounting_ : ndarray (3, 3)
        The rotation of ``K`` (``K = mounting_ @ S``, ``S`` symmetric positive): from the
        magnetometer's axes to the IMU's.
    gyroscope_bias_ : ndarray (3,)
        The gyroscope's bias, rad/s.
    lag_ : float
        The magnetometer's delay used, seconds.
    covariance_ : ndarray (15, 15)
        Covariance of (vec K row-major at the fitted scale, b, b_g).
    residual_deg_ : float
        RMS kinematic residual angle of the pairs, degrees.
    n_pairs_ : int
    n_samples_ : int

    Examples
    --------
    >>> from rumbo.sim import Gyroscope, Magnetometer, simulate_recording
    >>> sensor = Magnetometer(hard_iron=[30.0, -12.0, 4.0], misalignment_deg=[0.0, 0.0, 90.0], noise=0.2)
    >>> rec = simulate_recording(sensor, n=3000, attitude="tumble", gyroscope=Gyroscope(bias=[0.01, 0, 0]), seed=0)
    >>> fit = MotionCalibrator().fit(rec.magnetometer, rec.gyroscope, rec.time)
    >>> np.round(fit.calibration_.hard_iron_offset)
    array([ 30., -12.,   4.])
    >>> np.round(fit.gyroscope_bias_, 2)
    array([0.01, 0.  , 0.  ])
    """

    def __init__(
        self,
        *,
        field_strength: float | None = None,
        units: str | None = None,
        raw_units: str = "counts",
        interval: float = INTERVAL_S,
        lag: Any = 0.0,
        max_pairs: int = MAX_PAIRS,
    ) -> None:
        self.field_strength = field_strength
        self.units = units
        self.raw_units = raw_units
        self.interval = interval
        self.lag = lag
        self.max_pairs = max_pairs

    def fit(self, samples: Any, gyroscope: Any = None, time: Any = None) -> MotionCalibrator:
        from scipy.optimize import least_squares

        self._forget()
        log = samples
        samples, raw_units, sensitivity = fit_input(samples, self.raw_units)
        x = as_fit_samples(samples)
        rates, times = _gyro_input(log, gyroscope, time, len(x))
        if not (self.interval > 0 and math.isfinite(self.interval)):
            raise InputError(f"interval must be a positive number of seconds; got {self.interval!r}")
        strength, units = resolve_units(self.field_strength, self.units, raw_units)
        attitude = _integrated(rates, times)
        step = float(np.median(np.diff(times)))
        if self.lag == "auto":
            lags = range(0, int(round(MAX_LAG_S / step)) + 1)
        else:
            if not (isinstance(self.lag, (int, float)) and math.isfinite(self.lag) and self.lag >= 0):
                raise InputError(f"lag must be 'auto' or a delay in seconds (≥ 0); got {self.lag!r}")
            lags = [int(round(self.lag / step))]
        best = None
        for lag in lags:
            pairs = motion_pairs(
                x, rates, times, interval=self.interval, lag=lag, attitude=attitude, limit=self.max_pairs
            )
            turned = pairs.angles() > math.radians(2.0)
            if np.count_nonzero(turned) < MIN_PAIRS:
                raise DegenerateDataError(
                    f"the gyroscope shows the body turning by 2° or more within {self.interval:g} s only "
                    f"{np.count_nonzero(turned)} times; a calibration from motion needs the sensor turned while logging"
                )
            matrix, offset_k, value = _linear(x, pairs)
            if best is None or value < best[0]:
                best = (value, lag, pairs, matrix, offset_k)
        _, lag, pairs, matrix, offset_k = best
        offset = np.linalg.lstsq(matrix, offset_k, rcond=None)[0]
        k_norm = float(np.sum(matrix * matrix))
        # The raw field's size, for the noise-free whitened residual's unit and the offset's prior.
        raw_field = float(np.median(np.linalg.norm((x - offset) @ matrix.T, axis=1))) / math.sqrt(k_norm / 3.0)
        theta0 = np.concatenate([matrix.ravel(), offset, np.zeros(3)])
        start = _whitened(theta0, x, pairs, k_norm, 0.0, (0.0, 1.0))[: 3 * len(pairs)]
        vague = (max(float(np.sqrt(np.mean(start**2))), 1e-300), max(raw_field, 1e-300))
        solution = least_squares(
            _whitened, theta0, args=(x, pairs, k_norm, PRIOR_WEIGHT, vague), method="trf", x_scale="jac", max_nfev=200
        )
        theta = solution.x
        k, b, bias = theta[:9].reshape(3, 3), theta[9:12], theta[12:15]
        if np.linalg.det(k) < 0:  # the fit cannot flip det, but keep the convention explicit
            k = -k
        covariance = _sandwich(solution.jac, solution.fun, pairs, times, self.interval)
        magnitude = float(np.median(np.linalg.norm((x - b) @ k.T, axis=1)))
        if not (math.isfinite(magnitude) and magnitude > 0):
            raise DegenerateDataError(
                "the calibration from motion collapsed; record the sensor turning about several axes"
            )
        factor = strength / magnitude
        k = k * factor
        covariance[:9, :] *= factor
        covariance[:, :9] *= factor
        u, _, vt = np.linalg.svd(k)
        mounting = u @ vt
        if np.linalg.det(mounting) < 0:
            u[:, -1] *= -1
            mounting = u @ vt
        calibrated = (x - b) @ k.T
        self.covariance_method_ = "sandwich"
        self.parameter_covariance_ = _ellipsoid_covariance(b, k, strength, covariance[:12, :12])
        self.calibration_ = with_sensitivity(
            Calibration(b, k, field_strength=strength, units=units, raw_units=raw_units, method="motion/kinematic-ml"),
            sensitivity,
        )
        self.mounting_ = mounting
        self.gyroscope_bias_ = bias
        self.lag_ = lag * step
        self.covariance_ = covariance
        self.residual_deg_ = float(np.sqrt(np.mean(kinematic_residual_deg(calibrated, pairs, bias) ** 2)))
        self.pairs_ = pairs
        self.n_pairs_ = len(pairs)
        self.n_samples_ = len(x)
        self.inlier_mask_ = np.ones(len(x), dtype=bool)
        return self
