"""--method auto: the model the data support (rumbo.fit.select)."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.errors import DegenerateDataError
from rumbo.fit.select import choose_method
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording

SOFT_IRON = [[1.0, 0.08, 0.0], [0.08, 1.05, 0.03], [0.0, 0.03, 0.92]]


@pytest.mark.parametrize(
    "errors, expected",
    [
        ({"hard_iron": [30.0, 0.0, 0.0]}, "sphere"),
        ({"scale": [1.0, 1.1, 0.9]}, "diagonal"),
        ({"soft_iron": SOFT_IRON}, "ellipsoid"),
    ],
)
def test_auto_finds_the_true_model_on_a_full_sweep(errors, expected):
    rec = simulate_recording(Magnetometer(noise=0.2, **errors), n=2000, seed=3)
    choice = choose_method(rec.magnetometer)
    assert choice.method == expected
    assert "held-out" in choice.reason


def test_auto_falls_back_to_a_constrained_model_on_poor_coverage():
    # A vehicle that tilts only ±20°: the ellipsoids' offsets are undetermined vertically.
    rec = simulate_recording(
        Magnetometer(noise=0.3, soft_iron=SOFT_IRON), n=2000, attitude="vehicle", max_tilt_deg=20.0, seed=4
    )
    choice = choose_method(rec.magnetometer)
    assert choice.method == "sphere"
    assert "ellipsoid" in choice.reason and "too uncertain" in choice.reason


def test_auto_refuses_planar_data():
    rec = simulate_recording(Magnetometer(noise=0.1), n=500, attitude="vehicle", max_tilt_deg=0.01, seed=5)
    with pytest.raises(DegenerateDataError, match="one axis only"):
        choose_method(rec.magnetometer)


def test_auto_on_broad_attached_magnet(shared_data):
    # BROAD's magnetometer is factory-calibrated: the data README measures offsets under
    # about 3 µT on the undisturbed trials. With a magnet on the board for a third of trials
    # 32/33, the robust full ellipsoid extrapolates into the directions the clean part lacks;
    # auto must do at least as well, and on trial 33 land within that 3 µT.
    h5py = pytest.importorskip("h5py")
    from rumbo.fit import EllipsoidCalibrator, make_calibrator

    for trial, bound in (
        ("32_disturbed_attached_magnet_1cm.hdf5", None),
        ("33_disturbed_attached_magnet_2cm.hdf5", 3.0),
    ):
        with h5py.File(shared_data("broad", trial), "r") as f:
            samples = f["imu_mag"][::16]  # 3000 samples (every 56 ms): the test stays fast
        choice = choose_method(samples, robust="biweight")
        auto = make_calibrator(choice.method, robust="biweight", raw_units="uT").fit(samples)
        full = EllipsoidCalibrator(robust="biweight", raw_units="uT").fit(samples)
        auto_error = np.linalg.norm(auto.calibration_.hard_iron_offset)
        assert choice.method != "ellipsoid"
        assert auto_error < np.linalg.norm(full.calibration_.hard_iron_offset)
        if bound is not None:
            assert auto_error < bound


def test_an_already_calibrated_sensor_comes_out_unchanged():
    # No distortion at all: the identity (readings left as they are) predicts as well as any fit.
    rec = simulate_recording(Magnetometer(noise=0.2), n=3000, accelerometer=Accelerometer(), seed=11)
    choice = choose_method(rec.magnetometer, accelerometer=rec.accelerometer, time=rec.time)
    assert choice.method == "identity" and choice.criterion == "dip"


def test_the_dip_judges_when_the_log_has_an_accelerometer():
    rec = simulate_recording(
        Magnetometer(noise=0.2, soft_iron=SOFT_IRON), n=3000, accelerometer=Accelerometer(), seed=12
    )
    choice = choose_method(rec.magnetometer, accelerometer=rec.accelerometer, time=rec.time)
    assert choice.criterion == "dip" and choice.method == "ellipsoid"
    assert "held-out dip spread at quasi-static samples" in choice.reason


def test_without_enough_quasi_static_samples_the_magnitude_judges():
    rec = simulate_recording(
        Magnetometer(noise=0.2, soft_iron=SOFT_IRON), n=3000, accelerometer=Accelerometer(), seed=13
    )
    dropped = np.full_like(rec.accelerometer, np.nan)  # the accelerometer dropped out ...
    dropped[:30] = rec.accelerometer[:30]  # ... but for 30 samples, fewer than the dip needs
    choice = choose_method(rec.magnetometer, accelerometer=dropped, time=rec.time)
    assert choice.criterion == "radial" and choice.method == "ellipsoid"


def test_a_candidate_refused_on_a_held_out_block_is_said_so_not_inf():
    from rumbo.fit.select import Score, _choice

    scores = {("sphere", False): Score(1.2, 0.1, 0.08), ("ellipsoid", False): Score(np.inf, np.inf, 0.12)}
    choice = _choice(scores, {}, None, "dip")
    assert choice.method == "sphere" and "inf" not in choice.reason
    assert "ellipsoid: no fit without one of the blocks, offset ±0.12%" in choice.reason
    assert "sphere: 1.2 ± 0.1°, offset ±0.08%" in choice.reason
