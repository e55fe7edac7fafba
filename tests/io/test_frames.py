"""Frame conversions of orientations at the readers' boundary (rumbo.conventions), against
scipy's Rotation built from the frames' definitions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.conventions import ENU_TO_NED, FLU_TO_FRD, flu_enu_to_frd_ned


def _wxyz(rotation):
    return rotation.as_quat()[..., [3, 0, 1, 2]]


def test_a_level_board_facing_east_heads_90_degrees():
    # ROS/BROAD: x forward (east), y left (north), z up: the identity in ENU.
    q = flu_enu_to_frd_ned(np.array([[1.0, 0.0, 0.0, 0.0]]))
    expected = Rotation.from_euler("ZYX", [90.0, 0.0, 0.0], degrees=True)  # rumbo: FRD → NED
    assert (Rotation.from_quat(q[:, [1, 2, 3, 0]]).inv() * expected).magnitude().max() < 1e-12


def test_vectors_map_the_same_through_either_convention():
    rng = np.random.default_rng(3)
    attitude_flu_enu = Rotation.random(50, random_state=4)
    v_flu = rng.normal(size=(50, 3))
    world_enu = attitude_flu_enu.apply(v_flu)
    q = flu_enu_to_frd_ned(_wxyz(attitude_flu_enu))
    world_ned = Rotation.from_quat(q[:, [1, 2, 3, 0]]).apply(v_flu @ FLU_TO_FRD.T)
    np.testing.assert_allclose(world_ned, world_enu @ ENU_TO_NED.T, atol=1e-12)
    assert (q[:, 0] >= 0).all()


def test_no_orientation_stays_nan():
    q = flu_enu_to_frd_ned(np.array([[0.0, 0.0, 0.0, 0.0], [np.nan, 0, 0, 1.0], [1.0, 0, 0, 0]]))
    assert np.isnan(q[:2]).all() and np.isfinite(q[2]).all()


@pytest.mark.parametrize(("latitude", "longitude"), [(-34.9, -56.16), (52.5, 13.3), (80.0, 0.0), (0.0, 0.0)])
def test_the_readers_heights_differ_too_little_to_matter_to_the_wmm(latitude, longitude):
    # PX4 and ArduPilot log heights above sea level, ROS above the ellipsoid: the geoid is
    # within ±110 m of the ellipsoid, which changes the WMM's field by under 0.01 %.
    import datetime

    from rumbo.earth.geomag import field

    low, high = (field(latitude, longitude, height, datetime.date(2024, 3, 10)) for height in (0.0, 110.0))
    assert abs(low.total_nT - high.total_nT) / low.total_nT < 1e-4
