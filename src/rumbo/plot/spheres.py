"""The seed's figure 1.1 in three plots: the raw ellipsoid, the calibrated sphere, and a
calibration applied to data it was not fitted on (§1.4.3)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import as_vectors
from ..assess.quality import fit_sphere
from ..model import Calibration
from ._figure import MAX_POINTS, new_axes, subsample

__all__ = ["raw_ellipsoid", "calibrated_sphere", "cross_application", "unit_sphere_grid"]

_SAMPLE_STYLE = dict(alpha=0.6, depthshade=False, linewidths=0)


def unit_sphere_grid(meridians: int = 24, parallels: int = 13) -> np.ndarray:
    """Points of a latitude–longitude grid on the unit sphere, shape (parallels, meridians + 1, 3).

    Examples
    --------
    >>> grid = unit_sphere_grid()
    >>> np.allclose(np.linalg.norm(grid, axis=-1), 1.0)
    True
    """
    azimuth = np.linspace(0.0, 2.0 * np.pi, meridians + 1)
    colatitude = np.linspace(0.0, np.pi, parallels)
    return np.stack(
        [
            np.outer(np.sin(colatitude), np.cos(azimuth)),
            np.outer(np.sin(colatitude), np.sin(azimuth)),
            np.outer(np.cos(colatitude), np.ones_like(azimuth)),
        ],
        axis=-1,
    )


def _wireframe(ax: Any, grid: np.ndarray, *, color: str, label: str, gid: str) -> None:
    wire = ax.plot_wireframe(
        grid[..., 0], grid[..., 1], grid[..., 2], color=color, linewidth=0.5, alpha=0.5, label=label
    )
    wire.set_gid(gid)


def _scatter(ax: Any, points: np.ndarray, *, color: str, label: str, max_points: int | None) -> None:
    shown = subsample(points, max_points)
    size = 4.0 if len(shown) > 1000 else 10.0  # a few samples (static poses) drawn larger
    artist = ax.scatter(shown[:, 0], shown[:, 1], shown[:, 2], color=color, label=label, s=size, **_SAMPLE_STYLE)
    artist.set_gid("samples")


def _finish(ax: Any, points: np.ndarray, units: str, title: str) -> None:
    # Equal ranges on the three axes, so a sphere looks like a sphere.
    centre = (points.max(axis=0) + points.min(axis=0)) / 2.0
    half = float(np.max(points.max(axis=0) - points.min(axis=0))) / 2.0 * 1.05 or 1.0
    from matplotlib.ticker import MaxNLocator

    for axis, middle in zip("xyz", centre):
        getattr(ax, f"set_{axis}lim")(middle - half, middle + half)
        getattr(ax, f"{axis}axis").set_major_locator(MaxNLocator(5))  # fewer, legible ticks
        getattr(ax, f"set_{axis}label")(f"{axis} [{units}]")
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_title(title, fontsize="medium")
    ax.legend(loc="upper left", fontsize="small")


def raw_ellipsoid(raw: Any, calibration: Calibration, ax: Any = None, *, max_points: int | None = MAX_POINTS) -> Any:
    """Raw samples with the ellipsoid the calibration maps onto the sphere, as a wireframe.

    The ellipsoid is ``raw = K⁻¹ (F u) + b`` for unit vectors ``u`` (``F`` the field
    strength): the surface a perfect sensor with this calibration would trace.

    Parameters
    ----------
    raw : array_like, shape (N, 3)
        Raw samples, in ``calibration.raw_units``.
    calibration : Calibration
    ax : matplotlib 3-D axes, optional
        Draw here; by default on a new figure.
    max_points : int or None
        Samples drawn (evenly spaced through the recording); None draws all.

    Returns
    -------
    The axes.

    Examples
    --------
    >>> cal = Calibration([10.0, 0.0, 0.0], np.diag([0.5, 1.0, 1.0]))
    >>> u = np.random.default_rng(0).normal(size=(200, 3))
    >>> raw = cal.inverse().apply(u / np.linalg.norm(u, axis=1, keepdims=True))
    >>> ax = raw_ellipsoid(raw, cal)
    >>> ax.get_xlabel()
    'x [counts]'
    """
    samples = as_vectors(raw, "raw samples")
    ax = new_axes(ax, three_d=True)
    surface = calibration.inverse().apply(calibration.field_strength * unit_sphere_grid().reshape(-1, 3))
    _scatter(ax, samples, color="tab:red", label=f"raw samples ({len(samples)})", max_points=max_points)
    _wireframe(
        ax, surface.reshape(unit_sphere_grid().shape), color="tab:gray", label="fitted ellipsoid", gid="ellipsoid"
    )
    centre = calibration.hard_iron_offset
    marker = ax.scatter(
        [centre[0]], [centre[1]], [centre[2]], color="black", marker="+", s=60, label="hard-iron offset"
    )
    marker.set_gid("offset")
    origin = ax.scatter([0.0], [0.0], [0.0], color="black", marker="o", s=20, label="origin")
    origin.set_gid("origin")
    _finish(
        ax,
        np.vstack([samples, surface, np.zeros((1, 3))]),
        calibration.raw_units,
        "Raw samples: an ellipsoid off the origin",
    )
    return ax


def calibrated_sphere(
    raw: Any, calibration: Calibration, ax: Any = None, *, max_points: int | None = MAX_POINTS
) -> Any:
    """Calibrated samples, divided by the field strength, with the unit sphere.

    Examples
    --------
    >>> cal = Calibration([10.0, 0.0, 0.0], np.diag([0.5, 1.0, 1.0]))
    >>> ax = calibrated_sphere([[12.0, 0.0, 0.0], [10.0, 1.0, 0.0], [10.0, 0.0, -1.0]], cal)
    >>> ax.get_title()
    'Calibrated: the unit sphere'
    """
    calibrated = calibration.apply(raw) / calibration.field_strength
    ax = new_axes(ax, three_d=True)
    _scatter(ax, calibrated, color="tab:blue", label=f"calibrated samples ({len(calibrated)})", max_points=max_points)
    _wireframe(ax, unit_sphere_grid(), color="tab:gray", label="unit sphere", gid="unit-sphere")
    _finish(ax, np.vstack([calibrated, unit_sphere_grid().reshape(-1, 3)]), "field", "Calibrated: the unit sphere")
    return ax


def cross_application(
    raw: Any,
    calibration: Calibration,
    ax: Any = None,
    *,
    normalise: bool = True,
    label: str = "other data, this calibration",
    max_points: int | None = MAX_POINTS,
) -> Any:
    """A calibration applied to samples it was not fitted on, as in the seed's figure 1.1c.

    The calibrated samples are divided by the field strength and, with ``normalise``
    (the seed's choice), by their mean length, so only their shape is compared with the
    unit sphere. The least-squares sphere through them is drawn too; its centre and radius
    (the seed's §1.4.3 numbers) are in the title.

    Examples
    --------
    >>> cal = Calibration([0.0, 0.0, 0.0], np.eye(3))
    >>> u = np.random.default_rng(1).normal(size=(300, 3))
    >>> ax = cross_application(u / np.linalg.norm(u, axis=1, keepdims=True) + [0.1, 0.0, 0.0], cal)
    >>> ax.get_title().startswith("Cross-application")
    True
    """
    calibrated = calibration.apply(raw) / calibration.field_strength
    if normalise:
        calibrated = calibrated / np.mean(np.linalg.norm(calibrated, axis=1))
    sphere = fit_sphere(calibrated)
    ax = new_axes(ax, three_d=True)
    _scatter(ax, calibrated, color="tab:green", label=f"{label} ({len(calibrated)})", max_points=max_points)
    _wireframe(ax, unit_sphere_grid(), color="tab:gray", label="unit sphere", gid="unit-sphere")
    fitted = sphere.centre + sphere.radius * unit_sphere_grid()
    _wireframe(ax, fitted, color="tab:orange", label="sphere fitted to them", gid="fitted-sphere")
    centre = ", ".join(f"{value:+.3f}" for value in sphere.centre)
    _finish(
        ax,
        np.vstack([calibrated, fitted.reshape(-1, 3)]),
        "field",
        f"Cross-application: centre ({centre}), radius {sphere.radius:.4f}",
    )
    return ax
