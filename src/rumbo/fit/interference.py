"""The motors' field, fitted jointly with hard and soft iron.

A current in the power leads adds a field at the compass that grows with the current (or
the throttle): a body-fixed raw offset ``d`` per unit of source ``s``. The ellipsoid
becomes

.. math::  (\\mathbf{m} - \\mathbf{b} - \\mathbf{d}\\,s)^T A\\,(\\mathbf{m} - \\mathbf{b} - \\mathbf{d}\\,s) = 1,

which is the ordinary algebraic fit with three more kinds of design terms (``m_i s``,
``s``, ``s²``): a linear extension. :class:`InterferenceCalibrator` solves it in two
steps, both on normalised samples and a centred, scaled source:

1. **algebraic start**: the general quadric with the extra terms, under a trace
   constraint (a sphere's ``|m|²`` term for ``shape="sphere"``); ``b = -M⁻¹ p`` and
   ``d = -M⁻¹ q`` from its linear parts (its ``s`` and ``s²`` coefficients are left free,
   so the start is consistent without being efficient);
2. **geometric refinement**: Levenberg–Marquardt on the radial residual
   ``|U (m - b - d s)| - 1`` over ``b``, ``U`` (upper triangular, diagonal or a scale)
   and ``d``, whose Jacobian also gives the covariance of every parameter.

**Identifiability.** A source that never varies cannot be told from the offset: ``d s``
is then a constant that ``b`` absorbs. The fit's :class:`~rumbo.fit.interference_estimate.InterferenceEstimate`
says how well the log separates them, and :func:`~rumbo.fit.interference_estimate.require_identifiable`
refuses what it cannot support.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._validate import as_series
from ..errors import DegenerateDataError, InputError
from ..model import INTERFERENCE_SOURCES
from .base import BaseCalibrator, as_fit_samples
from .forms import MATRIX_FORMS, calibration_from_ellipsoid, resolve_units
from .interference_estimate import InterferenceEstimate, canonical_correlation
from .moments import DesignMoments
from .quadric import Ellipsoid, check_spread

__all__ = ["InterferenceCalibrator", "INTERFERENCE_SHAPES", "source_values"]

#: Shapes of ``A`` the joint fit takes: a scale (sphere), a scale per axis, or a full matrix.
INTERFERENCE_SHAPES = ("sphere", "diagonal", "full")

_UPPER = np.triu_indices(3)


def source_values(values: Any, name: str, count: int) -> np.ndarray:
    """The interference source ``name`` as ``count`` finite float64 values, or a clear error."""
    if name not in INTERFERENCE_SOURCES:
        raise InputError(f"the interference source must be 'current' or 'throttle'; got {name!r}")
    return as_series(values, name, count)


class _JointModel:
    """The radial residual ``|U (y - b - d t)| - 1`` of normalised samples ``y`` and source
    ``t``, θ = (b, U's free entries, d), and its Jacobian."""

    def __init__(self, shape: str) -> None:
        self.shape = shape
        self.size = {"sphere": 1, "diagonal": 3, "full": 6}[shape]

    def unpack(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        offset, entries, interference = theta[:3], theta[3 : 3 + self.size], theta[3 + self.size :]
        if self.shape == "sphere":
            matrix = entries[0] * np.eye(3)
        elif self.shape == "diagonal":
            matrix = np.diag(entries)
        else:
            matrix = np.zeros((3, 3))
            matrix[_UPPER] = entries
        return offset, matrix, interference

    def pack(self, offset: np.ndarray, shape_matrix: np.ndarray, interference: np.ndarray) -> np.ndarray:
        if self.shape == "sphere":
            entries = [np.sqrt(np.mean(np.linalg.eigvalsh(shape_matrix)))]
        elif self.shape == "diagonal":
            entries = np.sqrt(np.diag(shape_matrix))
        else:
            entries = np.linalg.cholesky(shape_matrix).T[_UPPER]
        return np.concatenate([offset, entries, interference])

    def _parts(self, theta: np.ndarray, y: np.ndarray, t: np.ndarray):
        offset, matrix, interference = self.unpack(theta)
        free = y - offset - t[:, None] * interference
        field = free @ matrix.T
        return matrix, free, field, np.sqrt(np.einsum("ij,ij->i", field, field))

    def residuals(self, theta: np.ndarray, y: np.ndarray, t: np.ndarray) -> np.ndarray:
        return self._parts(theta, y, t)[3] - 1.0

    def jacobian(self, theta: np.ndarray, y: np.ndarray, t: np.ndarray) -> np.ndarray:
        matrix, free, field, norm = self._parts(theta, y, t)
        unit = field / np.where(norm > 0, norm, 1.0)[:, None]
        along = unit @ matrix  # ∂|U w|/∂w
        if self.shape == "sphere":
            shape_columns = np.einsum("ij,ij->i", unit, free)[:, None]
        elif self.shape == "diagonal":
            shape_columns = unit * free
        else:
            shape_columns = np.column_stack([unit[:, j] * free[:, k] for j, k in zip(*_UPPER)])
        return np.hstack([-along, shape_columns, -t[:, None] * along])


def _algebraic_start(y: np.ndarray, t: np.ndarray, shape: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(b, A, d) of the quadric with source terms (normalised coordinates)."""
    n = len(y)
    linear = np.column_stack([2.0 * y, 2.0 * t[:, None] * y, t, t * t, np.ones(n)])
    if shape == "sphere":
        solution, *_ = np.linalg.lstsq(linear, -np.einsum("ij,ij->i", y, y), rcond=None)
        quadratic = np.eye(3)
        p, q = solution[:3], solution[3:6]
    else:
        squares = y * y
        cross = 2.0 * np.column_stack([y[:, 1] * y[:, 2], y[:, 0] * y[:, 2], y[:, 0] * y[:, 1]])
        design = np.column_stack([squares, cross, linear] if shape == "full" else [squares, linear])
        # min |D p|² subject to trace(M) = 1: p ∝ S⁺ e.
        scatter = design.T @ design
        constraint = np.zeros(design.shape[1])
        constraint[:3] = 1.0
        p_all = np.linalg.lstsq(scatter, constraint, rcond=1e-13)[0]
        p_all = p_all / (constraint @ p_all)
        quadratic = np.diag(p_all[:3])
        if shape == "full":
            quadratic[1, 2] = quadratic[2, 1] = p_all[3]
            quadratic[0, 2] = quadratic[2, 0] = p_all[4]
            quadratic[0, 1] = quadratic[1, 0] = p_all[5]
        rest = p_all[6:] if shape == "full" else p_all[3:]
        p, q = rest[:3], rest[3:6]
    if not np.linalg.eigvalsh(quadratic)[0] > 0:  # not an ellipsoid: start from the sphere's
        return _algebraic_start(y, t, "sphere")
    offset = -np.linalg.solve(quadratic, p)
    interference = -np.linalg.solve(quadratic, q)
    free = y - offset - t[:, None] * interference
    level = float(np.mean(np.einsum("ij,jk,ik->i", free, quadratic, free)))
    if not level > 0:
        raise DegenerateDataError("the joint fit of the motors' field found no ellipsoid; record a fuller sweep")
    return offset, quadratic / level, interference


class InterferenceCalibrator(BaseCalibrator):
    """Fit hard iron, soft iron and the motors' field together: ``K (raw - b - d s)``.

    Parameters
    ----------
    shape : {"full", "diagonal", "sphere"}, default "full"
        Of the ellipsoid (the models ``ellipsoid``, ``diagonal`` and ``sphere``).
    source : {"current", "throttle"}, default "current"
        What ``s`` is: battery current (A) or throttle (0 to 1).
    matrix : {"symmetric", "cholesky"}, default "symmetric"
        Form of ``K`` (see :mod:`rumbo.fit.forms`).
    field_strength : float, optional
        Radius of the calibrated sphere in ``units`` (default 1).
    units : str, optional
        Unit of the calibrated output.
    raw_units : str, default "counts"
        Unit of the raw samples.

    Attributes
    ----------
    calibration_ : Calibration
        With ``interference`` = ``d`` and ``interference_source`` = ``source``.
    estimate_ : InterferenceEstimate
        ``d``, its covariance and how well the log separates it from the offset.
    offset_std_ : ndarray, shape (3,)
        Standard error of the offset at zero source, raw units.
    residual_std_ : float
        Standard deviation of the radial residual, relative to the field.
    n_samples_ : int

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, Motors, simulate_recording
    >>> rec = simulate_recording(Magnetometer(hard_iron=[30.0, -12.0, 4.0], noise=0.2), n=3000, attitude="tumble",
    ...                          motors=Motors(field_per_ampere=[0.4, -0.2, 0.6]), seed=0)
    >>> fit = InterferenceCalibrator().fit(rec.magnetometer, rec.current)
    >>> np.round(fit.calibration_.interference, 2), np.round(fit.calibration_.hard_iron_offset)
    (array([ 0.4, -0.2,  0.6]), array([ 30., -12.,   4.]))
    """

    def __init__(
        self,
        *,
        shape: str = "full",
        source: str = "current",
        matrix: str = "symmetric",
        field_strength: float | None = None,
        units: str | None = None,
        raw_units: str = "counts",
    ) -> None:
        self.shape = shape
        self.source = source
        self.matrix = matrix
        self.field_strength = field_strength
        self.units = units
        self.raw_units = raw_units

    def _check_settings(self) -> None:
        if self.shape not in INTERFERENCE_SHAPES:
            raise InputError(f"shape must be one of {', '.join(INTERFERENCE_SHAPES)}; got {self.shape!r}")
        if self.source not in INTERFERENCE_SOURCES:
            raise InputError(f"source must be one of {', '.join(INTERFERENCE_SOURCES)}; got {self.source!r}")
        if self.matrix not in MATRIX_FORMS:
            raise InputError(f"matrix must be one of {', '.join(MATRIX_FORMS)}; got {self.matrix!r}")

    def fit(self, samples: Any, source: Any = None) -> InterferenceCalibrator:
        """Fit raw samples (N×3) and the source of each (N values); returns ``self``."""
        self._forget()
        self._check_settings()
        x = as_fit_samples(samples)
        if source is None:
            raise InputError(f"the joint fit needs the {self.source} of every sample (source=...)")
        s = source_values(source, self.source, x.shape[0])
        model = _JointModel(self.shape)
        needed = 2 * (model.size + 6)
        if x.shape[0] < needed:
            raise InputError(
                f"samples has {x.shape[0]} samples; the joint fit of a {self.shape} ellipsoid and the motors' field "
                f"has {model.size + 6} parameters and needs at least {needed} (record a longer log)"
            )
        check_spread(DesignMoments.from_samples(x))
        strength, units = resolve_units(self.field_strength, self.units, self.raw_units)
        shift = x.mean(axis=0)
        scale = float(np.sqrt(np.mean(np.einsum("ij,ij->i", x - shift, x - shift))))
        y = (x - shift) / scale
        s_mean, s_std = float(s.mean()), float(s.std())
        t = (s - s_mean) / s_std if s_std > 0 else np.zeros_like(s)
        theta = model.pack(*_algebraic_start(y, t, self.shape))
        if s_std > 0:
            import scipy.optimize  # imported when a fit needs it: a plain rumbo fit loads no scipy

            solution = scipy.optimize.least_squares(
                model.residuals, theta, jac=model.jacobian, args=(y, t), method="lm", xtol=1e-12, ftol=1e-12
            )
            theta = solution.x
        jac = model.jacobian(theta, y, t)
        residual = model.residuals(theta, y, t)
        offset_n, matrix_n, interference_n = model.unpack(theta)
        shape_matrix = matrix_n.T @ matrix_n
        if not (np.all(np.isfinite(theta)) and np.linalg.eigvalsh(shape_matrix)[0] > 0):
            raise DegenerateDataError(
                "the joint fit of the motors' field did not converge to an ellipsoid; record a fuller sweep"
            )
        # Back to raw units: x - b - d s = scale (y - b̃ - d̃ t) with t = (s - s̄) / σ_s.
        gain = scale / s_std if s_std > 0 else 0.0
        interference = gain * interference_n
        offset = shift + scale * offset_n - interference * s_mean
        covariance_n = _covariance(jac, residual)
        size = model.size
        rows = np.r_[0:3, 3 + size : 6 + size]
        to_raw = np.zeros((6, 6))  # (b, d) from (b̃, d̃)
        to_raw[:3, :3] = scale * np.eye(3)
        to_raw[:3, 3:] = -s_mean * gain * np.eye(3)
        to_raw[3:, 3:] = gain * np.eye(3)
        block = covariance_n[np.ix_(rows, rows)]
        covariance = to_raw @ block @ to_raw.T if np.all(np.isfinite(block)) else np.full((6, 6), np.inf)
        ellipsoid = Ellipsoid(centre=offset, shape=shape_matrix / scale**2)
        method = {"full": "ellipsoid", "diagonal": "diagonal", "sphere": "sphere"}[self.shape]
        calibration = calibration_from_ellipsoid(
            ellipsoid,
            form=self.matrix,
            field_strength=strength,
            units=units,
            raw_units=self.raw_units,
            method=f"{method}/joint-{self.source}+geometric/{self.matrix}",
        )
        self.calibration_ = dataclasses.replace(calibration, interference=interference, interference_source=self.source)
        columns = jac / np.maximum(np.linalg.norm(jac, axis=0), 1e-300)
        self.estimate_ = InterferenceEstimate(
            source=self.source,
            interference=interference,
            covariance=covariance[3:, 3:],
            offset_correlation=canonical_correlation(covariance) if np.all(np.isfinite(covariance)) else 1.0,
            condition_number=float(np.linalg.cond(columns.T @ columns)),
            to_field=calibration.soft_iron_matrix / strength,
            source_peak=float(np.abs(s).max()),
            source_min=float(s.min()),
            source_max=float(s.max()),
            source_std=s_std,
            n_samples=int(x.shape[0]),
        )
        self.offset_std_ = np.sqrt(np.maximum(np.diag(covariance[:3, :3]), 0.0))
        self.residual_std_ = float(residual.std())
        self.n_samples_ = int(x.shape[0])
        return self

    def transform(self, samples: Any, source: Any = None) -> np.ndarray:
        """Calibrate ``samples`` taken at ``source``."""
        return self._check_fitted().apply(samples, source)

    def fit_transform(self, samples: Any, source: Any = None) -> np.ndarray:
        """``fit(samples, source)`` then ``transform(samples, source)``."""
        return self.fit(samples, source).transform(samples, source)


def _covariance(jac: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """``σ² (JᵀJ)⁻¹`` with ``σ²`` the residual variance (infinite where ``JᵀJ`` is singular)."""
    dof = max(jac.shape[0] - jac.shape[1], 1)
    variance = float(residual @ residual) / dof
    normal = jac.T @ jac
    try:
        inverse = np.linalg.inv(normal)
    except np.linalg.LinAlgError:
        return np.full(normal.shape, np.inf)
    if not np.all(np.isfinite(inverse)) or np.linalg.cond(normal) > 1e15:
        return np.full(normal.shape, np.inf)
    return inverse * variance
