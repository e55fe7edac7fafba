"""Fused orientation against the simulator's known attitude (rumbo.sim: gyroscope, accelerometer and
magnetometer of one motion), with tolerances derived from the noise and the filters' time constants."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo._optional import MissingExtraError
from rumbo.assess.orientation_errors import orientation_errors
from rumbo.errors import InputError
from rumbo.orientation.fused import fuse
from rumbo.orientation.fused.filters import FUSION_GAIN
from rumbo.sim import Accelerometer, Gyroscope, Magnetometer, simulate_recording

vqf = pytest.importorskip("vqf")
pytest.importorskip("imufusion")

RATE_HZ = 100.0
DT = 1.0 / RATE_HZ
#: VQF's default time constants (VQFParams: tauAcc 3 s, tauMag 9 s); Fusion's is 1 / gain.
TAU = {"vqf": 9.0, "vqf-causal": 9.0, "fusion": 1.0 / FUSION_GAIN}
#: The estimates before the filters have settled: Fusion's 3 s start-up, then five time constants;
#: VQF's causal filter five of its tauMag; the offline VQF runs backwards too and has no start-up.
SETTLED_S = {"vqf": 0.0, "vqf-causal": 5 * 9.0, "fusion": 3.0 + 5 * TAU["fusion"]}
MAG_NOISE_UT = 0.2
ACC_NOISE_G = 0.005
GYRO_NOISE = 0.002  # rad/s per sample
GYRO_BIAS = np.radians([0.1, -0.08, 0.1])  # rad/s


def recording(noisy: bool, n: int = 24000, seed: int = 3):
    """A hand tumble (about 90°/s, every attitude) at Montevideo's field (inclination −39.9°, declination −9.83°)."""
    gyroscope = Gyroscope(bias=GYRO_BIAS, noise=GYRO_NOISE) if noisy else Gyroscope()
    return simulate_recording(
        Magnetometer(noise=MAG_NOISE_UT if noisy else 0.0),
        n=n,
        attitude="tumble",
        rate_hz=RATE_HZ,
        accelerometer=Accelerometer(noise=ACC_NOISE_G if noisy else 0.0),
        gyroscope=gyroscope,
        seed=seed,
    )


def rates_ending_at_each_sample(run) -> np.ndarray:
    # the simulator's rate k turns attitude k into k+1; a gyroscope sample at t_k is the rate over the step
    # that ends there (how VQF and Fusion integrate it): the simulator's rate k-1
    return np.vstack([run.gyroscope[:1], run.gyroscope[:-1]])


def declination(run) -> float:
    return float(np.degrees(np.arctan2(run.field_ned[1], run.field_ned[0])))


def estimate(run, name):
    method, causal = ("vqf", True) if name == "vqf-causal" else (name, False)
    return fuse(
        rates_ending_at_each_sample(run),
        run.accelerometer,
        run.magnetometer,
        time=run.time,
        method=method,
        causal=causal,
        declination_deg=declination(run),
    )


def bias_estimate(orientation) -> np.ndarray:
    return np.radians(np.column_stack([orientation.signals[f"gyroscope_bias_{axis}_dps"] for axis in "xyz"]))


FILTERS = ("vqf", "vqf-causal", "fusion")


@pytest.fixture(scope="module")
def clean():
    run = recording(noisy=False)
    return run, {name: estimate(run, name) for name in FILTERS}


@pytest.fixture(scope="module")
def noisy():
    run = recording(noisy=True)
    return run, {name: estimate(run, name) for name in FILTERS}


@pytest.mark.parametrize("name", FILTERS)
def test_the_frames_are_converted_exactly_once(clean, name):
    # noise-free: the fused attitude is the true one (scipy's Rotation, the oracle), up to what the filter's own
    # workings leave. Any frame or sign mistake costs tens of degrees. What they leave, derived:
    # - a bias estimate b̂ where the truth is 0 turns the heading at most |b̂|·tau before the field corrects it;
    # - Fusion integrates q += ½ q ⊗ ω Δt (first order): each step's angle is short by (|ω|Δt)³/12, which the
    #   correction (time constant tau) holds at (|ω|Δt)³/12 / Δt · tau; it computes in float32 (2⁻²⁴ a step).
    run, estimates = clean
    fused = estimates[name]
    settled = run.time >= SETTLED_S[name]
    angle = np.degrees((Rotation.from_quat(fused.true_quaternion[:, [1, 2, 3, 0]]).inv() * run.attitude).magnitude())
    rate = np.linalg.norm(run.gyroscope, axis=1).max()
    tolerance = np.abs(bias_estimate(fused)).max() * TAU[name]
    if name == "fusion":
        tolerance += (rate * DT) ** 3 / 12 / DT * TAU[name] + 2.0**-24 * TAU[name] / DT
    assert np.degrees(tolerance) < 1.0  # far below a frame mistake (tens of degrees) or the declination (9.8°)
    assert angle[settled].max() < np.degrees(tolerance) + 1e-6


