"""The directions a recording never visited (rumbo.assess.directions): one rule, in the board's words."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.assess.directions import BODY_DIRECTIONS, CONE_DEG, VISITS, missing_directions, unvisited
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording


def unit(rng, n=6000):
    u = rng.normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def test_full_sweep_misses_nothing():
    rec = simulate_recording(Magnetometer(), n=2000, accelerometer=Accelerometer(), seed=0)
    assert missing_directions(rec.magnetometer) == ()


@pytest.mark.parametrize("direction", BODY_DIRECTIONS, ids=lambda d: d.name)
def test_a_missing_cap_is_named_by_its_axis(rng, direction):
    u = unit(rng)
    kept = u[u @ np.array(direction.axis) < np.cos(np.radians(60.0))]  # a 60° cap never visited
    (gap,) = missing_directions(kept, inclination_deg=40.0)
    assert gap.direction == direction
    assert gap.words == f"the field along the {direction.part} ({direction.name})"
    assert f"point the board's {direction.part} along the Earth's field" in gap.advice
    assert "tipped down 40°" in gap.advice


def test_the_rule_counts_samples_within_the_cone(rng):
    axis = np.array([1.0, 0.0, 0.0])
    u = unit(rng)
    inside = np.cos(np.radians(CONE_DEG))
    away = u[u @ axis <= inside]
    near = u[u @ axis > inside]
    assert [d.name for d in unvisited(np.vstack([away, near[: VISITS - 1]]))] == ["+x"]
    assert unvisited(np.vstack([away, near[:VISITS]])) == ()


def test_vehicle_tilting_30_degrees_never_sees_the_field_through_its_bottom():
    # Montevideo: the field points 40° up, so a board that stays within 30° of level never has it
    # entering through the underside (+z), and sees every other direction.
    rec = simulate_recording(Magnetometer(), n=4000, attitude="vehicle", max_tilt_deg=30.0, seed=0)
    assert [gap.direction.name for gap in missing_directions(rec.magnetometer)] == ["+z"]


def test_without_inclination_the_advice_is_general(rng):
    u = unit(rng)
    (gap,) = missing_directions(u[u[:, 0] > -0.2])
    assert gap.direction.name == "-x"
    assert "tipped down by the local dip angle (up in the southern hemisphere)" in gap.advice


def test_southern_sites_tip_up(rng):
    u = unit(rng)
    (gap,) = missing_directions(u[u[:, 2] < 0.2], inclination_deg=-39.9)
    assert "tipped up 40°" in gap.advice
