"""Plots of a calibration: the raw ellipsoid, the calibrated sphere, coverage, errors.

Needs matplotlib (``pip install 'rumbo[plot]'``), imported only when a plot is drawn.
Every function takes an optional ``ax`` to draw on (a new figure otherwise) and returns
the axes; :func:`figure_png` and :func:`save_png` turn them into PNG images with the Agg
renderer, whatever the interactive backend.

Examples
--------
>>> import numpy as np
>>> from rumbo import Calibration
>>> from rumbo.plot import calibrated_sphere, figure_png
>>> u = np.random.default_rng(0).normal(size=(100, 3))
>>> ax = calibrated_sphere(u / np.linalg.norm(u, axis=1, keepdims=True), Calibration(np.zeros(3), np.eye(3)))
>>> figure_png(ax)[:8]
b'\\x89PNG\\r\\n\\x1a\\n'
"""

from ._figure import MAX_POINTS, figure_png, save_png
from .distributions import coverage_map, radius_error_histogram
from .motion import heading_error_over_time
from .reference import heading_error, heading_error_vs_tilt, pose_field_error
from .spheres import calibrated_sphere, cross_application, raw_ellipsoid

__all__ = [
    "raw_ellipsoid",
    "calibrated_sphere",
    "cross_application",
    "radius_error_histogram",
    "coverage_map",
    "heading_error",
    "heading_error_vs_tilt",
    "pose_field_error",
    "heading_error_over_time",
    "figure_png",
    "save_png",
    "MAX_POINTS",
]
