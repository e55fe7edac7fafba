"""What a calibration's uncertainty means for heading.

:func:`expected_heading_error` turns the covariance of a fit's parameters
(:class:`rumbo.fit.uncertainty.Uncertainty`) into the heading error the calibration alone
causes on a level board at a site's inclination: it draws calibrations from
``N(θ, Σ)``, measures each one's RMS heading error against the fitted one over 36
headings, and reports the 68.3 % and 95.4 % quantiles of those RMS errors — honest 1σ
and 2σ bounds of a positive, non-Gaussian number.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..conventions import wrap180
from ..errors import InputError
from ..fit.uncertainty import UPPER, Uncertainty
from ..model import Calibration

__all__ = ["HeadingError", "expected_heading_error"]


@dataclasses.dataclass(frozen=True)
class HeadingError:
    """The heading error a calibration's uncertainty alone causes on a level board: the
    68.3 % (``deg``, the 1σ bound) and 95.4 % (``deg_95``, 2σ) quantiles of the RMS
    heading error over calibrations drawn from the covariance, and that RMS's root mean
    square (``rms_deg``)."""

    deg: float
    deg_95: float
    rms_deg: float


def _headings_deg(calibrated: np.ndarray) -> np.ndarray:
    """Heading of a level board (FRD body): ``atan2(-m_y, m_x)``."""
    return np.degrees(np.arctan2(-calibrated[..., 1], calibrated[..., 0]))


def _symmetric_root(covariance: np.ndarray) -> np.ndarray | None:
    """The symmetric square root of ``covariance``, its rounding-level negative eigenvalues
    taken as zero; None when it is not finite or has a negative eigenvalue beyond rounding
    (the information matrix was numerically singular: some parameter is not determined).

    Examples
    --------
    >>> _symmetric_root(np.array([[4.0, 0.0], [0.0, -1e-17]]))
    array([[2., 0.],
           [0., 0.]])
    >>> _symmetric_root(np.array([[1.0, 0.0], [0.0, -0.5]])) is None
    True
    """
    if not np.isfinite(covariance).all():
        return None
    eigenvalues, eigenvectors = np.linalg.eigh((covariance + covariance.T) / 2.0)
    # Inverting a well-conditioned information matrix leaves eigenvalues that are negative by
    # at most a few ulps of the largest; 1e-12 of it is far beyond that.
    if eigenvalues.min() < -1e-12 * max(eigenvalues.max(), 0.0):
        return None
    return (eigenvectors * np.sqrt(np.maximum(eigenvalues, 0.0))) @ eigenvectors.T


def expected_heading_error(
    calibration: Calibration,
    uncertainty: Uncertainty,
    inclination_deg: float,
    *,
    draws: int = 400,
    seed: int = 0,
) -> HeadingError:
    """The heading error (degrees) the calibration's uncertainty alone causes on a level
    board at a site of the given inclination (see :class:`HeadingError`); infinite when the
    covariance is not usable.

    Grows as ``1 / cos(inclination)``: the horizontal field carries the heading.

    Examples
    --------
    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> from rumbo.fit import EllipsoidCalibrator
    >>> from rumbo.fit.uncertainty import parameter_covariance
    >>> rec = simulate_recording(Magnetometer(noise=0.23), n=1000, seed=0)
    >>> cal = EllipsoidCalibrator().fit(rec.magnetometer).calibration_
    >>> u = parameter_covariance(rec.magnetometer, cal)
    >>> equator, north = (expected_heading_error(cal, u, i) for i in (0.0, 70.0))
    >>> bool(equator.deg < north.deg), bool(equator.deg < equator.deg_95 < 0.2)
    (True, True)
    """
    inclination = np.radians(float(inclination_deg))
    if not abs(inclination_deg) < 90.0:
        raise InputError(f"inclination_deg must be between -90 and 90 (exclusive); got {inclination_deg!r}")
    k = calibration.soft_iron_matrix / calibration.field_strength
    symmetric = np.allclose(k, k.T, rtol=0.0, atol=1e-12 * np.abs(k).max())
    headings = np.radians(np.arange(0.0, 360.0, 10.0))
    horizontal = np.cos(inclination)
    field = np.column_stack(
        [horizontal * np.cos(headings), -horizontal * np.sin(headings), np.full_like(headings, np.sin(inclination))]
    )
    raw = field @ np.linalg.inv(k).T + calibration.hard_iron_offset
    reference = _headings_deg(field)
    unknown = HeadingError(float("inf"), float("inf"), float("inf"))
    root = _symmetric_root(uncertainty.covariance)
    if root is None:
        return unknown
    # Draws through the symmetric square root, unique and continuous in the covariance (an
    # eigenvector basis is not, where eigenvalues repeat or vanish: the diagonal model's
    # zeros), so the same fit summed in another order gives the same estimate.
    normal = np.random.default_rng(seed).standard_normal((int(draws), root.shape[0]))
    draws_theta = uncertainty.parameters + normal @ root
    uppers = np.zeros((len(draws_theta), 3, 3))
    uppers[:, UPPER[0], UPPER[1]] = draws_theta[:, 3:]
    shapes = np.swapaxes(uppers, 1, 2) @ uppers
    if symmetric:  # K = A^{1/2}, batched
        eigenvalues, eigenvectors = np.linalg.eigh(shapes)
        usable = eigenvalues.min(axis=1) > 0
        roots = np.sqrt(np.where(usable[:, None], eigenvalues, 1.0))
        matrices = (eigenvectors * roots[:, None, :]) @ np.swapaxes(eigenvectors, 1, 2)
    else:  # K = Q U with U the Cholesky factor of A (a positive diagonal) and Q the rotation
        # θ does not hold: the identity for the triangular form, the mounting for a fit from motion
        signs = np.sign(np.diagonal(uppers, axis1=1, axis2=2))
        usable = np.all(signs != 0, axis=1)
        fitted = np.zeros((3, 3))
        fitted[UPPER] = uncertainty.parameters[3:]
        rotation = k @ np.linalg.inv(fitted)
        matrices = rotation @ (uppers * np.where(usable[:, None], signs, 1.0)[:, :, None])
    if not usable.any():
        return unknown
    offsets = raw[None, :, :] - draws_theta[usable, None, :3]
    calibrated = np.einsum("dij,dnj->dni", matrices[usable], offsets)
    error = _headings_deg(calibrated) - reference[None, :]
    per_draw = np.sqrt(np.mean(np.square(wrap180(error)), axis=1))
    return HeadingError(
        deg=float(np.quantile(per_draw, 0.6827)),
        deg_95=float(np.quantile(per_draw, 0.9545)),
        rms_deg=float(np.sqrt(np.mean(per_draw**2))),
    )
