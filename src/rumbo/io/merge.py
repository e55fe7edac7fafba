"""Several files of one recording, each with its own clock, merged on time into one
:class:`SensorLog` (``--with imu.csv``).

The magnetometer's file (LOG) gives the clock; every other file (``--with``) gives the fields
LOG lacks (accelerometer, gyroscope, attitude, position, current, throttle), resampled onto
LOG's time stamps by :func:`rumbo.io.resample.on_magnetometer_clock`, as the ULog reader does.

The clocks. Each file's time column counts on its own clock: ``t_LOG = t_with + offset``, and,
for clocks that drift, ``t_LOG = t_with + offset + drift · (t_with − t_with,0)``.
:func:`clock_fit` finds them by one of

- **shared**: the time columns count on one clock already (offset 0, no drift);
- **epoch**: both files' times are absolute (Unix times, over 1e8 s, or a UTC start the reader
  knows): put on the same epoch, which ``auto`` takes when it can;
- **motion** (``auto`` otherwise): cross-correlating how fast each file's sensor turns: the
  gyroscope's angular rate ``|ω|`` where a file has one, else the rate of change of the
  direction of its magnetometer (hard iron removed by a sphere fit) or accelerometer,
  ``|d(v/|v|)/dt|``, which for a field fixed in the world is ``|ω × v̂|``. Both are put on a
  common grid of :data:`GRID_SECONDS`, lightly smoothed, and the lag that maximises their
  normalised correlation (over lags leaving at least half of the shorter file overlapping) is
  refined to below a grid step by a parabola through the peak. ``|ω|`` and ``|ω × m̂|`` are not
  the same signal (their peak can sit 10 ms off), so with a gyroscope beside LOG's magnetometer
  the other side becomes ``|ω × m̂|`` itself, LOG's field direction taken at the found offset,
  and the peak is found again (three rounds, kept while the correlation rises): this assumes
  both files in one body frame. Drift: the lag is found again in :data:`WINDOWS` windows along
  the overlap and a line fitted to them, its slope used when over three standard errors; its
  residual bounds the offset. A number (``--with-clock 1.25``) is the offset, given.

Limits of the motion estimate: it needs rotation whose speed changes (a still board or a
constant spin has no feature to align); rotation about the field's direction does not move the
magnetometer's direction; a periodic motion gives several equal peaks (refused when the second
is within 90 % of the first); the lag must leave half of the shorter file overlapping. The
resolution is a few milliseconds at best (the grid, the sensors' own filtering and latency are
not modelled): the note states the correlation and the bound found.
"""

from __future__ import annotations

import dataclasses
import datetime
from collections.abc import Sequence

import numpy as np

from ..errors import InputError
from .log import SAMPLE_FIELDS, SensorLog
from .resample import Stream, on_magnetometer_clock

__all__ = ["ClockFit", "clock_fit", "merge_on_time", "parse_clock", "GRID_SECONDS", "WINDOWS", "EPOCH_SECONDS"]

#: Step (s) of the grid the motion signals are correlated on.
GRID_SECONDS = 0.005
#: Windows along the overlap in which the lag is found again, for the drift.
WINDOWS = 6
#: Times above this (s, 1973 as a Unix time) are taken as absolute.
EPOCH_SECONDS = 1e8
#: Lowest normalised correlation accepted for the motion estimate.
MIN_CORRELATION = 0.3
_SMOOTH_SECONDS = 0.05

#: The fields a --with file can give (LOG's own are kept).
MERGED_FIELDS = tuple(name for name in SAMPLE_FIELDS if name != "time")


@dataclasses.dataclass(frozen=True)
class ClockFit:
    """How a --with file's clock maps onto LOG's: ``t_LOG = t + offset_s + drift · (t − t0)``.

    ``method`` is ``shared``, ``epoch``, ``motion`` or ``given``; ``bound_s`` what the offset is
    known to (NaN when not estimated); ``correlation`` the peak's normalised correlation (motion)."""

    offset_s: float
    drift: float = 0.0
    method: str = "given"
    bound_s: float = float("nan")
    correlation: float = float("nan")
    windows: int = 0

    def apply(self, times: np.ndarray) -> np.ndarray:
        """``times`` of the --with file on LOG's clock."""
        times = np.asarray(times, dtype=float)
        return times + self.offset_s + self.drift * (times - times[0])

    def words(self) -> str:
        """The fit, for a note."""
        text = f"offset {self.offset_s:+.4f} s"
        if self.drift:
            text += f", drift {self.drift * 1e6:+.0f} ppm"
        if self.method == "motion":
            text += f" from the motion (correlation {self.correlation:.2f}"
            text += f", {self.windows} windows" if self.windows else ", drift not estimated"
            text += f", known to about {self.bound_s * 1e3:.0f} ms)" if np.isfinite(self.bound_s) else ")"
        elif self.method == "epoch":
            text += " (both files' times absolute: one epoch)"
        elif self.method == "shared":
            text += " (the time columns count on one clock, as stated)"
        else:
            text += " (given)"
        return text


