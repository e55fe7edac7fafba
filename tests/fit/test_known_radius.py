"""The radius fixed from the World Magnetic Model (rumbo.fit.known_radius, --fix-radius)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import InputError, RumboError
from rumbo.fit import EllipsoidCalibrator, SphereCalibrator
from rumbo.fit.known_radius import geometric_mean_radius
from rumbo.fit.select import choose_method
from rumbo.fit.uncertainty import fit_uncertainty, parameter_covariance
from rumbo.io import format_delimited
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, Magnetometer, simulate_recording

FIELD_UT = float(np.linalg.norm(MONTEVIDEO_2012_FIELD_NED_UT))
NOISE_UT = 0.3
# Gains whose product is exactly 1, so the raw ellipsoid's geometric-mean radius is the
# field's magnitude: the constraint is exact and only the noise limits the fit.
GAINS = [1.04, 0.97, 1.0 / (1.04 * 0.97)]
SENSOR = Magnetometer(hard_iron=[12.0, -30.0, 8.0], scale=GAINS, noise=NOISE_UT)


def _recording(attitude: str, seed: int = 0, n: int = 2000):
    return simulate_recording(SENSOR, n=n, attitude=attitude, max_tilt_deg=30.0, seed=seed)


def _offset_error_and_std(calibrator, recording) -> tuple[float, float]:
    fit = calibrator.fit(recording.magnetometer)
    error = float(np.linalg.norm(fit.calibration_.hard_iron_offset - recording.truth.hard_iron_offset))
    model = "sphere" if isinstance(fit, SphereCalibrator) else "ellipsoid"
    fixed = fit.known_radius is not None
    std = fit_uncertainty(fit, recording.magnetometer, model=model, fixed_radius=fixed).offset_std
    return error, float(np.linalg.norm(std))


def test_radius_is_held_exactly():
    rec = _recording("vehicle")
    fit = EllipsoidCalibrator(known_radius=FIELD_UT, raw_units="uT").fit(rec.magnetometer)
    assert geometric_mean_radius(fit.shape_matrix_) == pytest.approx(FIELD_UT, rel=1e-9)
    sphere = SphereCalibrator(known_radius=FIELD_UT, raw_units="uT").fit(rec.magnetometer)
    assert sphere.radius_ == pytest.approx(FIELD_UT, rel=1e-9)
    assert "known-radius" in fit.calibration_.method and "known-radius" in sphere.calibration_.method


def test_vehicle_sweep_offset_recovered_far_better_than_the_free_ellipsoid():
    """±30° tilts, every heading: a free ellipsoid confounds offset and scale."""
    rec = _recording("vehicle")
    fixed_error, fixed_std = _offset_error_and_std(EllipsoidCalibrator(known_radius=FIELD_UT, raw_units="uT"), rec)
    free_error, free_std = _offset_error_and_std(EllipsoidCalibrator(raw_units="uT"), rec)
    # Each within 4 of its own predicted standard deviations (the norm of a 3-vector of such
    # errors exceeds 4·|σ| with probability < 1e-3): the bias-free fits are honest about it.
    assert fixed_error < 4.0 * fixed_std and free_error < 4.0 * free_std
    # Holding the radius determines the offset several times better.
    assert fixed_std < free_std / 3.0
    # Li & Griffiths' fit is biased by the noise on this band: many of its σ away.
    biased, _ = _offset_error_and_std(EllipsoidCalibrator(raw_units="uT", estimator="li-griffiths"), rec)
    assert biased > 10.0 * max(fixed_error, fixed_std)
    sphere_error, sphere_std = _offset_error_and_std(SphereCalibrator(known_radius=FIELD_UT, raw_units="uT"), rec)
    # The sphere ignores the 4 % gain differences: a bias of about 4 % of the tilt-band's
    # vertical leverage, so it is only checked to be far better than the free ellipsoid.
    assert sphere_error < free_error / 2


def test_whole_sphere_matches_the_free_fit():
    rec = _recording("sphere")
    fixed = EllipsoidCalibrator(known_radius=FIELD_UT, raw_units="uT").fit(rec.magnetometer).calibration_
    free_error, free_std = _offset_error_and_std(EllipsoidCalibrator(raw_units="uT"), rec)
    free = EllipsoidCalibrator(raw_units="uT").fit(rec.magnetometer).calibration_
    # Both estimate the same offset from the same samples: they differ by much less than
    # the free fit's own noise-derived uncertainty.
    assert np.linalg.norm(fixed.hard_iron_offset - free.hard_iron_offset) < free_std
    np.testing.assert_allclose(
        fixed.soft_iron_matrix, free.soft_iron_matrix, atol=5 * NOISE_UT / np.sqrt(2000) / FIELD_UT
    )
    assert free_error < 4.0 * free_std


def test_fixed_radius_covariance_has_offset_only_for_the_sphere():
    rec = _recording("vehicle")
    fit = SphereCalibrator(known_radius=FIELD_UT, raw_units="uT").fit(rec.magnetometer)
    spread = parameter_covariance(rec.magnetometer, fit.calibration_, model="sphere", fixed_radius=True)
    free = parameter_covariance(rec.magnetometer, fit.calibration_, model="sphere")
    assert np.all(spread.offset_std < free.offset_std)  # knowing the radius can only help
    # The radius' direction carries no variance.
    gradient = np.zeros(9)
    gradient[[3, 6, 8]] = 1.0 / spread.parameters[[3, 6, 8]]
    assert abs(gradient @ spread.covariance @ gradient) < 1e-12 * np.abs(spread.covariance).max()


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), "x"])
def test_bad_known_radius(value):
    with pytest.raises(InputError, match="known_radius"):
        EllipsoidCalibrator(known_radius=value).fit(_recording("sphere", n=200).magnetometer)


def test_auto_picks_a_fixed_radius_on_the_vehicle_and_not_with_a_wrong_magnitude():
    vehicle = _recording("vehicle", seed=1)
    choice = choose_method(vehicle.magnetometer, known_radius=FIELD_UT)
    assert choice.known_radius == FIELD_UT and "radius" in choice.label and "known field magnitude" in choice.reason
    # On a whole sphere a magnitude 10 % off (1000 times the relative noise/√N) predicts
    # held-out samples far worse than the free models: no fixed model is chosen.
    sweep = _recording("sphere", seed=1)
    assert choose_method(sweep.magnetometer, known_radius=1.1 * FIELD_UT).known_radius is None


@pytest.fixture(scope="module")
def vehicle_log(tmp_path_factory):
    rec = _recording("vehicle", seed=2)
    path = tmp_path_factory.mktemp("known") / "vehicle.csv"
    columns = {"mx": rec.magnetometer[:, 0], "my": rec.magnetometer[:, 1], "mz": rec.magnetometer[:, 2]}
    path.write_text(format_delimited(columns))
    return path, rec


WMM_MONTEVIDEO = ["--location", "-34.9,-56.16", "--date", "2012-07-01"]


def test_cli_fix_radius_from_the_wmm(vehicle_log, capsys):
    path, rec = vehicle_log
    assert main(["fit", str(path), "--units", "uT", "--fix-radius", *WMM_MONTEVIDEO, "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert "known-radius" in document["method"]
    error = np.linalg.norm(np.array(document["hard_iron_offset"]) - rec.truth.hard_iron_offset)
    # The WMM2010 magnitude here is 23.06 µT as the simulator's field: the constraint is
    # exact; 0.5 µT is ~10× the fit's noise-derived std (see the library tests).
    assert error < 0.5


def test_cli_fix_radius_value_with_unit(vehicle_log, capsys):
    path, _ = vehicle_log
    assert main(["fit", str(path), "--units", "uT", "--fix-radius", f"{FIELD_UT / 100}gauss", "--json"]) == 0
    assert "known-radius-23.06" in json.loads(capsys.readouterr().out)["method"]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--fix-radius", *WMM_MONTEVIDEO], "needs the log in a field unit"),  # counts
        (["--units", "uT", "--fix-radius"], "needs the field's magnitude"),
        (["--units", "uT", "--fix-radius", "big"], "--fix-radius must be a positive number"),
        (["--units", "uT", "--fix-radius", "--method", "auto", "--field", "17,-3,-15"], "drop --fix-radius"),
    ],
)
def test_cli_fix_radius_refusals(vehicle_log, capsys, extra, message):
    path, _ = vehicle_log
    assert main(["fit", str(path), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rumbo: error: ") and message in err and err.count("\n") == 1


def test_cli_auto_and_advice_weigh_the_fixed_radius(vehicle_log, capsys):
    path, _ = vehicle_log
    assert main(["fit", str(path), "--units", "uT", "--method", "auto", *WMM_MONTEVIDEO]) == 0
    out = capsys.readouterr().out
    assert "method auto       chose " in out and "with the radius fixed" in out
    assert main(["fit", str(path), "--units", "uT", "--method", "ellipsoid", *WMM_MONTEVIDEO, "--json"]) == 0
    safer = json.loads(capsys.readouterr().out)["quality"]["safer_method"]
    assert safer["known_radius"] == pytest.approx(FIELD_UT, abs=0.01)  # WMM2010 there: 23.06 µT
    assert main(["fit", str(path), "--units", "uT", "--method", "ellipsoid", *WMM_MONTEVIDEO]) == 0
    advice = capsys.readouterr().out
    assert "with the radius fixed fit is safer than the ellipsoid fit (refit with --method" in advice
    assert "--fix-radius)" in advice


#: Damaged logs ``make fuzz`` found, read as µT with the radius fixed at 23 µT: ten counts a few
#: hundred long (a Jacobian column of zeros: numpy's solve raised LinAlgError), a ULog's
#: gauss and a DataFlash log's milligauss in µT, one count huge (damping the normal equations past
#: the floating-point range: lstsq's SVD did not converge). Both were internal errors.
UNREACHABLE_RADIUS = {
    "ten-counts": [[32, 113, 93], [364, 176, -289], [363, 57, -343], [45, -69, 55], [-347, 123, 231],
                   [-369, -139, 225], [-371, 276, -147], [270, 388, -151], [315, -388, 284], [47, 223, 13]],
    "ulog-gauss": [
        [-29.638272523880005, 1.289451401680708, -8.832419663667679],
        [-2.02979389578104, -44.28912699222565, 17.146073281764984],
        [27.55497097969055, 12.646766006946564, 35.7509046792984],
        [-8.911891281604767, -16.305746138095856, -28.46008837223053],
        [11.093756556510925, 7.068389654159546, 16.88654273748398],
        [40.87569713592529, 3.974118083715439, -62.61288523674011],
        [9.157546609640121, -25.91126263141632, 21.44368886947632],
        [-51.49123668670654, -80.0154983997345, 20.631147921085358],
        [6.429757922887802, -85.42326092720032, 11.008825153112411],
        [7.542873919010162, 60.65436005592346, 9.035385400056839],
        [-12.642845511436462, -33.576393127441406, 8.048731833696365],
    ],
    "dataflash-milligauss": [[11.9, 15.3, 15.7], [-8.1, 15.0, -26.7], [17.0, 24.8, 15.2], [-34.1, -37.8, 19.6],
                             [-1462.1, -15.4, 5.3], [-36.4, -3.5, -28.4], [23.8, 2.9, 9.0],
                             [-15.2, -24.7, -29.7], [20.1, -13.9, 0.7], [23.3, 9.6, 17.9]],
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(UNREACHABLE_RADIUS))
def test_a_radius_the_samples_cannot_reach_is_a_clear_error_not_a_singular_matrix(name):
    # The step is damped to a finite one and the search ends where damping would overflow;
    # the result either passes rumbo's checks or is refused with a RumboError.
    samples = np.array(UNREACHABLE_RADIUS[name], dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        try:
            fit = EllipsoidCalibrator(known_radius=23.0, raw_units="uT").fit(samples)
        except RumboError:
            return
    assert np.isfinite(fit.calibration_.soft_iron_matrix).all()
