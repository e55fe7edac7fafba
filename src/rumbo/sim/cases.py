"""Calibration cases with known truth: the distortions, coverages and noise levels that an
estimator and its reported uncertainty are judged on (the accuracy matrix of
``benchmarks/accuracy.py`` and the coverage test of the uncertainty).

Noise "p % of the field" is a per-axis standard deviation of p % of the field's magnitude
in raw units (the simulated HMC5883's 2 counts are 0.94 %).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .simulator import MONTEVIDEO_2012_FIELD_NED_UT, SEED_MAGNETOMETER, Magnetometer, simulate_recording

__all__ = ["Case", "DISTORTIONS", "COVERAGES", "make_case", "symmetric_root", "FIELD_STRENGTH", "INCLINATION_DEG"]

_FIELD = np.asarray(MONTEVIDEO_2012_FIELD_NED_UT)
#: |field| of the cases, µT (Montevideo 2012), and its inclination, degrees.
FIELD_STRENGTH = float(np.linalg.norm(_FIELD))
INCLINATION_DEG = float(np.degrees(np.arcsin(_FIELD[2] / FIELD_STRENGTH)))

#: Five distortions: the simulated HMC5883 of the demo (without its quantisation and
#: clipping, so the noise is exactly the stated one) and four others with soft iron up to
#: ±15 %, off-diagonal terms up to 0.1 and offsets up to 3.6 fields.
DISTORTIONS = {
    "hmc5883": dataclasses.replace(SEED_MAGNETOMETER, quantise=False, saturation=None, noise=0.0),
    "uT-skewed": Magnetometer(
        hard_iron=(40.0, -25.0, 60.0), scale=(1.12, 0.90, 1.05), nonorthogonality_deg=(1.5, -2.0, 1.0),
        misalignment_deg=(2.0, -1.0, 3.0), soft_iron=((1.0, 0.08, -0.05), (0.08, 0.95, 0.10), (-0.05, 0.10, 1.08)),
    ),
    "counts-far": Magnetometer(
        hard_iron=(-3500.0, 1200.0, -800.0), scale=(0.87, 1.13, 1.0), nonorthogonality_deg=(-1.0, 0.5, 2.0),
        soft_iron=((1.0, -0.10, 0.03), (-0.10, 1.10, 0.0), (0.03, 0.0, 0.90)), gain=100.0,
    ),
    "diag-only": Magnetometer(hard_iron=(5.0, 10.0, -50.0), scale=(1.15, 1.0, 0.85)),
    "mild-far": Magnetometer(
        hard_iron=(300.0, -150.0, 450.0), scale=(0.98, 1.02, 0.93), misalignment_deg=(-3.0, 2.0, 0.5),
        soft_iron=((1.0, 0.05, 0.0), (0.05, 1.0, -0.05), (0.0, -0.05, 1.0)), gain=6.8,
    ),
}  # fmt: skip

#: Coverages: the options of :func:`rumbo.sim.simulate_recording` for each.
COVERAGES = {
    "whole sphere": dict(attitude="sphere"),
    "vehicle ±30°": dict(attitude="vehicle", max_tilt_deg=30.0),
    "rover ±10°": dict(attitude="vehicle", max_tilt_deg=10.0),
    "missing cap 60°": dict(attitude="cap", cap_deg=60.0),
}


@dataclasses.dataclass(frozen=True, eq=False)
class Case:
    """One simulated log and its truth.

    Attributes
    ----------
    samples : ndarray, shape (N, 3)
        Noisy raw samples.
    clean : ndarray, shape (M, 3)
        Noise-free raw samples of the log's own envelope (at most 4000 of them).
    directions : ndarray, shape (M, 3)
        The true body-frame unit field of ``clean``.
    offset : ndarray, shape (3,)
        The true hard-iron offset.
    shape : ndarray, shape (3, 3)
        The true ellipsoid ``A = KᵀK`` (raw → unit field).
    radius : float
        ``det(A)^(-1/6)``, raw units: the size errors are relative to.
    noise : float
        Per-axis noise standard deviation, raw units.
    """

    samples: np.ndarray
    clean: np.ndarray
    directions: np.ndarray
    offset: np.ndarray
    shape: np.ndarray
    radius: float
    noise: float


def make_case(distortion: str, coverage: str, noise_percent: float, n: int, seed: int) -> Case:
    """The case of :data:`DISTORTIONS` ``distortion`` seen through ``coverage`` at a noise of
    ``noise_percent`` of the field, ``n`` samples, reproducibly from ``seed``.

    Examples
    --------
    >>> case = make_case("hmc5883", "vehicle ±30°", 1.0, 500, seed=0)
    >>> case.samples.shape, np.round(case.offset)
    ((500, 3), array([  33., -120.,    5.]))
    """
    base = DISTORTIONS[distortion]
    sigma = noise_percent / 100.0 * base.gain * FIELD_STRENGTH
    recording = simulate_recording(
        dataclasses.replace(base, noise=sigma), n=n, seed=seed, field_ned=_FIELD, **COVERAGES[coverage]
    )
    body = recording.attitude.inv().apply(_FIELD) / FIELD_STRENGTH
    matrix = recording.truth.soft_iron_matrix
    offset = np.asarray(recording.truth.hard_iron_offset, dtype=float)
    clean = body @ np.linalg.inv(matrix).T + offset
    pick = np.linspace(0, n - 1, min(n, 4000)).astype(int)
    shape = matrix.T @ matrix
    return Case(
        samples=recording.magnetometer,
        clean=clean[pick],
        directions=body[pick],
        offset=offset,
        shape=shape,
        radius=float(np.linalg.det(shape) ** (-1.0 / 6.0)),
        noise=float(sigma),
    )


def symmetric_root(shape: np.ndarray) -> np.ndarray:
    """The symmetric positive root ``A^{1/2}``."""
    eigenvalues, vectors = np.linalg.eigh(shape)
    return (vectors * np.sqrt(eigenvalues)) @ vectors.T
