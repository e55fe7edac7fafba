"""The trust report in the quality section (rumbo.assess.trust) and rumbo fit's new options."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rumbo.assess.reported_numbers import rows
from rumbo.assess.trust import assess_calibration, assess_fit, needs_advice
from rumbo.cli import main
from rumbo.errors import InputError
from rumbo.fit import EllipsoidCalibrator, SphereCalibrator
from rumbo.fit.models import make_calibrator
from rumbo.io import SensorLog, write_delimited
from rumbo.pipeline import Settings, calibrate
from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, recording_columns, simulate_recording
from rumbo.sim.faults import near_magnet


@pytest.fixture(scope="module")
def sweep():
    return simulate_recording(
        SEED_MAGNETOMETER, n=2000, attitude="tumble", accelerometer=Accelerometer(noise=0.004), seed=5
    )


@pytest.fixture(scope="module")
def disturbed(sweep):
    return near_magnet(sweep, SEED_MAGNETOMETER, where=slice(800, 1000), disturbance_ned=0.3 * sweep.field_ned)


def test_clean_sweep_is_good_and_measures_its_inclination(sweep):
    fit = EllipsoidCalibrator().fit(sweep.magnetometer)
    quality = assess_fit(fit, sweep.magnetometer, accelerometer=sweep.accelerometer, time=sweep.time)
    assert quality.verdict == "good" and quality.warnings == ()
    north, east, down = sweep.field_ned
    truth = np.degrees(np.arctan2(down, np.hypot(north, east)))
    # Accelerometer noise 0.004 g and the sensor's 3.4° misalignment scatter the dip by a few
    # degrees per sample; the median over 2000 samples is within a degree of the truth.
    assert quality.trust.inclination_deg == pytest.approx(truth, abs=1.0)
    assert quality.trust.inclination_source == "accelerometer"
    assert 0.0 < quality.trust.heading_error_deg < 0.5


def test_disturbed_sweep_reports_rejection_and_segment(disturbed):
    fit = EllipsoidCalibrator(robust="biweight").fit(disturbed.magnetometer)
    quality = assess_fit(fit, disturbed.magnetometer, time=disturbed.time, inclination_deg=-40.0)
    assert quality.trust.rejected_fraction == pytest.approx(0.1)
    (finding,) = quality.trust.findings
    assert finding.kind == "magnitude" and abs(finding.start - 800) <= 2
    assert quality.verdict == "marginal"
    assert any("30% stronger" in warning for warning in quality.warnings)
    document = quality.to_dict()
    assert document["rejected_fraction"] == pytest.approx(0.1)
    assert document["diagnostics"][0]["kind"] == "magnitude"
    assert document["uncertainty"]["inclination_source"] == "given"
    json.dumps(document)  # everything is plain JSON


def test_a_plain_fit_of_a_badly_disturbed_sweep_still_locates_the_segment(sweep):
    # A magnet 35 % of the field strong for a tenth of the sweep bends a plain fit so far that
    # its residual scatter (about 5 %) hides the segment; the disturbances are then looked for
    # against a robust fit of the same model, which finds the whole segment.
    bad = near_magnet(sweep, SEED_MAGNETOMETER, where=slice(1200, 1400), disturbance_ned=(8.0, 0.0, 0.0))
    for method in ("ellipsoid", "diagonal"):
        fit = make_calibrator(method).fit(bad.magnetometer)
        quality = assess_fit(fit, bad.magnetometer, accelerometer=bad.accelerometer, time=bad.time)
        assert quality.radial_spread_percent > 5.0  # graded poor: the plain fit absorbed the magnet
        (finding,) = [f for f in quality.trust.findings if f.kind == "magnitude"]
        assert abs(finding.start - 1200) <= 2 and abs(finding.stop - 1400) <= 2
        assert fit.calibration_.method.startswith(method)  # the fit reported is still the plain one


def test_poor_coverage_names_the_missing_directions():
    rec = simulate_recording(
        SEED_MAGNETOMETER, n=2000, attitude="vehicle", max_tilt_deg=45.0, accelerometer=Accelerometer(), seed=6
    )
    fit = EllipsoidCalibrator().fit(rec.magnetometer)
    quality = assess_fit(fit, rec.magnetometer, accelerometer=rec.accelerometer)
    # Montevideo's field points 40° up: a board within 45° of level never has it through its underside.
    assert quality.to_dict()["missing_directions"] == ["the field along the underside (+z)"]
    assert any("few samples with the field along the underside (+z)" in warning for warning in quality.warnings)
    sphere = assess_fit(SphereCalibrator().fit(rec.magnetometer), rec.magnetometer, accelerometer=rec.accelerometer)
    assert not any("few samples with" in warning for warning in sphere.warnings)


def test_bad_arguments(sweep):
    fit = EllipsoidCalibrator().fit(sweep.magnetometer)
    with pytest.raises(InputError, match="uncertainty must be one of jacobian, bootstrap"):
        assess_fit(fit, sweep.magnetometer, uncertainty="guess")
    with pytest.raises(InputError, match="accelerometer has 10 samples"):
        assess_fit(fit, sweep.magnetometer, accelerometer=np.ones((10, 3)))


@pytest.fixture
def logs(tmp_path, sweep, disturbed):
    paths = {}
    for name, rec in (("clean", sweep), ("disturbed", disturbed)):
        paths[name] = tmp_path / f"{name}.csv"
        write_delimited(paths[name], recording_columns(rec))
    return paths


def test_cli_robust_json(logs, capsys):
    assert main(["fit", str(logs["disturbed"]), "--robust", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["rejected_fraction"] == pytest.approx(0.1)
    assert document["quality"]["rejected_fraction"] == pytest.approx(0.1)
    assert "robust-biweight" in document["method"]
    assert document["quality"]["diagnostics"][0]["kind"] == "magnitude"
    assert document["quality"]["uncertainty"]["inclination_source"] == "accelerometer"


def test_cli_plain_fit_reports_zero_rejected(logs, capsys):
    assert main(["fit", str(logs["clean"]), "--json", "--inclination", "-39.9"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["rejected_fraction"] == 0.0
    assert document["quality"]["uncertainty"]["inclination_deg"] == -39.9


def test_cli_auto_says_what_and_why(logs, capsys):
    assert main(["fit", str(logs["clean"]), "--method", "auto", "--uncertainty", "bootstrap"]) == 0
    out = capsys.readouterr().out
    assert "method auto       chose ellipsoid: the simplest model within one standard error of the best" in out
    assert "bootstrap" in out


def test_cli_rejects_unknown_loss(logs, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["fit", str(logs["clean"]), "--robust", "tukey"])
    assert stop.value.code == 2
    assert "invalid choice: 'tukey'" in capsys.readouterr().err


def test_poor_coverage_advises_a_safer_model():
    # A sensor with hard iron only (a sphere is the true model) on a vehicle tilting ±45°:
    # the full ellipsoid can only extrapolate; rumbo says a simpler fit is safer, and why.
    from rumbo.sim import Magnetometer

    sensor = Magnetometer(hard_iron=[30.0, -12.0, 4.0], noise=0.3)
    rec = simulate_recording(
        sensor, n=2000, attitude="vehicle", max_tilt_deg=45.0, accelerometer=Accelerometer(), seed=8
    )
    log = SensorLog(rec.magnetometer, accelerometer=rec.accelerometer, source="vehicle")
    quality = calibrate(log).quality
    safer = quality.trust.safer_method
    assert safer is not None and safer.method in ("sphere", "diagonal")
    assert any(f"a {safer.method} fit is safer than the ellipsoid fit" in warning for warning in quality.warnings)
    assert quality.to_dict()["safer_method"]["method"] == safer.method
    # The assessment alone compares no models: advice comes from the pipeline.
    alone = assess_fit(EllipsoidCalibrator().fit(rec.magnetometer), rec.magnetometer, accelerometer=rec.accelerometer)
    assert alone.trust.safer_method is None


def test_the_simpler_models_are_weighed_only_when_asked(monkeypatch):
    # rumbo live refits twice a second but weighs the simpler models every few seconds:
    # simpler=False weighs none, and advice found earlier is given again without a refit.
    import importlib

    from rumbo.sim import Magnetometer

    sensor = Magnetometer(hard_iron=[30.0, -12.0, 4.0], noise=0.3)
    rec = simulate_recording(
        sensor, n=2000, attitude="vehicle", max_tilt_deg=45.0, accelerometer=Accelerometer(), seed=8
    )
    log = SensorLog(rec.magnetometer, accelerometer=rec.accelerometer, source="vehicle")
    found = calibrate(log).quality
    pipeline = importlib.import_module("rumbo.pipeline.steps")

    def not_weighed(*args, **kwargs):
        raise AssertionError("the simpler models were weighed")

    monkeypatch.setattr(pipeline, "_safer_model", not_weighed)
    skipped = calibrate(log, simpler=False).quality
    assert skipped.trust.safer_method is None and not any("is safer than" in w for w in skipped.warnings)
    again = calibrate(log, simpler=found.trust.safer_method).quality
    assert again.trust.safer_method == found.trust.safer_method and again.warnings == found.warnings
    # advice of a model no simpler than the one fitted is not given (the sphere fit's coverage is as poor)
    assert found.trust.safer_method.method == "sphere"
    sphere = calibrate(log, Settings(method="sphere"), simpler=found.trust.safer_method).quality
    assert needs_advice(sphere) and sphere.trust.safer_method is None


def test_accelerometer_gaps_do_not_stop_the_fit(sweep):
    # A log whose accelerometer column has holes (NaN) still fits; the gravity-based checks skip them.
    accelerometer = sweep.accelerometer.copy()
    accelerometer[::7] = np.nan
    accelerometer[3] = 0.0
    fit = EllipsoidCalibrator().fit(sweep.magnetometer)
    quality = assess_fit(fit, sweep.magnetometer, accelerometer=accelerometer, time=sweep.time)
    complete = assess_fit(fit, sweep.magnetometer, accelerometer=sweep.accelerometer, time=sweep.time)
    assert quality.trust.findings == ()
    # The median dip of the remaining 6/7 of the samples: within the dip's scatter of the full median.
    assert quality.trust.inclination_deg == pytest.approx(complete.trust.inclination_deg, abs=0.5)


def test_a_stored_calibration_judged_on_a_new_flight(sweep, disturbed):
    stored = EllipsoidCalibrator().fit(sweep.magnetometer).calibration_
    flight = simulate_recording(
        SEED_MAGNETOMETER, n=2000, attitude="tumble", accelerometer=Accelerometer(noise=0.004), seed=6
    )
    clean = assess_calibration(stored, flight.magnetometer, accelerometer=flight.accelerometer, time=flight.time)
    assert clean.verdict == "good" and clean.trust.findings == () and clean.trust.uncertainty is None
    north, east, down = sweep.field_ned
    assert clean.trust.inclination_deg == pytest.approx(np.degrees(np.arctan2(down, np.hypot(north, east))), abs=1.0)
    # the magnet segment of another recording, never fitted: found where it is, and it grades the log
    quality = assess_calibration(stored, disturbed.magnetometer, time=disturbed.time)
    (finding,) = quality.trust.findings
    assert finding.kind == "magnitude" and abs(finding.start - 800) <= 2
    assert quality.verdict != "good" and any("30% stronger" in warning for warning in quality.warnings)
    document = quality.to_dict()
    assert "offset_std" not in document["uncertainty"] and document["uncertainty"]["heading_error_deg"] is None
    json.dumps(document)


def test_no_reassuring_numbers_on_a_fit_that_does_not_fit():
    # Issue 14: a fit with a radial spread of tens of percent printed "heading error 0.60 deg"
    # from its noise alone. A model that does not fit has no meaningful error estimate.
    from rumbo.sim import Magnetometer

    sensor = Magnetometer(hard_iron=[30.0, -12.0, 4.0], noise=0.3)
    rec = simulate_recording(sensor, n=2000, attitude="tumble", accelerometer=Accelerometer(), seed=21)
    raw = rec.magnetometer.copy()
    raw[:600] *= 1.3  # a third of the log beside a magnet: the samples lie on no one ellipsoid
    quality = calibrate(SensorLog(raw, accelerometer=rec.accelerometer, source="disturbed")).quality
    assert quality.verdict == "poor" and quality.radial_spread_percent > 5.0
    assert quality.trust.heading_error_deg is None and "do not lie on one ellipsoid" in quality.trust.withheld
    text = dict((row[0], row[1]) for row in rows(quality))
    assert text["heading error"].startswith("not given: ") and text["offset std"].startswith("not given")
    assert quality.to_dict()["uncertainty"]["withheld"] == quality.trust.withheld
