"""Orientation fused from the gyroscope, the accelerometer and the calibrated magnetometer.

The per-sample heading (:func:`rumbo.orientation.per_sample.orient`) takes gravity from each
sample's accelerometer, which is right only at rest: a board that moves measures its own
acceleration as well. A fusion filter integrates the gyroscope and lets the accelerometer
and the magnetometer correct it slowly, so motion averages out. :func:`fuse` runs one of
two filters (:mod:`rumbo.orientation.fused.filters` holds their conventions) and returns
the same :class:`~rumbo.orientation.per_sample.Orientation` as the per-sample path, with
the filter's own signals as extra columns:

- ``magnetic_disturbance`` — 1 where the filter judged the field disturbed and left it out;
- ``rest_detected`` — 1 where VQF detected rest (VQF only);
- ``gyroscope_bias_x_dps``, ``_y_dps``, ``_z_dps`` — the filter's estimate of the gyroscope's
  offset in °/s, body FRD.

Samples where a reading is missing (NaN) or zero get NaN in every column, and the filter
starts again after them and after a gap in the clock (:mod:`rumbo.orientation.fused.sampling`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...errors import InputError
from ..per_sample import Orientation, from_attitude
from .filters import FilterOutput, run_fusion, run_vqf
from .sampling import Sampling, sampling, segments, vectors_or_nan

__all__ = ["FILTERS", "fuse", "SIGNAL_COLUMNS"]

#: The fusion filters :func:`fuse` runs (``rumbo heading --filter``; ``none`` is the per-sample heading).
FILTERS = ("vqf", "fusion")

#: The signal columns a fused orientation adds, in order.
SIGNAL_COLUMNS = (
    "magnetic_disturbance",
    "rest_detected",
    "gyroscope_bias_x_dps",
    "gyroscope_bias_y_dps",
    "gyroscope_bias_z_dps",
)


def fuse(
    gyroscope: Any,
    accelerometer: Any,
    magnetometer: Any,
    *,
    time: Any = None,
    rate_hz: float | None = None,
    method: str = "vqf",
    causal: bool = False,
    gravity: float = 1.0,
    declination_deg: float | None = None,
) -> Orientation:
    """Fused orientation of every sample (the filters' conventions: :mod:`rumbo.orientation.fused.filters`).

    Parameters
    ----------
    gyroscope : array_like, shape (N, 3)
        Body rate in rad/s, body FRD; sample ``k`` is the rate over the step ending at ``t_k``.
    accelerometer : array_like, shape (N, 3)
        Specific force, body FRD (a level board at rest reads (0, 0, −g)), in units where 1 g is ``gravity``.
    magnetometer : array_like, shape (N, 3)
        The calibrated field, body FRD, any unit.
    time : array_like, shape (N,), optional
        Sample times in seconds (the filter starts again after a gap or a step back); or give ``rate_hz``.
    rate_hz : float, optional
        A fixed sample rate, when there are no times.
    method : {"vqf", "fusion"}
        ``vqf``: VQF (offline and acausal, or its causal filter with ``causal=True``);
        ``fusion``: x-io's Fusion AHRS (always causal).
    causal : bool
        Only what a filter running in the vehicle would have known at each sample (VQF).
    gravity : float
        The size of 1 g in accelerometer units (1 for g, 9.80665 for m/s²).
    declination_deg : float, optional
        East-positive declination, for the true heading and attitude.

    Returns
    -------
    Orientation
        Headings relative to magnetic north, pitch, roll and the body FRD → NED quaternion,
        with :data:`SIGNAL_COLUMNS` as ``signals``.

    Examples
    --------
    A board turning about down at 18°/s for ten seconds, level, in a field 40° below north:

    >>> from scipy.spatial.transform import Rotation
    >>> t = np.arange(1000) / 100.0
    >>> turn = Rotation.from_euler("z", np.radians(18.0) * t[:, None])
    >>> gyroscope = np.tile([0.0, 0.0, np.radians(18.0)], (1000, 1))
    >>> accelerometer = np.tile([0.0, 0.0, -1.0], (1000, 1))
    >>> magnetometer = turn.inv().apply([np.cos(0.7), 0.0, np.sin(0.7)])
    >>> o = fuse(gyroscope, accelerometer, magnetometer, time=t)
    >>> bool(np.abs((o.heading_deg - 18.0 * t + 180) % 360 - 180).max() < 1e-6)
    True
    """
    if method not in FILTERS:
        raise InputError(f"unknown filter {method!r}; use one of {', '.join(FILTERS)} (or none for per-sample)")
    if causal and method != "vqf":
        raise InputError(f"causal applies to the vqf filter; {method} is always causal")
    if not (np.isfinite(gravity) and gravity > 0):
        raise InputError(f"gravity (the size of 1 g in accelerometer units) must be positive; got {gravity!r}")
    m = vectors_or_nan(magnetometer, "magnetometer")
    n = m.shape[0]
    w = vectors_or_nan(gyroscope, "gyroscope", n)
    a = vectors_or_nan(accelerometer, "accelerometer", n) / gravity
    clock = sampling(n, time=time, rate_hz=rate_hz)
    usable = np.isfinite(w).all(axis=1) & np.isfinite(a).all(axis=1) & np.isfinite(m).all(axis=1)
    usable &= (np.linalg.norm(a, axis=1) > 0) & (np.linalg.norm(m, axis=1) > 0)
    quaternion = np.full((n, 4), np.nan)
    signals = {name: np.full(n, np.nan) for name in SIGNAL_COLUMNS}
    for part in segments(usable, clock.breaks):
        if part.stop - part.start < 2:
            continue
        output = _run(method, causal, w[part], a[part], m[part], clock, part)
        quaternion[part] = output.quaternion
        signals["magnetic_disturbance"][part] = output.magnetic_disturbance
        if output.rest is not None:
            signals["rest_detected"][part] = output.rest
        for axis, values in zip("xyz", np.degrees(output.gyroscope_bias).T):
            signals[f"gyroscope_bias_{axis}_dps"][part] = values
    if method != "vqf":
        del signals["rest_detected"]
    return from_attitude(quaternion, declination_deg, signals=signals)


def _run(
    method: str, causal: bool, w: np.ndarray, a: np.ndarray, m: np.ndarray, clock: Sampling, part: slice
) -> FilterOutput:
    steps = clock.steps[part].copy()
    steps[0] = clock.period  # a stretch's first sample starts it: no step before it
    if method == "fusion":
        return run_fusion(w, a, m, steps)
    # VQF runs at one fixed sampling time: each rate scaled to its own step integrates the same angle
    return run_vqf(w * (steps / clock.period)[:, None], a, m, clock.period, causal=causal)
