"""Doing what the warnings say: keep or leave out sample ranges, drop sample-and-hold repeats.

The checks name ranges as ``samples 120–340 (t = 1.2–3.4 s)``; :func:`parse_range` takes
that range as ``120:340`` (sample numbers, counted from 0, both ends kept, as the warning
prints them; ``120–340`` too), or ``1.2s:3.4s`` by time, either end open (``:340``,
``120:``). :func:`select_rows` keeps the samples in any ``select`` range (all without one),
leaves out those in any ``exclude`` range, then drops samples that repeat the previous
one exactly (``drop_repeats``). Ranges always count the samples of the log as read.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence

import numpy as np

from ..errors import InputError
from .log import SensorLog

__all__ = ["SampleRange", "parse_range", "select_rows"]

_END = r"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)?\s*(s)?\s*"
_RANGE = re.compile(rf"^{_END}(?::|–|—|\.\.){_END}$")


@dataclasses.dataclass(frozen=True)
class SampleRange:
    """Samples ``start`` to ``stop``, both kept (None: open), by number or, ``seconds``, by time."""

    start: float | None
    stop: float | None
    seconds: bool = False
    text: str = ""

    def mask(self, log: SensorLog) -> np.ndarray:
        """Which samples of ``log`` the range holds."""
        if self.seconds:
            if log.time is None:
                raise InputError(
                    f"{self.text!r} is a time range, but {log.source or 'the log'} has no time column; give sample "
                    "numbers (as the warnings print them)"
                )
            where = np.asarray(log.time, dtype=float)
        else:
            where = np.arange(len(log), dtype=float)
        low = -np.inf if self.start is None else self.start
        high = np.inf if self.stop is None else self.stop
        return (where >= low) & (where <= high)


def parse_range(text: str) -> SampleRange:
    """``"120:340"`` (samples, both kept), ``"1.2s:3.4s"`` (seconds), ``":340"``, ``"120–340"``.

    Examples
    --------
    >>> parse_range("120–340"), parse_range("1.5s:")
    (SampleRange(start=120.0, stop=340.0, seconds=False, text='120–340'), SampleRange(start=1.5, stop=None, seconds=True, text='1.5s:'))
    """
    match = _RANGE.match(text)
    if match is None or (match.group(1) is None and match.group(3) is None):
        raise InputError(f"a range is START:STOP in samples (120:340) or seconds (1.2s:3.4s); got {text!r}")
    start, start_s, stop, stop_s = match.groups()
    units = {bool(start_s) for value, start_s in ((start, start_s), (stop, stop_s)) if value is not None}
    if len(units) > 1:
        raise InputError(f"give both ends of {text!r} in samples or both in seconds")
    seconds = units == {True}
    if not seconds and any(value is not None and not float(value).is_integer() for value in (start, stop)):
        raise InputError(f"sample numbers are whole numbers; got {text!r} (add s for seconds: 1.2s:3.4s)")
    low, high = (None if value is None else float(value) for value in (start, stop))
    if low is not None and high is not None and high < low:
        raise InputError(f"range {text!r} ends before it starts")
    return SampleRange(low, high, seconds, text)


def select_rows(
    log: SensorLog,
    *,
    select: Sequence[str | SampleRange] = (),
    exclude: Sequence[str | SampleRange] = (),
    drop_repeats: bool = False,
) -> tuple[SensorLog, list[str]]:
    """The samples of ``log`` kept by the ranges and the repeats rule, and notes saying what went.

    Examples
    --------
    >>> log = SensorLog(np.repeat(np.arange(6.0), 2)[:, None] * np.ones(3))
    >>> kept, notes = select_rows(log, exclude=["0:3"], drop_repeats=True)
    >>> kept.magnetometer[:, 0].tolist(), notes
    ([2.0, 3.0, 4.0, 5.0], ['left out 4 samples (--exclude 0:3)', 'dropped 4 samples that repeat the previous one exactly (--drop-repeats)'])
    """
    ranges = {name: [parse_range(r) if isinstance(r, str) else r for r in given] for name, given in
              (("select", select), ("exclude", exclude))}  # fmt: skip
    keep = np.ones(len(log), dtype=bool)
    notes = []
    if ranges["select"]:
        keep = np.logical_or.reduce([r.mask(log) for r in ranges["select"]])
        notes.append(
            f"kept {int(keep.sum())} of {len(log)} samples (--select {' '.join(r.text for r in ranges['select'])})"
        )
    for r in ranges["exclude"]:
        inside = r.mask(log) & keep
        keep &= ~inside
        notes.append(f"left out {int(inside.sum())} samples (--exclude {r.text})")
    if drop_repeats:
        x = log.magnetometer
        repeat = np.concatenate([[False], np.all(x[1:] == x[:-1], axis=1)]) & keep
        keep &= ~repeat
        notes.append(f"dropped {int(repeat.sum())} samples that repeat the previous one exactly (--drop-repeats)")
    if not keep.any():
        raise InputError(f"no sample of {log.source or 'the log'} is left after --select/--exclude/--drop-repeats")
    return (log if keep.all() else log.rows(keep)), notes
