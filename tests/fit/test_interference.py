"""The joint fit of the motors' field (rumbo.fit.interference) against the simulator's truth,
with tolerances from the noise: a closed form for the standard error, a Monte Carlo for the
real spread of the estimate, and the refusal when the current cannot separate it from the offset."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rumbo.errors import DegenerateDataError, InputError, RumboError
from rumbo.fit.interference import InterferenceCalibrator
from rumbo.fit.interference_estimate import MAX_STD_PERCENT, require_identifiable
from rumbo.fit.known_orientations import OrientationCalibrator, attitudes_from_euler
from rumbo.io import SensorLog
from rumbo.pipeline import Settings, calibrate
from rumbo.sim import SEED_TABLE_POSES_DEG, Magnetometer, Motors, simulate_recording, tumbling

from support.fuzz_support import FAST, cases

PER_AMPERE = np.array([0.4, -0.2, 0.6])  # raw units per A: 35 % of a 23-unit field at 20 A
NOISE = 0.2
SENSORS = {
    "sphere": Magnetometer(hard_iron=(30.0, -12.0, 4.0), noise=NOISE),
    "diagonal": Magnetometer(hard_iron=(30.0, -12.0, 4.0), scale=(1.06, 0.95, 1.0), noise=NOISE),
    "full": Magnetometer(
        hard_iron=(30.0, -12.0, 4.0), scale=(1.06, 0.95, 1.0), nonorthogonality_deg=(2.0, -1.0, 1.5), noise=NOISE
    ),
}


def recording(shape="full", seed=0, n=3000, attitude="tumble", **motors):
    return simulate_recording(
        SENSORS[shape], n=n, attitude=attitude, motors=Motors(field_per_ampere=PER_AMPERE, **motors), seed=seed
    )


def predicted_std(rec) -> np.ndarray:
    """The closed form for a sphere of radius F with isotropic noise σ over uniformly spread
    directions and a source uncorrelated with them: each sample informs d along its radial
    direction u by (s - s̄), so var(d_j) = σ² / Σ (s - s̄)² u_j² ≈ 3 σ² / (N var(s))."""
    return NOISE * np.sqrt(3.0 / (len(rec.current) * rec.current.var())) * np.ones(3)


@pytest.mark.parametrize("shape", ["sphere", "diagonal", "full"])
def test_the_motors_field_is_recovered_within_its_noise(shape):
    rec = recording(shape)
    fit = InterferenceCalibrator(shape=shape).fit(rec.magnetometer, rec.current)
    estimate = fit.estimate_
    # The reported standard errors are the closed form's (within the 20 % a non-uniform
    # tumble and the coupling with the other parameters allow) ...
    np.testing.assert_allclose(estimate.std, predicted_std(rec), rtol=0.2)
    # ... and the estimate is within 4 of them of the truth; so is the offset.
    np.testing.assert_array_less(np.abs(fit.calibration_.interference - PER_AMPERE), 4 * estimate.std)
    np.testing.assert_array_less(
        np.abs(fit.calibration_.hard_iron_offset - rec.truth.hard_iron_offset), 4 * fit.offset_std_
    )
    # K is the truth's up to the scale of the unit sphere (F = |K⁻¹ F_body| = the field's raw radius).
    truth = rec.truth.soft_iron_matrix / np.cbrt(np.linalg.det(rec.truth.soft_iron_matrix))
    fitted = fit.calibration_.soft_iron_matrix / np.cbrt(np.linalg.det(fit.calibration_.soft_iron_matrix))
    if shape != "full":  # the symmetric root equals the truth's (diagonal) matrix; the skew's is rotated
        np.testing.assert_allclose(fitted, truth, atol=5e-3)
    assert fit.residual_std_ == pytest.approx(NOISE / 23.06, rel=0.1)


def test_monte_carlo_spread_matches_the_reported_standard_error():
    """40 noise draws of one flight: the estimates scatter as the fit says, about the truth."""
    attitude = tumbling(2000, seed=5)
    throttle = np.random.default_rng(5).uniform(0.0, 1.0, 2000) ** 0.5
    estimates, reported = [], []
    for seed in range(40):
        rec = simulate_recording(
            SENSORS["full"],
            attitude=attitude,
            throttle=throttle,
            motors=Motors(field_per_ampere=PER_AMPERE),
            seed=100 + seed,
        )
        fit = InterferenceCalibrator().fit(rec.magnetometer, rec.current)
        estimates.append(fit.calibration_.interference)
        reported.append(fit.estimate_.std)
    estimates, reported = np.array(estimates), np.array(reported).mean(axis=0)
    spread = estimates.std(axis=0, ddof=1)
    # The sample standard deviation of 40 draws is within ±34 % (3 of its relative
    # standard errors, 1/√(2·39)) of the true one; the mean within 3.5 standard errors of it.
    assert np.all((0.66 * reported < spread) & (spread < 1.34 * reported)), (spread, reported)
    np.testing.assert_array_less(np.abs(estimates.mean(axis=0) - PER_AMPERE), 3.5 * reported / np.sqrt(40))


def test_throttle_is_a_source_like_current():
    """Per full throttle: the field at throttle 1 (here 0.5 A idle + 39.5 A · throttle^1.5)."""
    rec = recording(exponent=1.0, idle_current=0.0, max_current=40.0)
    fit = InterferenceCalibrator(source="throttle").fit(rec.magnetometer, rec.throttle)
    assert fit.calibration_.interference_source == "throttle"
    np.testing.assert_array_less(np.abs(fit.calibration_.interference - 40.0 * PER_AMPERE), 4 * fit.estimate_.std)


def test_a_current_that_never_varies_is_refused_with_the_reason():
    rec = recording(n=2000)
    constant = np.full(2000, 12.0)
    estimate = InterferenceCalibrator().fit(rec.magnetometer - 12.0 * PER_AMPERE, constant).estimate_
    with pytest.raises(DegenerateDataError, match=r"never varies in this log \(12–12 A\).*cannot be told from"):
        require_identifiable(estimate)


def test_a_current_that_barely_varies_is_refused_with_its_uncertainty():
    rec = recording(n=1000)
    current = 20.0 + 0.01 * np.random.default_rng(3).standard_normal(1000)
    raw = rec.magnetometer - rec.current[:, None] * PER_AMPERE + current[:, None] * PER_AMPERE
    estimate = InterferenceCalibrator().fit(raw, current).estimate_
    assert estimate.std_percent > MAX_STD_PERCENT and estimate.offset_correlation > 0.999
    with pytest.raises(DegenerateDataError, match=r"varies too little .* known only to ±\d+% of the field"):
        require_identifiable(estimate)


def test_an_idle_and_a_hover_level_are_enough():
    """Two levels of current (on the ground, hovering): compassmot's own situation."""
    rec = recording()
    two_levels = np.where(np.arange(3000) < 1500, 0.5, 18.0)
    raw = rec.magnetometer - rec.current[:, None] * PER_AMPERE + two_levels[:, None] * PER_AMPERE
    fit = InterferenceCalibrator().fit(raw, two_levels)
    require_identifiable(fit.estimate_)
    np.testing.assert_array_less(np.abs(fit.calibration_.interference - PER_AMPERE), 4 * fit.estimate_.std)