def parse_clock(text: str | None, option: str = "--with-clock") -> str | float:
    """``auto``, ``shared``, ``epoch``, ``motion`` or a number of seconds; one clear line otherwise."""
    if text is None:
        return "auto"
    word = str(text).strip().lower()
    if word in ("auto", "shared", "epoch", "motion"):
        return word
    try:
        value = float(word.removesuffix("s"))
    except ValueError:
        value = float("nan")
    if not np.isfinite(value):
        raise InputError(
            f"{option} takes auto, shared (one clock), epoch (absolute times), motion (cross-correlated) or the "
            f"offset in seconds added to the file's times (e.g. 1.25); got {text!r}"
        )
    return value


def _absolute(log: SensorLog) -> np.ndarray | None:
    """The log's times as absolute seconds (Unix), when it knows them."""
    if log.time is None:
        return None
    times = np.asarray(log.time, dtype=float)
    if np.nanmin(times) > EPOCH_SECONDS:
        return times
    if log.start_utc is not None:
        return times - times[0] + log.start_utc.timestamp()
    return None


def _direction_rate(times: np.ndarray, vectors: np.ndarray, centre: bool) -> np.ndarray:
    """``|d(v/|v|)/dt|`` at ``times`` (hard iron removed by a sphere fit when ``centre``)."""
    v = np.asarray(vectors, dtype=float)
    if centre:
        design = np.column_stack([2.0 * v, np.ones(len(v))])
        solution, *_ = np.linalg.lstsq(design, np.einsum("ij,ij->i", v, v), rcond=None)
        v = v - solution[:3]
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = v / np.linalg.norm(v, axis=1, keepdims=True)
        rate = np.linalg.norm(np.gradient(unit, times, axis=0), axis=1)
    return rate


def _turn_signal(log: SensorLog, times: np.ndarray) -> tuple[np.ndarray, str] | None:
    """How fast the log's sensor turns at ``times`` (its own clock), and what it came from."""
    if log.gyroscope is not None and np.isfinite(log.gyroscope).any():
        return np.linalg.norm(np.asarray(log.gyroscope, dtype=float), axis=1), "the gyroscope's rate"
    if np.isfinite(log.magnetometer).all(axis=1).sum() > 10:
        return _direction_rate(times, log.magnetometer, True), "the magnetometer's direction"
    if log.accelerometer is not None and np.isfinite(log.accelerometer).all(axis=1).sum() > 10:
        return _direction_rate(times, log.accelerometer, False), "the accelerometer's direction"
    return None


def _on_grid(times: np.ndarray, values: np.ndarray, start: float, n: int) -> np.ndarray:
    grid = start + np.arange(n) * GRID_SECONDS
    good = np.isfinite(values) & np.isfinite(times)
    out = np.interp(grid, times[good], values[good], left=np.nan, right=np.nan)
    width = max(1, int(round(_SMOOTH_SECONDS / GRID_SECONDS)))
    if width > 1:
        kernel = np.ones(width) / width
        filled = np.where(np.isfinite(out), out, 0.0)
        out = np.where(np.isfinite(out), np.convolve(filled, kernel, mode="same"), np.nan)
    return out


