"""Adjusted least squares (ALS): ellipsoid fits without the noise's bias — rumbo's default.

An algebraic fit minimises ``pᵀ S p`` over the quadric's coefficients ``p``, with ``S`` the
scatter of the design vectors of noisy samples. Noise makes ``E[S]`` the noise-free
scatter plus terms in σ², so every algebraic fit (Li–Griffiths included) is biased by
O(σ²) — a bias a partial sweep amplifies to percents of the field (a vehicle that tilts
±30°). ALS (Kukush, Markovsky & Van Huffel 2004; Markovsky et al. 2004) replaces each
monomial by its Hermite polynomial, whose expectation is the noise-free monomial:

    y² → y² − s,   y³ → y³ − 3 s y,   y⁴ → y⁴ − 6 s y² + 3 s²   (per axis; products multiply)

so the corrected scatter is ``S_als(s) = S − s N1 + s² N2`` with ``E[S_als(σ²)]`` the
noise-free scatter, which is singular with the true quadric as its null vector. The noise
variance is found where the smallest eigenvalue of ``S_als`` first reaches zero (the
fixed point ``s ← 1 / μ_max(L⁻¹ (N1 − s N2) L⁻ᵀ)``, ``S = L Lᵀ``, which rises monotonically
to that first root from ``s = 0``), and the estimate is that null vector.

The correction is linear in the 35 monomial sums the moments already hold
(:class:`~rumbo.fit.moments.DesignMoments`), so streaming, merging files and threads and
the C library's online calibrator keep working: they merge sums and correct once. The
noise is assumed isotropic in raw units (per-axis noise ratios can be given).
:func:`parameter_covariance` gives the estimate's first-order covariance from the same
sums; it covers the true error in the Monte Carlo of tests/fit/test_als_coverage.py.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from functools import cache

import numpy as np

from ..errors import DegenerateDataError, NotAnEllipsoidError
from .moments import DIAGONAL_TERMS, SPHERE_MAP, DesignMoments
from .quadric import Ellipsoid, check_spread

__all__ = ["ALSFit", "fit_als", "fit_als_known_radius", "parameter_covariance", "SHAPES", "TRUST_LIMIT"]

#: The models' shapes (:attr:`rumbo.fit.models.Model.shape`) ALS fits.
SHAPES = ("sphere", "diagonal", "full")

#: Largest offset standard error (share of the field radius) for which the first-order
#: covariance is trusted: beyond it the coverage does not determine the model (Monte Carlo).
TRUST_LIMIT = 0.02

# The 35 monomials (exponents of y1, y2, y3) and the design vector
# v(y) = [y1², y2², y3², 2 y2 y3, 2 y1 y3, 2 y1 y2, 2 y1, 2 y2, 2 y3, 1] as (coefficient, exponent).
_MONOMIALS = tuple((a, b, c) for degree in range(5) for a in range(degree, -1, -1) for b in range(degree - a, -1, -1) for c in [degree - a - b])  # fmt: skip
_INDEX = {exponent: k for k, exponent in enumerate(_MONOMIALS)}
_DESIGN = (
    (1, (2, 0, 0)), (1, (0, 2, 0)), (1, (0, 0, 2)), (2, (0, 1, 1)), (2, (1, 0, 1)), (2, (1, 1, 0)),
    (2, (1, 0, 0)), (2, (0, 1, 0)), (2, (0, 0, 1)), (1, (0, 0, 0)),
)  # fmt: skip
_TERM = np.array([[_INDEX[tuple(np.add(ei, ej))] for _, ej in _DESIGN] for _, ei in _DESIGN])
_COEFFICIENT = np.array([[ci * cj for cj, _ in _DESIGN] for ci, _ in _DESIGN], dtype=float)
_FIRST = {k: tuple(np.argwhere(_TERM == k)[0]) for k in range(len(_MONOMIALS))}
_UPPER = np.triu_indices(3)
_QUADRATIC_TERMS = {"full": 6, "diagonal": 3, "sphere": 1}
# Hermite polynomials He_k(y; t) = Σ_j Σ_p H[k][j][p] t^p y^j, E[He_k(y0 + e; t)] = y0^k for e ~ N(0, t).
_HERMITE = {0: {0: {0: 1.0}}, 1: {1: {0: 1.0}}, 2: {2: {0: 1.0}, 0: {1: -1.0}},
            3: {3: {0: 1.0}, 1: {1: -3.0}}, 4: {4: {0: 1.0}, 2: {1: -6.0}, 0: {2: 3.0}}}  # fmt: skip


def _sums(scatter: np.ndarray) -> np.ndarray:
    """The 35 monomial sums held in a design scatter."""
    return np.array([scatter[_FIRST[k]] / _COEFFICIENT[_FIRST[k]] for k in range(len(_MONOMIALS))])


def _scatter(sums: np.ndarray) -> np.ndarray:
    return sums[..., _TERM] * _COEFFICIENT


@cache
def _operator(ratios: tuple[float, float, float]) -> np.ndarray:
    """T (3×35×35): corrected sums ``C(s) = (T₀ + s T₁ + s² T₂) M`` for per-axis noise ``ratios · s``."""
    operator = np.zeros((3, len(_MONOMIALS), len(_MONOMIALS)))
    for k, exponents in enumerate(_MONOMIALS):
        for lower in np.ndindex(*(e + 1 for e in exponents)):
            polynomial = np.array([1.0])
            for axis, (e, j) in enumerate(zip(exponents, lower)):
                terms = _HERMITE[e].get(j, {})
                coefficients = np.array([terms.get(p, 0.0) * ratios[axis] ** p for p in range(3)])
                polynomial = np.convolve(polynomial, coefficients)
            operator[:, k, _INDEX[lower]] += np.pad(polynomial, (0, 3))[:3]
    return operator


def _reduce(matrix: np.ndarray, shape: str) -> np.ndarray:
    if shape == "full":
        return matrix
    if shape == "diagonal":
        index = np.array(DIAGONAL_TERMS)
        return matrix[np.ix_(index, index)]
    return SPHERE_MAP @ matrix @ SPHERE_MAP.T


def _matrices(sums: np.ndarray, ratios: tuple[float, float, float], shape: str) -> tuple[np.ndarray, ...]:
    """``(S, N1, N2)`` of ``S_als(s) = S − s N1 + s² N2`` for the model's design."""
    terms = _operator(ratios) @ sums  # coefficients of s⁰, s¹, s²
    return tuple(_reduce(sign * _scatter(terms[p]), shape) for p, sign in zip(range(3), (1.0, -1.0, 1.0)))