def test_vqf_in_rumbos_frames_is_vqf_in_its_own(clean):
    # the same VQF run on the simulator's samples turned into its own frames (z-up FLU body, ENU world, m/s²)
    # exactly, its heading taken with scipy: the conversion adds nothing but rounding (VQF's coefficients come from
    # the sampling time, so both runs get the same one: times from arange(n) / rate have a median step 2e-13 off)
    run, _ = clean
    ours = fuse(rates_ending_at_each_sample(run), run.accelerometer, run.magnetometer, rate_hz=RATE_HZ)
    to_flu = np.array([1.0, -1.0, -1.0])  # a 180° turn about x, exactly
    gyr, acc, mag = (
        np.ascontiguousarray(values * to_flu)
        for values in (rates_ending_at_each_sample(run), run.accelerometer * 9.80665, run.magnetometer)
    )
    quat = vqf.offlineVQF(gyr, acc, mag, DT, None)["quat9D"]
    forward = Rotation.from_quat(quat[:, [1, 2, 3, 0]]).apply([1.0, 0.0, 0.0])  # FLU x = FRD x
    heading = np.degrees(np.arctan2(forward[:, 0], forward[:, 1]))
    level = np.abs(forward[:, 2]) < np.sin(np.radians(85.0))
    difference = (ours.heading_deg[level] - heading[level] + 180.0) % 360.0 - 180.0
    assert np.abs(difference).max() < 1e-9


@pytest.mark.parametrize("name", FILTERS)
def test_noisy_heading_follows_the_truth_within_what_the_noise_allows(noisy, name):
    # Heading error sources, each derived (H = horizontal field 17.7 µT, I = inclination 39.9°):
    # - the magnetometer: σ_m / H rad a sample, low-passed with time constant tau: × √(Δt / 2 tau);
    # - the accelerometer's tilt noise σ_a (rad) moves the heading by tan(I) times it, low-passed (tauAcc 3 s);
    # - the gyroscope's white noise integrates to σ_g √(Δt · tau / 2) through the complementary filter;
    # - the bias left unestimated, |b̂ − b|, turns the heading by at most that times tau (Fusion's Bias only learns
    #   at rest, so for Fusion it is the whole bias).
    run, estimates = noisy
    fused = estimates[name]
    tau = TAU[name]
    horizontal = np.hypot(run.field_ned[0], run.field_ned[1])
    inclination = np.arctan2(-run.field_ned[2], horizontal)
    tau_acc = 3.0 if name.startswith("vqf") else tau
    noise = np.sqrt(
        (MAG_NOISE_UT / horizontal) ** 2 * DT / (2 * tau)
        + (np.tan(abs(inclination)) * ACC_NOISE_G) ** 2 * DT / (2 * tau_acc)
        + GYRO_NOISE**2 * DT * tau / 2
    )
    settled = run.time >= SETTLED_S[name]
    left = np.linalg.norm(bias_estimate(fused)[settled] - GYRO_BIAS, axis=1).max() * tau
    errors = orientation_errors(fused.true_quaternion[settled], run.attitude.as_quat()[settled][:, [3, 0, 1, 2]])
    assert abs(errors.heading_offset_deg) < np.degrees(left + 4 * noise)  # no turn of the whole frame
    assert errors.heading_rms_deg < np.degrees(left + 3 * noise)
    assert errors.inclination_rms_deg < np.degrees(left + 3 * noise)


def test_vqf_learns_the_gyroscopes_bias_in_motion(noisy):
    run, estimates = noisy
    last = run.time > run.time[-1] * 2 / 3
    for name in ("vqf", "vqf-causal"):
        learned = bias_estimate(estimates[name])[last].mean(axis=0)
        assert np.linalg.norm(learned - GYRO_BIAS) < 0.5 * np.linalg.norm(GYRO_BIAS)  # °/s columns, in the right axes