def _correlate(a: np.ndarray, b: np.ndarray, min_overlap: int) -> tuple[np.ndarray, np.ndarray]:
    """Normalised correlation of ``a`` and ``b`` (NaN: missing) at every lag ``k`` (b shifted by k
    samples later), for lags with at least ``min_overlap`` samples in common: (lags, values)."""
    from numpy.fft import irfft, rfft

    ma, mb = np.isfinite(a).astype(float), np.isfinite(b).astype(float)
    xa, xb = np.where(ma > 0, a, 0.0), np.where(mb > 0, b, 0.0)
    size = 1 << int(np.ceil(np.log2(len(a) + len(b))))

    def cross(p: np.ndarray, q: np.ndarray) -> np.ndarray:  # Σ_i p[i + k] q[i] for k = -(len(q)-1) .. len(p)-1
        full = irfft(rfft(p, size) * np.conj(rfft(q, size)), size)
        return np.concatenate([full[-(len(q) - 1) :], full[: len(p)]]) if len(q) > 1 else full[: len(p)]

    count = cross(ma, mb)
    sa, sb = cross(xa, mb), cross(ma, xb)
    saa, sbb = cross(xa * xa, mb), cross(ma, xb * xb)
    sab = cross(xa, xb)
    lags = np.arange(-(len(b) - 1), len(a))
    with np.errstate(invalid="ignore", divide="ignore"):
        cov = sab - sa * sb / count
        var = (saa - sa**2 / count) * (sbb - sb**2 / count)
        value = cov / np.sqrt(var)
    value[(count < min_overlap - 0.5) | ~np.isfinite(value)] = np.nan
    return lags, value


def _peak(lags: np.ndarray, value: np.ndarray) -> tuple[float, float, float]:
    """(lag refined by a parabola, peak value, the highest value of another peak)."""
    if not np.isfinite(value).any():
        return float("nan"), float("nan"), float("nan")
    k = int(np.nanargmax(value))
    best = float(value[k])
    lag = float(lags[k])
    if 0 < k < len(value) - 1 and np.isfinite(value[k - 1]) and np.isfinite(value[k + 1]):
        denominator = value[k - 1] - 2 * value[k] + value[k + 1]
        if denominator < 0:
            lag += 0.5 * (value[k - 1] - value[k + 1]) / denominator
    # another peak: the highest value beyond where the main peak falls below half its height
    half = np.isfinite(value) & (value < 0.5 * best)
    left = np.flatnonzero(half[:k])
    right = np.flatnonzero(half[k:])
    others = np.concatenate([value[: left[-1] + 1] if left.size else [], value[k + right[0] :] if right.size else []])
    second = float(np.nanmax(others)) if np.isfinite(others).any() else float("nan")
    return lag, best, second