def _noise_root(S: np.ndarray, N1: np.ndarray, N2: np.ndarray) -> tuple[float, np.ndarray]:
    """The smallest ``s ≥ 0`` with ``λ_min(S − s N1 + s² N2) = 0``, and the null vector."""
    eigenvalues, vectors = np.linalg.eigh(S)
    if eigenvalues[0] <= 1e-14 * eigenvalues[-1]:  # noise-free data: S is singular already
        return 0.0, vectors[:, 0]
    inverse = np.linalg.inv(np.linalg.cholesky(S))
    s, vector = 0.0, vectors[:, 0]
    for _ in range(50):
        mu, w = np.linalg.eigh(inverse @ (N1 - s * N2) @ inverse.T)
        if not mu[-1] > 0:
            raise DegenerateDataError("the noise of these samples cannot be estimated; record a fuller sweep")
        s_new, vector = 1.0 / mu[-1], inverse.T @ w[:, -1]
        converged = abs(s_new - s) <= 1e-14 * s_new
        s = s_new
        if converged:
            break
    return float(s), vector / np.linalg.norm(vector)


def _expand(p: np.ndarray, shape: str) -> np.ndarray:
    """The model's coefficients as the full 10-term design vector."""
    if shape == "full":
        return p
    full = np.zeros(10)
    if shape == "diagonal":
        full[np.array(DIAGONAL_TERMS)] = p
    else:
        full[:3], full[6:] = p[0], p[1:]
    return full