def test_the_source_must_be_known_for_every_sample():
    rec = recording(n=500)
    current = rec.current.copy()
    current[7] = np.nan
    with pytest.raises(InputError, match=r"current is unknown \(NaN or infinite\) at 1 sample \(first at index 7\)"):
        InterferenceCalibrator().fit(rec.magnetometer, current)
    with pytest.raises(InputError, match="one value per sample"):
        InterferenceCalibrator().fit(rec.magnetometer, rec.current[:-1])
    with pytest.raises(InputError, match="source must be one of current, throttle"):
        InterferenceCalibrator(source="voltage").fit(rec.magnetometer, rec.current)


def test_known_orientations_take_the_motors_field_as_one_more_linear_unknown():
    """The seed's 18 poses, each held at a few currents: the linear fit finds d exactly
    without noise, and within its noise with it."""
    poses = np.repeat(np.array(SEED_TABLE_POSES_DEG), 12, axis=0)
    currents = np.tile(np.linspace(0.0, 30.0, 12), 18)
    field = [17.44, -3.02, -14.79]
    for noise in (0.0, NOISE):
        sensor = Magnetometer(hard_iron=(30.0, -12.0, 4.0), scale=(1.06, 0.95, 1.0), gain=2.0, noise=noise)
        rec = simulate_recording(sensor, attitude=attitudes_from_euler(poses), field_ned=field, seed=4)
        raw = rec.magnetometer + currents[:, None] * PER_AMPERE
        fit = OrientationCalibrator(field_ned=field, robust=False).fit(raw, poses, source=currents)
        calibration = fit.calibration_
        assert calibration.interference_source == "current" and calibration.method.endswith("+interference-current")
        if noise == 0.0:
            np.testing.assert_allclose(calibration.interference, PER_AMPERE, atol=1e-9)
            np.testing.assert_allclose(calibration.hard_iron_offset, (30.0, -12.0, 4.0), atol=1e-9)
        else:
            # σ / (gain-free) √(Σ (s - s̄)²) per axis, the linear fit's own closed form (d is raw-axis)
            bound = 4 * noise / np.sqrt(np.sum((currents - currents.mean()) ** 2))
            np.testing.assert_array_less(np.abs(calibration.interference - PER_AMPERE), bound)


