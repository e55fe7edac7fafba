"""Disturbance and defect detection (rumbo.assess.diagnostics) on simulated faults with known location, and on real logs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.assess.diagnostics import (
    diagnose,
    dip_angles_deg,
    dip_segments,
    magnitude_segments,
    repeats,
    sample_rate,
    saturation,
)
from rumbo.fit import EllipsoidCalibrator
from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, Magnetometer, seed_experiment, simulate_recording
from rumbo.sim.faults import near_magnet, sample_and_hold

SENSOR = Magnetometer(hard_iron=[30.0, -10.0, 5.0], scale=[1.0, 1.05, 0.95], noise=0.1)


@pytest.fixture(scope="module")
def tumble():
    return simulate_recording(SENSOR, n=3000, attitude="tumble", accelerometer=Accelerometer(noise=0.002), seed=4)


def calibrated(recording, samples=None):
    samples = recording.magnetometer if samples is None else samples
    return recording.truth.apply(samples)


def test_clean_recordings_have_no_findings(tumble):
    assert diagnose(calibrated(tumble), tumble.magnetometer, accelerometer=tumble.accelerometer, time=tumble.time) == ()
    sweep, table = seed_experiment()
    for rec in (sweep, table):
        fit = EllipsoidCalibrator().fit(rec.magnetometer)
        assert (
            diagnose(fit.transform(rec.magnetometer), rec.magnetometer, accelerometer=rec.accelerometer, time=rec.time)
            == ()
        )


def test_magnet_segment_is_located(tumble):
    bad = near_magnet(tumble, SENSOR, where=slice(1200, 1500), disturbance_ned=0.3 * tumble.field_ned)
    (finding,) = magnitude_segments(calibrated(bad), time=bad.time)
    # The 5-sample running median moves an edge by at most 2 samples.
    assert abs(finding.start - 1200) <= 2 and abs(finding.stop - 1500) <= 2
    assert "30% stronger" in finding.message and "t = 24.0–30.0 s" in finding.message
    assert finding.fraction == pytest.approx(0.1, abs=0.002)


def test_rotated_field_is_found_by_dip_not_magnitude(tumble):
    # A disturbance that turns the field 20° towards the vertical without changing its size.
    field = tumble.field_ned
    turned = Rotation.from_rotvec(np.radians(20.0) * np.array([0.0, 1.0, 0.0])).apply(field)
    bad = near_magnet(tumble, SENSOR, where=slice(600, 900), disturbance_ned=turned - field)
    c = calibrated(bad)
    assert magnitude_segments(c) == []
    (finding,) = dip_segments(c, bad.accelerometer, time=bad.time)
    assert abs(finding.start - 600) <= 2 and abs(finding.stop - 900) <= 2
    assert "dips 20°" in finding.message


def test_dip_angle_is_the_inclination():
    # Independent of the simulator's frames: the true inclination of its default field.
    rec = simulate_recording(Magnetometer(), n=200, accelerometer=Accelerometer(), seed=0)
    north, east, down = rec.field_ned
    inclination = np.degrees(np.arctan2(down, np.hypot(north, east)))
    np.testing.assert_allclose(dip_angles_deg(rec.magnetometer, rec.accelerometer), inclination, atol=1e-9)


def test_saturation_is_found_on_the_clipped_axis():
    sensor = dataclasses.replace(SEED_MAGNETOMETER, saturation=300.0)  # y spans −332…92 counts: clips at −300
    rec = simulate_recording(sensor, n=3000, seed=1)
    (finding,) = saturation(rec.magnetometer)
    assert "-y at -300" in finding.message and finding.severity == "poor"
    assert saturation(simulate_recording(SEED_MAGNETOMETER, n=3000, seed=1).magnetometer) == []


def test_sample_and_hold_share_is_measured(tumble):
    held = sample_and_hold(tumble, 0.29, seed=3)
    (finding,) = repeats(held.magnetometer)
    # Binomial: 0.29 ± 3·sqrt(0.29·0.71/3000) ≈ ± 0.025.
    assert finding.kind == "repeats" and finding.fraction == pytest.approx(0.29, abs=0.025)
    assert repeats(tumble.magnetometer) == []


def test_frozen_output_is_found(tumble):
    raw = tumble.magnetometer.copy()
    raw[1000:1300] = raw[999]
    kinds = {finding.kind: finding for finding in repeats(raw, time=tumble.time)}
    assert (kinds["stuck"].start, kinds["stuck"].stop) == (999, 1300)
    assert kinds["stuck"].severity == "poor"


def test_sparse_logs_are_reported(tumble):
    assert sample_rate(calibrated(tumble), time=tumble.time) == []
    slow = sample_rate(calibrated(tumble), time=tumble.time * 25.0)  # 50 Hz → 2 Hz
    assert [f.kind for f in slow] == ["sample-rate"] and "2 Hz" in slow[0].message
    shuffled = calibrated(tumble)[np.random.default_rng(0).permutation(3000)]
    assert any("median" in f.message for f in sample_rate(shuffled))


def read_broad(path):
    h5py = pytest.importorskip("h5py")
    with h5py.File(path, "r") as f:
        return f["imu_mag"][:], f["imu_acc"][:], float(f.attrs["sampling_rate"])


def test_broad_repeats_and_attached_magnet(shared_data):
    # The data README: BROAD's magnetometer repeats ~29 % of its samples; trials 32 and 33
    # carry a magnet on the board for part of the recording, trial 02 is undisturbed.
    clean, _, rate = read_broad(shared_data("broad", "02_undisturbed_slow_rotation_B.hdf5"))
    (finding,) = repeats(clean)
    assert finding.fraction == pytest.approx(0.29, abs=0.02)
    fit = EllipsoidCalibrator(raw_units="uT").fit(clean)
    assert magnitude_segments(fit.transform(clean)) == []
    for trial in ("32_disturbed_attached_magnet_1cm.hdf5", "33_disturbed_attached_magnet_2cm.hdf5"):
        magnet, _, rate = read_broad(shared_data("broad", trial))
        c = EllipsoidCalibrator(raw_units="uT", robust="biweight").fit(magnet[::4]).transform(magnet)
        found = magnitude_segments(c, time=np.arange(len(c)) / rate)
        assert found and sum(f.stop - f.start for f in found) > 0.1 * len(c)


def test_bridged_runs_equal_a_morphological_closing_without_its_border_effect(rng):
    from scipy import ndimage

    from rumbo.assess.diagnostics import _runs

    for _ in range(2000):
        flags = rng.random(int(rng.integers(1, 80))) < rng.uniform(0.05, 0.9)
        gap = int(rng.integers(1, 12))
        padded = np.concatenate([np.zeros(2 * gap, bool), flags, np.zeros(2 * gap, bool)])  # no border effect
        closed = (
            ndimage.binary_closing(padded, structure=np.ones(gap, dtype=bool))[2 * gap : 2 * gap + flags.size] | flags
        )
        edges = np.diff(np.concatenate([[0], closed.astype(np.int8), [0]]))
        assert _runs(flags, gap) == list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))
