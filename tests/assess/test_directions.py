"""The directions a recording never visited (rumbo.assess.directions): one rule, in the board's words."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.assess.coverage import SphereCells
from rumbo.assess.directions import BODY_DIRECTIONS, VISITED_SHARE, direction_cells, missing_directions, unvisited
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


def test_the_rule_counts_the_coverage_cells_nearest_each_direction():
    # the cells of +x, each visited by its centre: +x is missing until VISITED_SHARE of them hold a sample
    cells = SphereCells()
    centres, owner = cells.centres(), direction_cells(cells)
    others = centres[owner != 0]
    mine = centres[owner == 0]
    enough = int(np.ceil(VISITED_SHARE * len(mine)))
    assert [d.name for d in unvisited(np.vstack([others, mine[: enough - 1]]))] == ["+x"]
    assert unvisited(np.vstack([others, mine[:enough]])) == ()


def test_poor_coverage_always_names_a_missing_direction(rng):
    # the coverage is the cells' average over the six directions, so below the limit one of them is short
    from rumbo.assess.coverage import coverage_fraction

    for _ in range(20):
        u = unit(rng, 400)
        kept = u[u @ unit(rng, 1)[0] > rng.uniform(-0.3, 0.9)]
        if coverage_fraction(kept) < VISITED_SHARE:
            assert unvisited(kept)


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