def _design_vector(centre: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """p of ``(y − c)ᵀ A (y − c) − 1``."""
    ac = shape @ centre
    return np.array([*np.diag(shape), shape[1, 2], shape[0, 2], shape[0, 1], *(-ac), centre @ ac - 1.0])


def _quadric_to_ellipsoid(p: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    a, b, c, f, g, h = p[:6]
    quadratic = np.array([[a, h, g], [h, b, f], [g, f, c]])
    try:
        centre = -np.linalg.solve(quadratic, p[6:9])
    except np.linalg.LinAlgError:
        return None
    level = float(centre @ quadratic @ centre - p[9])
    if not (np.isfinite(level) and level != 0):
        return None
    shape = quadratic / level
    shape = (shape + shape.T) / 2.0
    if not (np.isfinite(shape).all() and np.linalg.eigvalsh(shape)[0] > 0):
        return None
    return centre, shape


@dataclasses.dataclass(frozen=True, eq=False)
class ALSFit:
    """An ALS ellipsoid and what its covariance needs.

    ``ellipsoid`` is raw; ``sigma2`` the noise variance in raw units² (estimated unless
    given); ``moments`` the centred moments the fit used; ``shape`` the model's shape;
    ``known_radius`` when the radius was held."""

    ellipsoid: Ellipsoid
    sigma2: float
    estimated: bool
    moments: DesignMoments
    shape: str
    ratios: tuple[float, float, float]
    known_radius: float | None = None

    @property
    def noise_std(self) -> float:
        """The noise's standard deviation per axis, raw units (isotropic part)."""
        return float(math.sqrt(max(self.sigma2, 0.0)))


def fit_als(
    moments: DesignMoments,
    shape: str = "full",
    *,
    sigma2: float | None = None,
    ratios: Sequence[float] = (1.0, 1.0, 1.0),
) -> ALSFit:
    """The ALS ellipsoid of the model ``shape`` (``"full"``, ``"diagonal"``, ``"sphere"``).

    ``sigma2``: the noise variance in raw units², when known (default: estimated).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> u = rng.normal(size=(20000, 3))
    >>> truth = 40.0 * u / np.linalg.norm(u, axis=1, keepdims=True) * [1.0, 1.1, 0.9] + [10.0, -5.0, 3.0]
    >>> result = fit_als(DesignMoments.from_samples(truth + rng.normal(0.0, 1.0, truth.shape)))
    >>> np.round(result.ellipsoid.centre, 1), round(result.noise_std, 2)
    (array([10., -5.,  3.]), 1.0)
    """
    if shape not in SHAPES:
        raise ValueError(f"shape must be one of {', '.join(SHAPES)}; got {shape!r}")
    ratios = tuple(float(value) for value in ratios)
    centred = moments.centred()
    check_spread(centred)
    S, N1, N2 = _matrices(_sums(centred.scatter), ratios, shape)
    if sigma2 is None:
        s, p = _noise_root(S, N1, N2)
    else:
        s = float(sigma2) / centred.scale**2
        p = _smallest_with_fixed_quadratic(S - s * N1 + s * s * N2, _QUADRATIC_TERMS[shape])
    found = _quadric_to_ellipsoid(_expand(p, shape))
    if found is None:
        raise NotAnEllipsoidError(
            "the samples fit a hyperboloid better than any ellipsoid: they are disturbed (iron, magnets, "
            "currents nearby) or cover too few directions; record a fuller sweep away from metal, "
            "or try --method sphere"
        )
    centre, ellipse = found
    raw = Ellipsoid(centred.shift + centred.scale * centre, ellipse / centred.scale**2)
    return ALSFit(raw, s * centred.scale**2, sigma2 is None, centred, shape, ratios)


def _smallest_with_fixed_quadratic(matrix: np.ndarray, q: int) -> np.ndarray:
    """argmin pᵀ M p subject to |Q|_F = 1 (known noise): the Schur complement on the
    quadratic terms, then its smallest eigenvector in the Frobenius metric."""
    s11, s12, s22 = matrix[:q, :q], matrix[:q, q:], matrix[q:, q:]
    x = np.linalg.solve(s22, s12.T)
    metric = {6: np.array([1, 1, 1, 2, 2, 2.0]), 3: np.ones(3), 1: np.array([3.0])}[q]
    m = 1.0 / np.sqrt(metric)
    _, vectors = np.linalg.eigh(((s11 - s12 @ x) * m[:, None]) * m[None, :])
    first = vectors[:, 0] * m
    return np.concatenate([first, -x @ first])


def _unpack_fixed(phi: np.ndarray, shape: str, log_det: float) -> tuple[np.ndarray, np.ndarray]:
    centre = phi[:3]
    if shape == "sphere":
        return centre, np.eye(3) * math.exp(log_det / 3.0)
    upper = np.diag(np.exp([phi[3], phi[4], log_det - phi[3] - phi[4]]))
    if shape == "full":
        upper[0, 1], upper[0, 2], upper[1, 2] = phi[5:8]
    return centre, upper


def fit_als_known_radius(moments: DesignMoments, radius: float, shape: str = "full") -> ALSFit:
    """ALS with the geometric-mean radius ``det(A)^(-1/6)`` held at ``radius`` (raw units):
    minimises the corrected objective ``pᵀ S_als(σ²) p`` (whose expectation is the
    noise-free one, so the minimiser is consistent) by Levenberg–Marquardt, with σ² from
    the free fit of the same model (the sphere's when the free fit is no ellipsoid)."""
    try:
        free = fit_als(moments, shape)
    except NotAnEllipsoidError:
        free = fit_als(moments, "sphere")
    centred = free.moments
    s = free.sigma2 / centred.scale**2
    S, N1, N2 = _matrices(_sums(centred.scatter), free.ratios, "full")
    corrected = S - s * N1 + s * s * N2
    log_det = -3.0 * math.log(radius / centred.scale)
    centre0 = (free.ellipsoid.centre - centred.shift) / centred.scale
    upper0 = np.linalg.cholesky(free.ellipsoid.shape * centred.scale**2).T
    upper0 /= np.prod(np.diag(upper0)) ** (1.0 / 3.0) * (radius / centred.scale)
    extra = {"sphere": [], "diagonal": np.log(np.diag(upper0))[:2], "full": [*np.log(np.diag(upper0))[:2], upper0[0, 1], upper0[0, 2], upper0[1, 2]]}  # fmt: skip
    phi = np.concatenate([centre0, extra[shape]])

    def objective(phi: np.ndarray) -> tuple[float, np.ndarray]:
        centre, upper = _unpack_fixed(phi, shape, log_det)
        p = _design_vector(centre, upper.T @ upper)
        return float(p @ corrected @ p), p

    value, p = objective(phi)
    damping = 1e-3
    with np.errstate(over="ignore", invalid="ignore"):  # a trial step that overflows is rejected below
        phi = _levenberg_marquardt(objective, phi, value, p, corrected, damping)
    centre, upper = _unpack_fixed(phi, shape, log_det)
    raw = Ellipsoid(centred.shift + centred.scale * centre, upper.T @ upper / centred.scale**2)
    return ALSFit(raw, free.sigma2, True, centred, shape, free.ratios, known_radius=float(radius))


def _levenberg_marquardt(
    objective, phi: np.ndarray, value: float, p: np.ndarray, corrected: np.ndarray, damping: float
) -> np.ndarray:
    """Minimise ``objective(φ) = pᵀ corrected p`` from ``phi``; a trial whose value is not
    finite (an overflowing step) counts as no improvement, and damping that overflows the
    normal equations ends the search where it is."""
    for _ in range(100):
        jacobian = _numeric_jacobian(lambda q: objective(q)[1], phi)
        hessian, gradient = jacobian.T @ corrected @ jacobian, jacobian.T @ corrected @ p
        if not (np.isfinite(hessian).all() and np.isfinite(gradient).all()):
            raise DegenerateDataError(
                "the fit with the radius held fixed did not converge: the samples do not determine it"
            )
        # Marquardt's scaling by the diagonal, floored so that a parameter the data leave
        # undetermined (a zero column of the Jacobian) still gets a damped, finite step.
        scaling = np.maximum(np.diag(hessian), 1e-12 * max(float(np.max(np.diag(hessian))), 1e-300))
        for _ in range(30):
            damped = hessian + damping * np.diag(scaling)
            if not np.isfinite(damped).all():  # damped past the floating-point range: no step is left to take
                return phi
            step = np.linalg.lstsq(damped, -gradient, rcond=None)[0]
            trial, trial_p = objective(phi + step)
            if trial < value:
                phi, value, p = phi + step, trial, trial_p
                damping = max(damping / 10.0, 1e-12)
                break
            damping *= 10.0
        else:
            break
        if np.max(np.abs(step)) < 1e-12:
            break
    return phi


def _numeric_jacobian(function, phi: np.ndarray, step: float = 1e-7) -> np.ndarray:
    base = function(phi)
    return np.column_stack([(function(phi + step * e) - base) / step for e in np.eye(len(phi))])


def _polynomial(quadratic: np.ndarray, linear: np.ndarray, constant: float) -> np.ndarray:
    """Design vector of ``yᵀ Q y + 2 wᵀ y + e``."""
    return np.array([*np.diag(quadratic), quadratic[1, 2], quadratic[0, 2], quadratic[0, 1], *linear, constant])


def _design_jacobian(centre: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Columns: design vectors of ∂f/∂φ for ``f = |U (y − c)|² − 1``, φ = (c, U upper)."""
    shape = upper.T @ upper
    columns = [_polynomial(np.zeros((3, 3)), -shape[i], 2.0 * (shape @ centre)[i]) for i in range(3)]
    for j, k in zip(*_UPPER):
        u, e = upper[j], np.eye(3)[k]
        quadratic = np.outer(u, e) + np.outer(e, u)
        columns.append(_polynomial(quadratic, -(centre[k] * u + (u @ centre) * e), 2.0 * (u @ centre) * centre[k]))
    return np.column_stack(columns)


def _free_directions(shape: str, upper: np.ndarray, fixed_radius: bool) -> np.ndarray:
    """Columns: the directions in φ = (c, U upper) the model's parameters span."""
    diagonal = [3, 6, 8]
    if shape == "full":
        columns = np.eye(9)
    else:
        parts = [np.eye(9)[:, :3]]
        parts.append(
            np.eye(9)[:, diagonal] if shape == "diagonal" else np.eye(9)[:, diagonal].sum(axis=1, keepdims=True)
        )
        columns = np.hstack(parts)
    if fixed_radius:  # keep det U (the radius) fixed
        gradient = np.zeros(9)
        gradient[diagonal] = 1.0 / np.diag(upper)
        _, _, vt = np.linalg.svd((gradient @ columns)[None, :])
        columns = columns @ vt[1:].T
    return columns


def parameter_covariance(fit: ALSFit) -> tuple[np.ndarray, np.ndarray]:
    """``(θ, Σ)``: θ = (b, U upper) in raw units (``UᵀU = A``) and its first-order covariance,
    from the fit's own sums, including the noise estimate's share.

        Σ_φ = B⁻¹ M B⁻¹ + (dφ/ds)(dφ/ds)ᵀ Var(ŝ),   B = Pᵀ S_als(ŝ) P,   M ≈ ŝ · mean(∇fᵀR∇f) · B,
        dφ/ds = B⁻¹ Pᵀ (N1 − 2ŝ N2) p,               Var(ŝ) = 2ŝ² Σ(∇fᵀR∇f)² / (Σ∇fᵀR∇f)²

    with ``P`` the design Jacobian of ``f = |U (y − c)|² − 1`` and ``ŝ`` taken with ``N − p``
    degrees of freedom (the root behaves as a residual variance).
    """
    centred, ratios = fit.moments, np.asarray(fit.ratios)
    s_fit = fit.sigma2 / centred.scale**2
    S, N1, N2 = _matrices(_sums(centred.scatter), fit.ratios, "full")
    corrected = S - s_fit * N1 + s_fit * s_fit * N2
    free = {"full": 9, "diagonal": 6, "sphere": 4}[fit.shape] - (fit.known_radius is not None)
    n = centred.count
    s = s_fit * n / max(n - free, 1.0) if fit.estimated else s_fit
    centre = (fit.ellipsoid.centre - centred.shift) / centred.scale
    shape = fit.ellipsoid.shape * centred.scale**2
    upper = np.linalg.cholesky(shape).T
    p = _design_vector(centre, shape)
    directions = _free_directions(fit.shape, upper, fit.known_radius is not None)
    jacobian = _design_jacobian(centre, upper) @ directions
    bread = jacobian.T @ corrected @ jacobian
    try:
        inverse = np.linalg.inv(bread)
    except np.linalg.LinAlgError:
        return np.full(9, np.nan), np.full((9, 9), np.inf)
    weighted = ratios[:, None] * shape
    gradient_norm = 4.0 * _polynomial(
        shape @ weighted, -(shape @ weighted @ centre), float(centre @ shape @ weighted @ centre)
    )
    total = float(gradient_norm @ corrected[9])  # Σ ∇fᵀR∇f over the samples (corrected sums)
    total_squares = float(gradient_norm @ corrected @ gradient_norm)
    covariance = inverse @ (s * (total / n) * bread) @ inverse
    if fit.estimated and fit.known_radius is None:
        d_phi = inverse @ jacobian.T @ ((N1 - 2.0 * s_fit * N2) @ p)
        covariance = covariance + np.outer(d_phi, d_phi) * (2.0 * s * s * total_squares / total**2)
    scales = np.diag(np.concatenate([np.full(3, centred.scale), np.full(6, 1.0 / centred.scale)]))
    theta = np.concatenate([fit.ellipsoid.centre, (upper / centred.scale)[_UPPER]])
    return theta, scales @ directions @ covariance @ directions.T @ scales.T