@st.composite
def adversarial_logs(draw):
    """Samples of a sphere, a plane, a line or one point, at any scale, with a source that is
    constant, barely varying, huge, negative, integer or spiky."""
    n = draw(st.integers(5, 150))
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    kind = draw(st.sampled_from(["sphere", "plane", "line", "point", "noise"]))
    directions = rng.normal(size=(n, 3))
    if kind == "plane":
        directions[:, 2] = 0.0
    elif kind == "line":
        directions[:, 1:] = 0.0
    elif kind == "point":
        directions[:] = 1.0
    scale = 10.0 ** draw(st.integers(-6, 12))
    samples = scale * directions / np.maximum(np.linalg.norm(directions, axis=1, keepdims=True), 1e-300)
    if kind == "noise":
        samples = scale * rng.normal(size=(n, 3))
    source_kind = draw(st.sampled_from(["ramp", "constant", "tiny", "huge", "negative", "integer", "spike"]))
    source = {
        "ramp": np.linspace(0.0, 40.0, n),
        "constant": np.full(n, 7.0),
        "tiny": 20.0 + 1e-9 * rng.normal(size=n),
        "huge": 1e30 * rng.uniform(size=n),
        "negative": -rng.uniform(0.0, 40.0, n),
        "integer": rng.integers(0, 40, n),
        "spike": np.where(np.arange(n) == n // 2, 1e6, 1.0),
    }[source_kind]
    samples = samples + np.outer(source, draw(st.sampled_from([np.zeros(3), np.array([0.3, -0.1, 0.2]) * scale])))
    return samples, source


@settings(max_examples=cases(200), **FAST)
@given(adversarial_logs(), st.sampled_from(["ellipsoid", "diagonal", "sphere", "auto"]))
def test_the_pipeline_fits_or_refuses_with_one_error(log, method):
    """Every adversarial log gives a finite calibration or a RumboError (one line in the CLI),
    never another exception or a warning that would reach the terminal."""
    samples, source = log
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            result = calibrate(SensorLog(samples, current=source), Settings(method=method, compensate="current"))
        except RumboError:
            return
    calibration = result.calibration
    assert np.all(np.isfinite(calibration.interference)) and np.all(np.isfinite(calibration.soft_iron_matrix))
