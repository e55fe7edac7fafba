"""Histogram, coverage map, heading and per-pose plots, and the PNG they render to."""

from __future__ import annotations

import io
import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from rumbo import Calibration, plot  # noqa: E402
from rumbo.assess.coverage import SphereCells, coverage_fraction  # noqa: E402
from rumbo.errors import InputError, OutputError, RumboError  # noqa: E402
from rumbo.plot.distributions import cell_rectangles  # noqa: E402

IDENTITY = Calibration(np.zeros(3), np.eye(3))


def by_gid(ax, gid):
    return [artist for artist in ax.get_children() if artist.get_gid() == gid]


def unit_vectors(rng, n):
    u = rng.normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def test_histogram_counts_every_sample_and_marks_the_mean(rng):
    radii = 1.0 + rng.normal(0.0, 0.01, 500)
    samples = unit_vectors(rng, 500) * radii[:, None]
    ax = plot.radius_error_histogram(samples, IDENTITY, bins=25)
    assert sum(patch.get_height() for patch in ax.patches) == 500
    (mean_line,) = by_gid(ax, "mean")
    assert mean_line.get_xdata()[0] == pytest.approx(100.0 * (radii.mean() - 1.0), rel=1e-9)
    edges = sorted(line.get_xdata()[0] for line in by_gid(ax, "std"))
    assert edges[1] - edges[0] == pytest.approx(2 * 100.0 * radii.std(), rel=1e-9)
    assert ax.get_ylabel() == "samples"
    assert "|c| − 1" in ax.get_xlabel()


def test_cells_are_equal_area_rectangles_in_index_order():
    cells = SphereCells(100)
    rectangles = cell_rectangles(cells)
    areas = np.array([width * height for _, _, width, height in rectangles])
    np.testing.assert_allclose(areas, 720.0 / 100, rtol=1e-12)  # the map is 360° × 2 in z
    # The centre of each rectangle, mapped back to the sphere, falls in the cell of that index.
    azimuth = np.radians([left + width / 2 for left, _, width, _ in rectangles])
    z = np.array([bottom + height / 2 for _, bottom, _, height in rectangles])
    ring = np.sqrt(1 - z**2)
    centres = np.column_stack([ring * np.cos(azimuth), ring * np.sin(azimuth), z])
    np.testing.assert_array_equal(cells.index(centres), np.arange(100))


def test_coverage_map_marks_exactly_the_empty_cells(rng):
    directions = unit_vectors(rng, 3000)
    upper = directions[directions[:, 2] > 0.3]  # the field never below z = 0.3
    ax = plot.coverage_map(upper)
    empty = by_gid(ax, "cell-empty")
    filled = by_gid(ax, "cell-filled")
    occupied = np.count_nonzero(SphereCells(100).occupancy(upper))
    assert (len(empty), len(filled)) == (100 - occupied, occupied)
    # Every cell lying wholly below z = 0.3 must be empty: no filled cell tops out there.
    for patch in filled:
        assert patch.get_y() + patch.get_height() > 0.3
    assert ax.get_title() == f"Coverage: {coverage_fraction(upper):.0%} of 100 equal-area cells"
    (points,) = by_gid(ax, "samples")
    assert len(points.get_offsets()) == len(upper)


def wrap_oracle(measured, reference):
    """Wrapped difference through complex numbers, independent of the modulo formula."""
    return np.degrees(np.angle(np.exp(1j * np.radians(np.asarray(measured) - np.asarray(reference)))))


def test_heading_error_plots_the_wrapped_error(rng):
    reference = rng.uniform(0.0, 360.0, 200)
    measured = np.mod(reference + rng.normal(3.0, 2.0, 200), 360.0)
    measured[[4, 9]] = np.nan
    ax = plot.heading_error(reference, measured)
    (points,) = by_gid(ax, "samples")
    offsets = np.asarray(points.get_offsets())
    valid = np.isfinite(measured)
    assert len(offsets) == valid.sum()
    np.testing.assert_allclose(offsets[:, 1], wrap_oracle(measured[valid], reference[valid]), atol=1e-9)
    assert "(2 undefined left out)" in ax.get_title()
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("reference heading [deg]", "heading error [deg]")


def test_heading_error_against_tilt(rng):
    tilt = rng.uniform(0.0, 60.0, 50)
    reference = rng.uniform(0.0, 360.0, 50)
    measured = reference + 0.1 * tilt
    ax = plot.heading_error_vs_tilt(tilt, reference, measured)
    offsets = np.asarray(by_gid(ax, "samples")[0].get_offsets())
    np.testing.assert_allclose(offsets[:, 0], tilt)
    np.testing.assert_allclose(offsets[:, 1], wrap_oracle(measured, reference), atol=1e-9)
    with pytest.raises(InputError, match="same length"):
        plot.heading_error_vs_tilt(tilt[:-1], reference, measured)


def test_pose_field_error_draws_one_bar_per_pose():
    ax = plot.pose_field_error([1.0, 4.0, 2.0], [0.5, -0.2, 0.1], labels=["a", "b", "c"])
    heights = [patch.get_height() for patch in ax.patches if patch.get_gid() == "direction-error"]
    assert heights == [1.0, 4.0, 2.0]
    assert "worst 4.00° at pose b" in ax.get_title()
    (right,) = [other for other in ax.figure.axes if other is not ax]
    (dots,) = [line for line in right.get_lines() if line.get_gid() == "magnitude-error"]
    np.testing.assert_allclose(dots.get_ydata(), [0.5, -0.2, 0.1])
    with pytest.raises(InputError, match="labels has 2 entries"):
        plot.pose_field_error([1.0, 2.0, 3.0], labels=["a", "b"])


def test_every_plot_renders_to_png_of_the_figure_size(rng, tmp_path):
    import matplotlib.image

    directions = unit_vectors(rng, 300)
    axes = [
        plot.raw_ellipsoid(directions, IDENTITY),
        plot.calibrated_sphere(directions, IDENTITY),
        plot.cross_application(directions, IDENTITY),
        plot.radius_error_histogram(directions, IDENTITY),
        plot.coverage_map(directions),
        plot.heading_error([10.0, 20.0], [11.0, 19.0]),
        plot.heading_error_vs_tilt([5.0, 10.0], [10.0, 20.0], [11.0, 19.0]),
        plot.pose_field_error([1.0, 2.0]),
    ]
    for ax in axes:
        png = plot.figure_png(ax, dpi=50)
        image = matplotlib.image.imread(io.BytesIO(png), format="png")
        width, height = ax.figure.get_size_inches() * 50
        assert image.shape[:2] == (round(height), round(width))
        assert image[..., :3].std() > 0.05  # not a blank canvas
    plot.save_png(axes[0], tmp_path / "raw.png")
    assert (tmp_path / "raw.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(OutputError, match="does not exist"):
        plot.save_png(axes[0], tmp_path / "missing" / "raw.png")


def test_missing_matplotlib_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now raises ImportError
    with pytest.raises(RumboError, match=r"pip install 'rumbo\[plot\]'"):
        plot.heading_error([1.0], [2.0])
