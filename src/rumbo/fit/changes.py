"""Did the field the sensor carries change during the log? A magnet or a piece of iron that
moves with the sensor for part of a recording (a payload attached, a screwdriver laid on
the board) changes the hard-iron offset at that moment; one calibration of both parts fits
neither.

With a gyroscope the offset can be measured block by block, without a full sweep in each:
for the calibration's ``K`` (a first, rough one is enough) the kinematic constraint
``K m_j − ΔRᵀ K m_i = (I − ΔRᵀ) c`` is linear in ``c = K b``, so each time block of
:func:`block_length` seconds gives its own offset and standard error wherever the body
turned in it. Consecutive well-determined blocks whose offsets differ by more than
:data:`CHANGE_PERCENT` of the field, and by more than :data:`CHANGE_SIGMAS` standard
errors, mark a change; its moment is found to the sample by which of the two offsets puts
each sample nearer the field's magnitude. A field that changes with *position* (a magnet
standing in the room) does not move the offset persistently and is not reported here:
that is a disturbance (``quality.warnings``), not a change of the sensor's own field.

Parts of the log with the same offset (a magnet attached and taken off again) are one
*configuration*; :func:`field_changes` returns the parts, their configuration and offset.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._validate import as_vectors
from .motion import MotionPairs, _linear, motion_pairs

__all__ = ["FieldChanges", "Part", "field_changes", "block_length", "CHANGE_PERCENT", "CHANGE_SIGMAS"]

#: Smallest offset change reported, in percent of the field's magnitude.
CHANGE_PERCENT = 20.0
#: ... and in standard errors of the two blocks' offsets combined.
CHANGE_SIGMAS = 6.0
#: Fewest consecutive determined blocks that make a part.
MIN_RUN_BLOCKS = 2
#: A block's offset counts only when known to this share of the field (percent).
DETERMINED_PERCENT = 2.0


def block_length(duration: float) -> float:
    """Seconds per block: a twentieth of the log, between 2 and 10 s."""
    return float(min(max(duration / 20.0, 2.0), 10.0))


@dataclasses.dataclass(frozen=True)
class Part:
    """A stretch of the log with one offset: ``start_s``, ``end_s`` (s), ``offset`` (raw
    units, the blocks' median), ``configuration`` (parts with the same offset share it),
    ``turning_s`` (seconds of it in blocks where the body turned enough to measure the offset)."""

    start_s: float
    end_s: float
    offset: tuple[float, float, float]
    configuration: int
    turning_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class FieldChanges:
    """The parts of a log between changes of the sensor's own field (one part: no change)."""

    parts: tuple[Part, ...]
    field_magnitude: float
    units: str = ""

    @property
    def changed(self) -> bool:
        return len(self.parts) > 1

    @property
    def times_s(self) -> tuple[float, ...]:
        """When the field changed, seconds from the log's start."""
        return tuple(part.start_s for part in self.parts[1:])

    def largest_configuration(self) -> int:
        """The configuration the log says most about: the most time spent turning in it
        (a stretch at rest adds length but nothing to fit), then the longest."""
        evidence: dict[int, tuple[float, float]] = {}
        for part in self.parts:
            turning, length = evidence.get(part.configuration, (0.0, 0.0))
            evidence[part.configuration] = (turning + part.turning_s, length + part.end_s - part.start_s)
        return max(evidence, key=evidence.__getitem__)

    def mask(self, time: np.ndarray, configuration: int) -> np.ndarray:
        """Samples of ``configuration``'s parts."""
        inside = np.zeros(len(time), dtype=bool)
        for part in self.parts:
            if part.configuration == configuration:
                inside |= (time >= part.start_s) & (time < part.end_s)
        return inside

    def describe(self) -> str:
        """One sentence: when the field changed, by how much, which part was kept."""
        units = f" {self.units}" if self.units else ""
        moments = []
        for before, after in zip(self.parts, self.parts[1:]):
            step = float(np.linalg.norm(np.subtract(after.offset, before.offset)))
            moments.append(f"at {after.start_s:.1f} s (the offset moved by {step:.3g}{units})")
        kept = self.largest_configuration()
        spans = ", ".join(f"{p.start_s:.1f}–{p.end_s:.1f} s" for p in self.parts if p.configuration == kept)
        return (
            f"the sensor's own field changed {', '.join(moments)}: a magnet or iron moved with the sensor (or a "
            "current near it changed) for part of the log, so its parts were not fitted as one; calibrated on "
            f"{spans} (the configuration it turned longest in) — calibrate again in the configuration it will fly in, "
            "or with the motors' current give --compensate"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "changed": self.changed,
            "times_s": list(self.times_s),
            "parts": [part.to_dict() for part in self.parts],
            "kept_configuration": self.largest_configuration(),
        }


def _block_offsets(
    x: np.ndarray, pairs: MotionPairs, matrix: np.ndarray, time: np.ndarray, length: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each block's start time, offset (raw units) and largest offset standard error."""
    q = pairs.transposed()
    calibrated = x @ matrix.T
    target = calibrated[pairs.second] - np.einsum("prs,ps->pr", q, calibrated[pairs.first])
    design = np.eye(3) - q
    block = np.floor((time[pairs.first] - time[0]) / length).astype(int)
    starts, offsets, errors = [], [], []
    inverse = np.linalg.inv(matrix)
    for number in np.unique(block):
        rows = block == number
        a = design[rows].reshape(-1, 3)
        y = target[rows].reshape(-1)
        information = a.T @ a
        if np.linalg.cond(information) > 1e12:
            continue
        c = np.linalg.solve(information, a.T @ y)
        residual = y - a @ c
        covariance = inverse @ np.linalg.inv(information) @ inverse.T * float(residual @ residual / max(len(y) - 3, 1))
        starts.append(time[0] + number * length)
        offsets.append(inverse @ c)
        errors.append(math.sqrt(max(float(np.max(np.diag(covariance))), 0.0)))
    return np.array(starts), np.array(offsets).reshape(-1, 3), np.array(errors)


def _sorted_by_sphere(
    x: np.ndarray, times: np.ndarray, matrix: np.ndarray, radius: dict, offsets: dict, length: float
) -> list[Part]:
    """The parts, sample by sample: each configuration's offset puts its own samples on the
    sphere of the field's magnitude, the others' off it — which also sorts the stretches in
    which the body did not turn enough to measure an offset. The distance from each sphere is
    averaged over half a block, and parts shorter than that are merged into the one before."""
    names = list(offsets)
    distance = np.array([np.abs(np.linalg.norm((x - offsets[c]) @ matrix.T, axis=1) - radius[c]) for c in names])
    window = max(int(np.searchsorted(times, times[0] + length / 2.0)), 1)
    kernel = np.ones(window) / window
    smoothed = np.array([np.convolve(row, kernel, mode="same") for row in distance])
    label = np.array(names)[np.argmin(smoothed, axis=0)]
    edges = np.flatnonzero(np.diff(label)) + 1
    bounds = [0, *edges.tolist(), len(x)]
    parts: list[Part] = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        start, end = float(times[a]), float(times[b]) if b < len(x) else float(times[-1]) + 1e-9
        configuration = int(label[a])
        if parts and (end - start < length / 2.0 or parts[-1].configuration == configuration):
            parts[-1] = dataclasses.replace(parts[-1], end_s=end)
            continue
        parts.append(Part(start, end, tuple(float(v) for v in offsets[configuration]), configuration))
    merged = [parts[0]]
    for part in parts[1:]:
        if part.configuration == merged[-1].configuration:
            merged[-1] = dataclasses.replace(merged[-1], end_s=part.end_s)
        else:
            merged.append(part)
    return merged


def field_changes(samples: Any, gyroscope: Any, time: Any, *, units: str = "") -> FieldChanges:
    """The parts of a log between changes of the sensor's own field (see the module notes)."""
    x = as_vectors(samples, "samples", min_samples=10)
    rates = as_vectors(gyroscope, "gyroscope")
    times = np.asarray(time, dtype=float)
    pairs = motion_pairs(x, rates, times)
    whole = Part(float(times[0]), float(times[-1]) + 1e-9, (0.0, 0.0, 0.0), 0)
    if len(pairs) < 30:
        return FieldChanges((whole,), float("nan"), units)
    result = _parts(x, times, pairs, pairs, units)
    for _ in range(2):  # refit K on the largest configuration alone, which a change does not bend
        if not result.changed:
            break
        inside = result.mask(times, result.largest_configuration())
        again = _parts(x, times, pairs, pairs.subset(inside[pairs.first] & inside[pairs.second]), units)
        if [p.configuration for p in again.parts] == [p.configuration for p in result.parts]:
            return again
        result = again
    return result


def _parts(x: np.ndarray, times: np.ndarray, pairs: MotionPairs, fitted: MotionPairs, units: str) -> FieldChanges:
    """The parts, for ``K`` fitted on the ``fitted`` pairs."""
    whole = Part(float(times[0]), float(times[-1]) + 1e-9, (0.0, 0.0, 0.0), 0)
    duration = float(times[-1] - times[0])
    matrix, c, _ = _linear(x, fitted)
    offset = np.linalg.solve(matrix, c)
    matrix = matrix / np.abs(np.linalg.det(matrix)) ** (1.0 / 3.0)  # the scale of the raw field
    length = block_length(duration)
    starts, offsets, errors = _block_offsets(x, pairs, matrix, times, length)
    magnitude = float(np.median(np.linalg.norm((x - offset) @ matrix.T, axis=1)))
    determined = errors < DETERMINED_PERCENT / 100.0 * magnitude
    starts, offsets, errors = starts[determined], offsets[determined], errors[determined]
    if len(starts) < 2:
        return FieldChanges((dataclasses.replace(whole, offset=tuple(float(v) for v in offset)),), magnitude, units)
    # Runs of blocks with one offset; a jump between consecutive determined blocks starts a run.
    runs = [[0]]
    for index in range(1, len(starts)):
        step = np.linalg.norm(offsets[index] - offsets[runs[-1][-1]])
        significant = step > CHANGE_PERCENT / 100.0 * magnitude and step > CHANGE_SIGMAS * math.hypot(
            errors[index], errors[runs[-1][-1]]
        )
        if significant:
            runs.append([index])
        else:
            runs[-1].append(index)
    # A run of a single block is an outlier (a jolt, a disturbance passing by), not a configuration.
    kept = [run for run in runs if len(run) >= MIN_RUN_BLOCKS]
    if not kept:
        kept = [max(runs, key=len)]
    runs = [kept[0]]
    for run in kept[1:]:
        step = np.linalg.norm(np.median(offsets[run], axis=0) - np.median(offsets[runs[-1]], axis=0))
        if step > CHANGE_PERCENT / 100.0 * magnitude:
            runs.append(run)
        else:
            runs[-1] = runs[-1] + run
    centres = [np.median(offsets[run], axis=0) for run in runs]
    configuration: list[int] = []
    for centre in centres:  # the same offset again is the same configuration
        same = [
            configuration[k]
            for k in range(len(configuration))
            if np.linalg.norm(centres[k] - centre) <= CHANGE_PERCENT / 100.0 * magnitude
        ]
        configuration.append(same[0] if same else max(configuration, default=-1) + 1)
    if len(set(configuration)) == 1:
        return FieldChanges((dataclasses.replace(whole, offset=tuple(float(v) for v in centres[0])),), magnitude, units)
    offsets_of = {
        c: np.median(np.array([centres[k] for k in range(len(runs)) if configuration[k] == c]), axis=0)
        for c in sorted(set(configuration))
    }
    radius_of = {}
    for c in offsets_of:  # each configuration's radius, from the samples of its own blocks
        inside = np.zeros(len(x), dtype=bool)
        for k, run in enumerate(runs):
            if configuration[k] == c:
                for index in run:
                    inside |= (times >= starts[index]) & (times < starts[index] + length)
        radius_of[c] = float(np.median(np.linalg.norm((x[inside] - offsets_of[c]) @ matrix.T, axis=1)))
    merged = _sorted_by_sphere(x, times, matrix, radius_of, offsets_of, length)
    merged = [
        dataclasses.replace(part, turning_s=float(length * np.sum((starts >= part.start_s) & (starts < part.end_s))))
        for part in merged
    ]
    return FieldChanges(tuple(merged), magnitude, units)
