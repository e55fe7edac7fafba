"""The calibration from motion on BROAD's six trials (../shared/data/broad; skipped when
absent), judged by the world-frame heading spread of the calibrated field under the optical
reference (rumbo.assess.world_field), issue 29's measure.

``ORACLE`` is issue 29's column of K and b fitted with the optical reference: the best a
calibration of these recordings can do. ``--method auto`` comes within 0.15° of it on the
undisturbed trials and the one with a magnet in the room, is never worse than the raw
readings, says where the sensor's own field changed on the trials with a magnet attached
for part of the time, and finds any right-angle mounting of the magnetometer."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from rumbo.assess.world_field import world_field
from rumbo.fit.motion import MotionCalibrator
from rumbo.io import read_log
from rumbo.mounting import ORIENTATIONS, orientation_matrix
from rumbo.pipeline import Settings, calibrate

TRIALS = {
    "02": "02_undisturbed_slow_rotation_B.hdf5",
    "05": "05_undisturbed_slow_rotation_with_breaks_B.hdf5",
    "07": "07_undisturbed_fast_rotation_B.hdf5",
    "31": "31_disturbed_stationary_magnet_D.hdf5",
    "32": "32_disturbed_attached_magnet_1cm.hdf5",
    "33": "33_disturbed_attached_magnet_2cm.hdf5",
}
ORACLE = {"02": 2.95, "05": 3.00, "31": 4.52}
#: When the magnet was attached and taken off again (s), as this module measured it; the
#: trials begin at rest, so the change is found by which offset's sphere the samples are on.
CHANGES = {"32": (39.2, 94.1), "33": (42.1, 98.1)}


@functools.cache
def _log(path):
    return read_log(path)


@functools.cache
def _auto(path):
    return calibrate(_log(path), Settings(method="auto"))


def _spread(log, field):
    return world_field(field, log.reference_attitude).heading_spread_deg


@pytest.fixture(params=sorted(TRIALS))
def trial(request, shared_data):
    return request.param, shared_data("broad", TRIALS[request.param])


def test_auto_is_never_worse_than_raw_and_near_the_oracle(trial):
    name, path = trial
    log, result = _log(path), _auto(path)
    auto = _spread(log, result.calibration.apply(log.magnetometer))
    raw = _spread(log, log.magnetometer)
    assert auto <= raw + 0.01
    if name in ORACLE:
        assert auto <= ORACLE[name] + 0.15


def test_auto_says_where_the_field_changed(trial):
    name, path = trial
    result = _auto(path)
    changes = result.field_changes
    assert changes is not None
    if name not in CHANGES:
        assert not changes.changed
        return
    assert changes.changed
    np.testing.assert_allclose(changes.times_s, CHANGES[name], atol=1.0)
    assert any("field changed at" in note for note in result.notes)
    assert result.to_dict()["field_changes"]["times_s"] == list(changes.times_s)


def _mounted(log, number):
    """The log as a magnetometer mounted ``number`` on the IMU would record it."""
    return log.__class__(**{**log.__dict__, "magnetometer": log.magnetometer @ orientation_matrix(number)})


def test_every_right_angle_mounting_comes_back_to_the_unmounted_spread(shared_data):
    log = _log(shared_data("broad", TRIALS["02"]))
    part = log.rows(slice(0, len(log) // 2))  # half the trial keeps 24 fits quick
    unmounted = _spread(part, MotionCalibrator().fit(part).transform(part.magnetometer))
    for number in ORIENTATIONS:
        mounted = _mounted(part, number)
        fit = MotionCalibrator().fit(mounted)
        assert abs(_spread(part, fit.transform(mounted.magnetometer)) - unmounted) < 0.1, number
        assert np.allclose(orientation_matrix(number).T @ fit.mounting_, np.eye(3), atol=0.02), number


@pytest.mark.parametrize("name,number", [("31", 10), ("05", 25), ("02", 37)])
def test_auto_finds_a_mounting_and_reports_it(shared_data, name, number):
    path = shared_data("broad", TRIALS[name])
    log = _log(path)
    mounted = _mounted(log, number)
    result = calibrate(mounted, Settings(method="auto"))
    assert result.calibration.method.startswith("motion")
    assert result.mounting is not None and np.allclose(
        orientation_matrix(result.mounting.orientation).T, orientation_matrix(number).T
    )
    # BROAD's own magnetometer sits within a few degrees of its IMU's axes (trial 31's
    # room magnet tilts the fit most, 3.6°): the fine angle is that, not the mounting's
    assert result.mounting.residual_deg < 5.0
    unmounted = _spread(log, _auto(path).calibration.apply(log.magnetometer))
    assert _spread(log, result.calibration.apply(mounted.magnetometer)) <= unmounted + 0.1
    assert result.to_dict()["mounting"]["orientation"] == result.mounting.orientation