def test_the_signals_are_columns():
    run = recording(noisy=False, n=600)
    fused = estimate(run, "vqf")
    columns = list(fused.columns())
    assert columns[:4] == ["heading_deg", "pitch_deg", "roll_deg", "quaternion_w"]
    assert columns[-5:] == [
        "magnetic_disturbance",
        "rest_detected",
        "gyroscope_bias_x_dps",
        "gyroscope_bias_y_dps",
        "gyroscope_bias_z_dps",
    ]
    assert "rest_detected" not in estimate(run, "fusion").columns()


def test_missing_samples_and_gaps_restart_the_filter():
    run = recording(noisy=False, n=3000)
    magnetometer = run.magnetometer.copy()
    magnetometer[1000] = np.nan
    time = run.time.copy()
    time[2000:] += 1.0  # a second without samples
    gyroscope = rates_ending_at_each_sample(run)
    for method in ("vqf", "fusion"):
        fused = fuse(gyroscope, run.accelerometer, magnetometer, time=time, method=method)
        assert np.isnan(fused.heading_deg[1000]) and np.isnan(fused.signals["magnetic_disturbance"][1000])
        assert np.isfinite(fused.quaternion[np.r_[:1000, 1001:3000]]).all()
    with pytest.raises(InputError, match="never increase"):
        fuse(gyroscope, run.accelerometer, run.magnetometer, time=run.time[::-1], method="vqf")
    repeated = run.time.copy()
    repeated[1500] = repeated[1499]  # a repeated stamp: the filter starts again there
    fused = fuse(gyroscope, run.accelerometer, run.magnetometer, time=repeated, method="vqf")
    assert np.isfinite(fused.quaternion).all()
    with pytest.raises(InputError, match="needs the samples. times"):
        fuse(gyroscope, run.accelerometer, run.magnetometer, method="vqf")


def test_inputs_are_not_changed_and_other_units_are_scaled():
    run = recording(noisy=False, n=2000)
    gyroscope = rates_ending_at_each_sample(run)
    accelerometer = run.accelerometer * 9.80665
    copies = [values.copy() for values in (gyroscope, accelerometer, run.magnetometer)]
    in_ms2 = fuse(gyroscope, accelerometer, run.magnetometer * 1000.0, time=run.time, gravity=9.80665)
    in_g = fuse(gyroscope, run.accelerometer, run.magnetometer, time=run.time)
    for before, after in zip(copies, (gyroscope, accelerometer, run.magnetometer)):
        assert np.array_equal(before, after)
    assert np.nanmax(np.abs((in_ms2.heading_deg - in_g.heading_deg + 180) % 360 - 180)) < 1e-6  # scale-free field
    # VQF judges a disturbance by the field's size and dip relative to the ones it learned: the scale does not matter
    assert np.array_equal(in_ms2.signals["magnetic_disturbance"], in_g.signals["magnetic_disturbance"])


@pytest.mark.parametrize(("module", "method"), [("vqf", "vqf"), ("imufusion", "fusion")])
def test_a_missing_filter_is_named(monkeypatch, module, method):
    monkeypatch.setitem(sys.modules, module, None)  # import fails as if not installed
    run = recording(noisy=False, n=100)
    with pytest.raises(MissingExtraError, match=rf"needs the {module} package.*rumbo\[fusion\]"):
        fuse(run.gyroscope, run.accelerometer, run.magnetometer, time=run.time, method=method)


@pytest.mark.parametrize("method", ["vqf", "fusion"])
def test_each_sample_is_integrated_over_its_own_step(method):
    # a level board turning at 30°/s about down, sampled with steps of 10 and 15 ms at random: the angle turned
    # over each step is 30°/s times that step, whatever the filter's fixed rate (VQF runs at the median step)
    steps = np.random.default_rng(5).choice([0.010, 0.015], 3000)
    time = np.concatenate([[0.0], np.cumsum(steps[1:])])
    rate = np.radians(30.0)
    turn = Rotation.from_euler("z", rate * time[:, None])
    field = turn.inv().apply([np.cos(0.7), 0.0, np.sin(0.7)])
    gyroscope = np.tile([0.0, 0.0, rate], (len(time), 1))
    fused = fuse(gyroscope, np.tile([0.0, 0.0, -1.0], (len(time), 1)), field, time=time, method=method)
    error = (fused.heading_deg - np.degrees(rate * time) + 180.0) % 360.0 - 180.0
    settled = time > SETTLED_S["fusion"]
    # exact up to Fusion's float32 (2⁻²⁴ a step through its 2 s time constant: 2⁻²⁴ · 200 rad = 7e-4°)
    assert np.abs(error[settled]).max() < 1e-3
