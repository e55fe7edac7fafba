"""What a fusion filter needs of a log's clock and samples: each sample's time step, the
stretches it can run over without a break, and the size of 1 g.

A gyroscope sample at ``t_k`` is taken as the body rate over the interval that ends there,
``t_k − t_{k−1}`` (how VQF and Fusion integrate it); the first sample's step is the median.
A step more than :data:`GAP_FACTOR` times the median is a dropout: nothing is known of the
motion across it, so the filter starts again after it, as it does after a sample that is not
later than the one before it and after a sample with a missing (NaN) or zero reading.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ...errors import InputError

__all__ = ["Sampling", "sampling", "segments", "GAP_FACTOR", "median_gravity", "vectors_or_nan"]

#: A time step longer than this many median steps is a gap in the recording.
GAP_FACTOR = 5.0


@dataclasses.dataclass(frozen=True)
class Sampling:
    """The clock of a log as a filter sees it.

    Attributes
    ----------
    steps : ndarray, shape (N,)
        Seconds covered by each sample (``t_k − t_{k−1}``; the median for the first and after a break).
    period : float
        The median step, seconds (a fixed-rate filter's sampling time).
    breaks : ndarray of bool, shape (N,)
        Where the filter must start again: after a gap longer than :data:`GAP_FACTOR` median
        steps, or at a sample not later than the one before.
    notes : tuple of str
        What is irregular about the clock, for the user.
    """

    steps: np.ndarray
    period: float
    breaks: np.ndarray
    notes: tuple[str, ...] = ()


def sampling(n: int, *, time: Any = None, rate_hz: float | None = None) -> Sampling:
    """Steps of ``n`` samples from their times in seconds, or from a fixed ``rate_hz``.

    Examples
    --------
    >>> s = sampling(5, time=[0.0, 0.01, 0.02, 0.1, 0.1])
    >>> s.steps.round(6).tolist(), s.period, s.breaks.tolist()
    ([0.01, 0.01, 0.01, 0.08, 0.01], 0.01, [False, False, False, True, True])
    >>> sampling(3, rate_hz=50.0).steps.tolist()
    [0.02, 0.02, 0.02]
    """
    if time is None:
        if rate_hz is None:
            raise InputError(
                "fusing the gyroscope needs the samples' times: the log has none; give its sample rate, "
                "or use the per-sample heading (--filter none)"
            )
        if not (np.isfinite(rate_hz) and rate_hz > 0):
            raise InputError(f"the sample rate must be a positive number of Hz; got {rate_hz!r}")
        return Sampling(steps=np.full(n, 1.0 / rate_hz), period=1.0 / float(rate_hz), breaks=np.zeros(n, dtype=bool))
    t = np.array(time, dtype=float, copy=True).reshape(-1)
    if t.shape != (n,):
        raise InputError(f"time has {t.size} values for {n} samples; give one per sample")
    if n < 2:
        raise InputError("fusing the gyroscope needs at least two samples")
    if not np.isfinite(t).all():
        raise InputError(f"time has {int(np.count_nonzero(~np.isfinite(t)))} missing (NaN) values; repair them")
    differences = np.diff(t)
    forward = differences > 0
    if not forward.any():
        raise InputError("the sample times never increase; check the log's time column")
    period = float(np.median(differences[forward]))
    steps = np.concatenate([[period], np.where(forward, differences, period)])
    backwards = np.concatenate([[False], ~forward])
    regular = (steps <= GAP_FACTOR * period) & ~backwards
    notes = []
    spread = float(np.max(np.abs(steps[regular] / period - 1.0)))
    if spread > 0.01:
        notes.append(
            f"sample steps vary by up to {100 * spread:.0f} % of the median {1e3 * period:.4g} ms: each gyroscope "
            "sample is integrated over its own step"
        )
    gaps = int(np.count_nonzero(~regular & ~backwards))
    if gaps:
        notes.append(f"{gaps} gaps longer than {GAP_FACTOR:g} sample steps: the filter starts again after each")
    if backwards.any():
        first = int(np.flatnonzero(backwards)[0])
        notes.append(
            f"{int(np.count_nonzero(backwards))} samples are not later than the one before (the first: sample "
            f"{first} at {t[first]:.6g} s): the filter starts again at each"
        )
    return Sampling(steps=steps, period=period, breaks=~regular, notes=tuple(notes))


def segments(usable: np.ndarray, breaks: np.ndarray) -> list[slice]:
    """Runs of consecutive ``usable`` samples, cut also before every sample where ``breaks`` is True.

    Examples
    --------
    >>> segments(np.array([True, True, False, True, True, True]), np.array([False, False, False, False, True, False]))
    [slice(0, 2, None), slice(3, 4, None), slice(4, 6, None)]
    """
    runs = []
    start = None
    for k, (ok, cut) in enumerate(zip(usable.tolist(), breaks.tolist())):
        if start is not None and (not ok or cut):
            runs.append(slice(start, k))
            start = None
        if ok and start is None:
            start = k
    if start is not None:
        runs.append(slice(start, len(usable)))
    return runs


def median_gravity(accelerometer: Any) -> float:
    """The median magnitude of accelerometer samples: 1 g in their unit when the unit is unknown
    (a board that is not in free fall reads about 1 g on average).

    Examples
    --------
    >>> median_gravity([[0.0, 0.0, -512.0], [0.0, 3.0, -510.0], [10.0, 0.0, -515.0]])
    512.0
    """
    vectors = vectors_or_nan(accelerometer, "accelerometer")
    norms = np.linalg.norm(vectors, axis=1)
    norms = norms[np.isfinite(norms) & (norms > 0)]
    if norms.size == 0:
        raise InputError("the accelerometer has no non-zero sample; the size of 1 g cannot be found")
    return float(np.median(norms))


def vectors_or_nan(values: Any, name: str, n: int | None = None) -> np.ndarray:
    """``values`` as a new float64 (N, 3) array whose missing samples may be NaN (infinite ones become NaN).

    Examples
    --------
    >>> vectors_or_nan([[1, 2, 3], [np.inf, 0, 0]], "gyroscope").tolist()
    [[1.0, 2.0, 3.0], [nan, nan, nan]]
    """
    try:
        array = np.array(values, dtype=np.float64, copy=True, order="C")
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers shaped (N, 3); could not convert: {exc}") from None
    if array.ndim != 2 or array.shape[1] != 3:
        raise InputError(f"{name} must have shape (N, 3); got shape {array.shape}")
    if n is not None and array.shape[0] != n:
        raise InputError(f"{name} has {array.shape[0]} samples, the magnetometer {n}; they must be on one clock")
    array[~np.isfinite(array).all(axis=1)] = np.nan
    return array