def _motion(main: SensorLog, other: SensorLog, label: str, option: str) -> ClockFit:
    t_main = np.asarray(main.time, dtype=float)
    t_other = np.asarray(other.time, dtype=float)
    signals = _turn_signal(main, t_main), _turn_signal(other, t_other)
    if signals[0] is None or signals[1] is None:
        raise InputError(
            f"{label} ({option}): cannot find the clock offset from the motion: a file has no gyroscope, "
            f"magnetometer or accelerometer to see the turns by; give {option}-clock SECONDS (or shared)"
        )
    n_main = int((t_main[-1] - t_main[0]) / GRID_SECONDS) + 1
    n_other = int((t_other[-1] - t_other[0]) / GRID_SECONDS) + 1
    if n_main < 20 or n_other < 20 or n_main + n_other > 2e7:
        raise InputError(
            f"{label} ({option}): the files span {t_main[-1] - t_main[0]:.3g} s and {t_other[-1] - t_other[0]:.3g} s, "
            f"too {'short' if min(n_main, n_other) < 20 else 'long'} to cross-correlate on a {GRID_SECONDS * 1e3:g} ms "
            f"grid; give {option}-clock SECONDS"
        )
    a = _on_grid(t_main, signals[0][0], t_main[0], n_main)
    b = _on_grid(t_other, signals[1][0], t_other[0], n_other)
    lags, value = _correlate(a, b, min_overlap=min(n_main, n_other) // 2)
    lag, best, second = _peak(lags, value)
    if not (best >= MIN_CORRELATION):
        raise InputError(
            f"{label} ({option}): cannot find the clock offset from the motion (best correlation of "
            f"{signals[0][1]} with {signals[1][1]} {best:.2f}, under {MIN_CORRELATION}): turn the board at varying "
            f"speed while both record, or give {option}-clock SECONDS"
        )
    if np.isfinite(second) and second > 0.9 * best:
        raise InputError(
            f"{label} ({option}): the motion is too regular to tell the clock offset (two lags correlate "
            f"{best:.2f} and {second:.2f}); give {option}-clock SECONDS"
        )
    offset = t_main[0] - t_other[0] + lag * GRID_SECONDS
    matched = _matched(main, other, t_main, t_other, offset)
    if matched is not None:  # the same quantity on both sides, |ω × m̂|: a sharper, unbiased peak
        for _ in range(3):
            b2 = _on_grid(t_other, _matched(main, other, t_main, t_other, offset), t_other[0], n_other)
            lags2, value2 = _correlate(a, b2, min_overlap=min(n_main, n_other) // 2)
            near = np.abs(lags2 - lag) <= max(4, int(0.5 / GRID_SECONDS))
            value2[~near] = np.nan
            lag2, best2, _ = _peak(lags2, value2)
            if not best2 > best:
                break
            b, lag, best = b2, lag2, best2
            offset = t_main[0] - t_other[0] + lag * GRID_SECONDS
    fit = ClockFit(offset, 0.0, "motion", bound_s=float("nan"), correlation=best)
    return _drift(fit, a, b, t_main[0], t_other[0], lag)


def _matched(
    main: SensorLog, other: SensorLog, t_main: np.ndarray, t_other: np.ndarray, offset: float
) -> np.ndarray | None:
    """``|ω × m̂|`` on the other's clock (its gyroscope, LOG's field direction at ``t + offset``): what
    LOG's direction rate is, when both files are in the same body frame; None without a gyroscope."""
    if other.gyroscope is None or not np.isfinite(main.magnetometer).all(axis=1).sum() > 10:
        return None
    v = np.asarray(main.magnetometer, dtype=float)
    design = np.column_stack([2.0 * v, np.ones(len(v))])
    solution, *_ = np.linalg.lstsq(design, np.einsum("ij,ij->i", v, v), rcond=None)
    v = v - solution[:3]
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = v / np.linalg.norm(v, axis=1, keepdims=True)
    at = np.column_stack([np.interp(t_other + offset, t_main, unit[:, k]) for k in range(3)])
    return np.linalg.norm(np.cross(np.asarray(other.gyroscope, dtype=float), at), axis=1)


def _drift(fit: ClockFit, a: np.ndarray, b: np.ndarray, start_a: float, start_b: float, lag: float) -> ClockFit:
    """The lag found again in windows of ``b`` (the --with file's grid) along the overlap, and a line."""
    shift = int(round(lag))
    lo, hi = max(0, -shift), min(len(b), len(a) - shift)  # b indices overlapping a
    if hi - lo < WINDOWS * 400:  # under 2 s a window: no drift
        return dataclasses.replace(fit, bound_s=GRID_SECONDS)
    size = (hi - lo) // WINDOWS
    search = max(40, int(0.01 * (hi - lo)))  # ±1 % of the overlap, at least ±0.2 s
    centres, found = [], []
    for w in range(WINDOWS):
        i0 = lo + w * size
        piece = b[i0 : i0 + size]
        j0 = max(0, i0 + shift - search)
        part = a[j0 : i0 + shift + size + search]
        lags, value = _correlate(part, piece, min_overlap=int(0.9 * size))
        local, best, _ = _peak(lags, value)
        if best >= MIN_CORRELATION:
            centres.append((i0 + size / 2) * GRID_SECONDS)
            found.append((j0 + local - i0) * GRID_SECONDS)
    if len(centres) < 3:
        return dataclasses.replace(fit, bound_s=GRID_SECONDS)
    x, y = np.array(centres), np.array(found)
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    spread = float(np.sqrt(np.sum(residual**2) / max(len(x) - 2, 1)))
    # drift used when the slope is three of its standard errors off zero
    use = abs(slope) > 3.0 * max(spread, GRID_SECONDS / 10) / np.sqrt(np.sum((x - x.mean()) ** 2))
    offset = start_a - start_b + intercept if use else fit.offset_s
    return dataclasses.replace(
        fit,
        offset_s=float(offset),
        drift=float(slope) if use else 0.0,
        bound_s=max(spread, GRID_SECONDS / 10) * 2,
        windows=len(centres),
    )


def clock_fit(
    main: SensorLog, other: SensorLog, clock: str | float | ClockFit = "auto", *, option: str = "--with"
) -> ClockFit:
    """How ``other``'s clock maps onto ``main``'s (see the module notes): ``clock`` is ``auto``,
    ``shared``, ``epoch``, ``motion``, an offset in seconds, or a :class:`ClockFit` (taken as it is)."""
    label = other.source or "the file"
    if isinstance(clock, ClockFit):
        return clock
    if not isinstance(clock, str):
        return ClockFit(float(clock), method="given")
    if clock == "shared":
        return ClockFit(0.0, method="shared")
    if clock in ("auto", "epoch"):
        a, b = _absolute(main), _absolute(other)
        if a is not None and b is not None:
            return ClockFit(float((b[0] - other.time[0]) - (a[0] - main.time[0])), method="epoch")
        if clock == "epoch":
            which = main.source if a is None else label
            raise InputError(
                f"{which}: its times are not absolute (no Unix times, no UTC start), so {option}-clock epoch cannot "
                f"put the files on one clock; give {option}-clock motion or SECONDS"
            )
    return _motion(main, other, label, option)


def _needs_time(log: SensorLog, what: str, option: str) -> np.ndarray:
    if log.time is None:
        raise InputError(
            f"{log.source or 'the file'}{what} has no time column; {option} merges files on time: map one with "
            f"{'--columns' if not what else option + '-columns'} t=COLUMN"
        )
    times = np.asarray(log.time, dtype=float)
    if times.size < 2 or not np.isfinite(times).all() or not (np.diff(times) >= 0).all() or times[-1] <= times[0]:
        raise InputError(
            f"{log.source or 'the file'}{what}: its time column does not increase through the file; "
            f"{option} needs times in order"
        )
    return times


def merge_on_time(
    main: SensorLog, others: Sequence[SensorLog], clock: str | float | ClockFit = "auto", *, option: str = "--with"
) -> SensorLog:
    """``main`` (the magnetometer's file) with the fields it lacks taken from ``others``, each
    put on ``main``'s clock by :func:`clock_fit` and resampled onto its time stamps.

    Examples
    --------
    A gyroscope logged on a clock 2 s behind, given:

    >>> mag = SensorLog(np.ones((5, 3)), time=np.arange(5) * 0.1, source="mag.csv")
    >>> imu = SensorLog(np.full((20, 3), np.nan), gyroscope=np.zeros((20, 3)), time=np.arange(20) * 0.04 - 2.0,
    ...                 source="imu.csv")
    >>> merged = merge_on_time(mag, [imu], 2.0)
    >>> merged.gyroscope.shape, merged.notes[0]
    ((5, 3), 'imu.csv (--with) on the magnetometer clock: offset +2.0000 s (given)')
    """
    times = _needs_time(main, "", option)
    fields: dict[str, np.ndarray] = {}
    notes: list[str] = []
    sources: dict[str, str] = {}
    attitude_source, attitude_reference = main.attitude_source, main.attitude_reference
    start_utc = main.start_utc
    units: str | None = None
    for other in others:
        label = other.source or "the file"
        other_times = _needs_time(other, f" ({option})", option)
        fit = clock_fit(main, other, clock, option=option)
        on_main = fit.apply(other_times)
        overlap = min(times[-1], on_main[-1]) - max(times[0], on_main[0])
        span = times[-1] - times[0]
        if overlap < 0.5 * span:
            raise InputError(
                f"{label} ({option}) covers {max(overlap, 0.0) / span:.0%} of {main.source or 'LOG'}'s time on its "
                f"clock ({fit.words()}): the files cannot be merged (not one recording, or another clock offset: "
                f"give {option}-clock SECONDS)"
            )
        notes.append(f"{label} ({option}) on the magnetometer clock: {fit.words()}")
        streams = {}
        for name in MERGED_FIELDS:
            values = getattr(other, name)
            if values is None or getattr(main, name) is not None or name in fields:
                if values is not None and (getattr(main, name) is not None or name in fields):
                    notes.append(f"{label} ({option}): {name} kept from {sources.get(name, main.source or 'LOG')}")
                continue
            streams[name] = Stream(on_main, np.asarray(values, dtype=float), f"{label} {name}")
        resampled, clock_notes = on_magnetometer_clock(times, streams)
        notes += clock_notes
        for name, values in resampled.items():
            fields[name] = values
            sources[name] = label
        if "attitude" in resampled:
            attitude_source, attitude_reference = other.attitude_source or label, other.attitude_reference
        if "accelerometer" in resampled:
            units = other.accelerometer_units
        if start_utc is None and other.start_utc is not None:  # LOG's first sample on the other's clock
            start_utc = other.start_utc + datetime.timedelta(seconds=float(times[0] - fit.offset_s - other_times[0]))
    if not fields:
        raise InputError(
            f"{', '.join(o.source for o in others)} ({option}) add nothing to {main.source or 'LOG'}: it has every "
            "field they have"
        )
    return dataclasses.replace(
        main,
        **fields,
        accelerometer_units=str(units) if units is not None else main.accelerometer_units,
        attitude_source=attitude_source,
        attitude_reference=attitude_reference,
        start_utc=start_utc,
        notes=(*main.notes, *notes),
        source=main.source,
    )
