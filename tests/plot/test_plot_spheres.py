"""The 3-D plots draw what they claim: every sample where the calibration puts it, the
fitted ellipsoid and spheres at their true size."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from rumbo import Calibration, plot  # noqa: E402
from rumbo.errors import InputError  # noqa: E402
from rumbo.sim import Magnetometer, simulate_recording  # noqa: E402


def by_gid(ax, gid):
    return [artist for artist in ax.get_children() if artist.get_gid() == gid]


def scatter_points(ax) -> np.ndarray:
    (artist,) = by_gid(ax, "samples")
    return np.column_stack([np.asarray(coordinate, dtype=float) for coordinate in artist._offsets3d])


def wire_vertices(ax, gid) -> np.ndarray:
    (artist,) = by_gid(ax, gid)
    return np.concatenate([np.asarray(segment, dtype=float) for segment in artist._segments3d])


@pytest.fixture
def recording():
    sensor = Magnetometer(
        hard_iron=(30.0, -12.0, 7.0), scale=(1.1, 0.9, 1.25), nonorthogonality_deg=(2, -1, 1), gain=9.0, noise=0.5
    )
    return simulate_recording(sensor, n=900, attitude="sphere", seed=3)


def test_raw_ellipsoid_draws_every_sample_and_the_true_surface(recording):
    truth = recording.truth
    ax = plot.raw_ellipsoid(recording.magnetometer, truth)
    np.testing.assert_allclose(scatter_points(ax), recording.magnetometer)
    surface = wire_vertices(ax, "ellipsoid")
    # Every wireframe vertex lies on |K (v - b)| = F (closed form; only rounding error).
    np.testing.assert_allclose(np.linalg.norm(truth.apply(surface), axis=1), truth.field_strength, rtol=1e-12)
    (offset,) = by_gid(ax, "offset")
    np.testing.assert_allclose(np.ravel(offset._offsets3d), truth.hard_iron_offset)
    assert [ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()] == ["x [counts]", "y [counts]", "z [counts]"]


def test_calibrated_sphere_is_the_unit_sphere(recording):
    ax = plot.calibrated_sphere(recording.magnetometer, recording.truth)
    np.testing.assert_allclose(scatter_points(ax), recording.truth.apply(recording.magnetometer))
    np.testing.assert_allclose(np.linalg.norm(wire_vertices(ax, "unit-sphere"), axis=1), 1.0, rtol=1e-12)
    assert ax.get_zlabel() == "z [field]"


def test_field_strength_is_divided_out(recording):
    scaled = Calibration(
        recording.truth.hard_iron_offset, 23.0 * recording.truth.soft_iron_matrix, field_strength=23.0, units="uT"
    )
    ax = plot.calibrated_sphere(recording.magnetometer, scaled)
    np.testing.assert_allclose(scatter_points(ax), recording.truth.apply(recording.magnetometer), rtol=1e-12)


def test_cross_application_draws_the_least_squares_sphere(recording):
    # A calibration that is 3 % too small and leaves part of the offset: applied to the
    # data, normalised, the fitted sphere must be the one an independent least-squares
    # solve finds: |p|² = 2 c·p + (r² - |c|²).
    wrong = Calibration(recording.truth.hard_iron_offset + [2.0, 0.0, 0.0], 0.97 * recording.truth.soft_iron_matrix)
    ax = plot.cross_application(recording.magnetometer, wrong)
    points = scatter_points(ax)
    assert np.mean(np.linalg.norm(points, axis=1)) == pytest.approx(1.0, rel=1e-12)
    design = np.column_stack([2.0 * points, np.ones(len(points))])
    solution, *_ = np.linalg.lstsq(design, np.einsum("ij,ij->i", points, points), rcond=None)
    centre = solution[:3]
    radius = np.sqrt(solution[3] + centre @ centre)
    fitted = wire_vertices(ax, "fitted-sphere")
    np.testing.assert_allclose(np.linalg.norm(fitted - centre, axis=1), radius, rtol=1e-9)
    assert f"radius {radius:.4f}" in ax.get_title()


def test_cross_application_without_normalising(recording):
    ax = plot.cross_application(recording.magnetometer, recording.truth, normalise=False)
    np.testing.assert_allclose(scatter_points(ax), recording.truth.apply(recording.magnetometer))


def test_long_recordings_are_thinned_evenly():
    u = np.random.default_rng(0).normal(size=(plot.MAX_POINTS * 3, 3))
    ax = plot.calibrated_sphere(u, Calibration(np.zeros(3), np.eye(3)))
    assert len(scatter_points(ax)) == plot.MAX_POINTS
    ax = plot.calibrated_sphere(u, Calibration(np.zeros(3), np.eye(3)), max_points=None)
    assert len(scatter_points(ax)) == len(u)


def test_given_axes_are_used_and_returned(recording):
    from matplotlib.figure import Figure

    figure = Figure()
    ax = figure.add_subplot(projection="3d")
    assert plot.raw_ellipsoid(recording.magnetometer, recording.truth, ax=ax) is ax
    flat = Figure().add_subplot()
    with pytest.raises(InputError, match="3-D axes"):
        plot.calibrated_sphere(recording.magnetometer, recording.truth, ax=flat)


def test_inputs_are_not_mutated_and_lists_accepted(recording):
    raw = recording.magnetometer.astype(np.float32)
    before = raw.copy()
    plot.raw_ellipsoid(raw, recording.truth)
    np.testing.assert_array_equal(raw, before)
    ax = plot.calibrated_sphere(raw[:10].tolist(), recording.truth)
    assert len(scatter_points(ax)) == 10


def test_bad_samples_raise_input_error(recording):
    bad = recording.magnetometer.copy()
    bad[5, 1] = np.nan
    with pytest.raises(InputError, match="NaN"):
        plot.raw_ellipsoid(bad, recording.truth)
