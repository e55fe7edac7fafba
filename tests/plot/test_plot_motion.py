"""The heading error over time stays readable at any length: lines for a short log, the median in
time windows over a 5–95 % band for a long one (not a solid block of noise)."""

from __future__ import annotations

import io

import numpy as np
import pytest

pytest.importorskip("matplotlib")

import matplotlib.image  # noqa: E402

from rumbo import plot  # noqa: E402
from rumbo.plot._figure import figure_png  # noqa: E402
from rumbo.plot.motion import MAX_LINE_SAMPLES, WINDOWS  # noqa: E402

TAB_RED = np.array([214, 39, 40]) / 255.0


def long_errors(n: int = 50_000) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    rng = np.random.default_rng(1)
    t = np.arange(n) / 100.0
    slow = np.sin(t / 30.0)
    return t, {
        "vqf, raw": 4 * slow + rng.normal(0, 1.0, n),
        "vqf, calibrated": 0.3 * slow + rng.normal(0, 0.2, n),
        "none, raw": 8 * np.sin(t / 7.0) + rng.normal(0, 6.0, n),
        "none, calibrated": rng.normal(0, 2.0, n),  # drawn in tab:red, on top: the old solid red block
    }


def test_a_long_log_is_drawn_as_window_medians_over_bands():
    t, errors = long_errors()
    errors["none, calibrated"][10_000:12_000] = np.nan  # a gap: its windows are left empty
    ax = plot.heading_error_over_time(t, errors)
    lines = {line.get_gid(): line for line in ax.get_lines() if line.get_gid()}
    assert list(lines) == list(errors)
    for name, line in lines.items():
        assert len(line.get_xdata()) == WINDOWS
        assert f"{name} (RMS" in line.get_label()
    centre = lines["vqf, raw"].get_ydata()
    np.testing.assert_allclose(centre, 4 * np.sin(lines["vqf, raw"].get_xdata() / 30.0), atol=0.4)
    gap = lines["none, calibrated"].get_ydata()
    inside = 2_000 // (50_000 // WINDOWS) - 1  # windows wholly inside the gap
    assert np.isnan(gap).sum() >= inside and np.isfinite(gap).sum() >= WINDOWS - inside - 2
    bands = [c for c in ax.collections if c.get_alpha() is not None and c.get_alpha() < 0.5]
    assert len(bands) == len(errors)
    (low, high) = np.percentile(errors["none, raw"][:200], [5, 95])
    band = bands[2].get_paths()[0].vertices[:, 1]
    assert band.min() <= low + 2.0 and band.max() >= high - 2.0  # the band spans the noise
    assert "median in windows of 3.3 s; bands: 5–95 %" in ax.get_title()


def test_a_long_log_is_not_a_solid_block():
    t, errors = long_errors()
    image = matplotlib.image.imread(io.BytesIO(figure_png(plot.heading_error_over_time(t, errors))))[..., :3]
    solid_red = np.all(np.abs(image - TAB_RED) < 0.12, axis=-1)
    # The median line of 'none, calibrated' is 1.4 pt wide across the plot: well under 2 % of the image
    # (sample by sample, its 50 000 points covered a sixth of it in solid red).
    assert solid_red.mean() < 0.02


def test_a_short_log_is_drawn_sample_by_sample():
    t = np.arange(MAX_LINE_SAMPLES) / 10.0
    ax = plot.heading_error_over_time(t, {"vqf, calibrated": 0.5 * np.sin(t)})
    (line,) = [line for line in ax.get_lines() if line.get_gid()]
    assert len(line.get_xdata()) == MAX_LINE_SAMPLES and not ax.collections
    assert "windows" not in ax.get_title()
