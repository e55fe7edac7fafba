"""The reported uncertainty covers the true error (issue 13): over 216 simulated cases spanning
coverage × noise × N, the truth lies within the reported 1σ in 60–76 % of cases and within 2σ
in 90–98 %, for the offset (per component), the soft-iron matrix and the heading error; where
the estimate cannot be trusted, none is given.

The truth is the simulator's. The heading error is what the uncertainty describes: the RMS,
over 36 headings of a level board at the site's inclination, of the heading difference
between the fitted calibration and the true one in their symmetric forms (the rotation an
ellipsoid cannot see is the alignment's business, not the fit's). Its reported bounds are the
68.3 % and 95.4 % quantiles (a positive, non-Gaussian number has no σ of its own).
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

from rumbo.assess.uncertainty import expected_heading_error
from rumbo.errors import RumboError
from rumbo.fit import EllipsoidCalibrator
from rumbo.fit.uncertainty import fit_uncertainty
from rumbo.sim.cases import COVERAGES, DISTORTIONS, INCLINATION_DEG, make_case, symmetric_root

NOISES = (0.3, 1.0, 3.0)
SIZES = (300, 3000, 30000)
SEEDS = 6  # 4 coverages × 3 noises × 3 sizes × 6 seeds = 216 cases
DRAWS = 400


def _headings(offset, shape, raw_offset, raw_shape):
    """Heading (deg) at 36 level headings of the calibration (offset, shape) for the raw
    samples the true calibration (raw_offset, raw_shape) maps to the unit field."""
    inclination, psi = np.radians(INCLINATION_DEG), np.radians(np.arange(0.0, 360.0, 10.0))
    field = np.column_stack(
        [np.cos(inclination) * np.cos(psi), -np.cos(inclination) * np.sin(psi), np.full_like(psi, np.sin(inclination))]
    )
    raw = field @ np.linalg.inv(symmetric_root(raw_shape)).T + raw_offset
    calibrated = (raw - offset) @ symmetric_root(shape).T
    return np.degrees(np.arctan2(-calibrated[:, 1], calibrated[:, 0])), np.degrees(psi)


@functools.cache
def cases():
    """Per case: (trusted, |z| of each offset component, |z| of K's six entries, true heading
    error, its reported 68 % and 95 % bounds)."""
    out = []
    names = list(DISTORTIONS)
    for k, (coverage, noise, n, _) in enumerate(itertools.product(COVERAGES, NOISES, SIZES, range(SEEDS))):
        case = make_case(names[k % len(names)], coverage, noise, n, seed=1000 + k)
        try:
            fit = EllipsoidCalibrator().fit(case.samples)
        except RumboError:  # refused (no ellipsoid at the root): nothing is reported for it
            out.append(None)
            continue
        spread = fit_uncertainty(fit, case.samples, model="ellipsoid")
        if not spread.trusted:
            out.append((False,))
            continue
        z_offset = np.abs(fit.centre_ - case.offset) / spread.offset_std
        # K in its symmetric form, its spread from draws of the reported covariance
        root = np.linalg.cholesky((spread.covariance + spread.covariance.T) / 2 + 1e-300 * np.eye(9))
        draws = spread.parameters + np.random.default_rng(k).standard_normal((DRAWS, 9)) @ root.T
        uppers = np.zeros((DRAWS, 3, 3))
        rows, columns = np.triu_indices(3)
        uppers[:, rows, columns] = draws[:, 3:]
        shapes = np.swapaxes(uppers, 1, 2) @ uppers
        k_draws = np.array([symmetric_root(a) for a in shapes if np.linalg.eigvalsh(a)[0] > 0])
        k_fit, k_true = symmetric_root(fit.shape_matrix_), symmetric_root(case.shape)
        upper = np.triu_indices(3)
        z_matrix = np.abs(k_fit - k_true)[upper] / k_draws.std(axis=0)[upper]
        fitted, psi = _headings(fit.centre_, fit.shape_matrix_, case.offset, case.shape)
        truth, _ = _headings(case.offset, case.shape, case.offset, case.shape)
        error = np.sqrt(np.mean(((fitted - truth + 180.0) % 360.0 - 180.0) ** 2))
        bound = expected_heading_error(fit.calibration_, spread, INCLINATION_DEG, draws=DRAWS, seed=k)
        out.append((True, z_offset, z_matrix, error, bound.deg, bound.deg_95))
    return out


def _trusted():
    return [case for case in cases() if case is not None and case[0]]


def test_enough_cases_are_trusted_and_the_rest_say_so():
    results = cases()
    assert len(results) == 216
    trusted = _trusted()
    # Partial coverage at little data and high noise cannot determine a full ellipsoid: those
    # are refused or flagged; most of the matrix is trusted.
    assert len(trusted) >= 150
    assert len(results) - len(trusted) >= 10  # the rule does flag some


@pytest.mark.parametrize("name, column", [("offset", 1), ("soft-iron matrix", 2)])
def test_one_and_two_sigma_cover_the_parameters(name, column):
    z = np.concatenate([case[column] for case in _trusted()])
    within_1, within_2 = np.mean(z <= 1.0), np.mean(z <= 2.0)
    assert 0.60 <= within_1 <= 0.76, f"{name}: {within_1:.0%} within 1σ"
    assert 0.90 <= within_2 <= 0.98, f"{name}: {within_2:.0%} within 2σ"


def test_the_heading_error_bounds_cover_the_true_heading_error():
    trusted = _trusted()
    error = np.array([case[3] for case in trusted])
    within_68 = np.mean(error <= np.array([case[4] for case in trusted]))
    within_95 = np.mean(error <= np.array([case[5] for case in trusted]))
    assert 0.60 <= within_68 <= 0.76, f"{within_68:.0%} within the 68 % bound"
    assert 0.90 <= within_95 <= 0.98, f"{within_95:.0%} within the 95 % bound"
