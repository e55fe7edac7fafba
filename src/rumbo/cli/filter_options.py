"""``--filter`` and ``--causal`` of ``rumbo heading``, ``evaluate`` and ``report``: which orientation
estimator runs (:mod:`rumbo.orientation.fused`, or the per-sample heading), and running it on a log."""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np

from ..assess.in_motion import default_filter, log_estimate, log_gravity
from ..errors import InputError
from ..io import SensorLog
from ..orientation.fused.sampling import sampling
from ..orientation.per_sample import Orientation

__all__ = ["add_filter_arguments", "filter_of", "fused_orientation"]


def add_filter_arguments(parser: argparse.ArgumentParser) -> None:
    """--filter vqf|fusion|none and --causal."""
    parser.add_argument(
        "--filter",
        choices=("vqf", "fusion", "none"),
        help="fuse the gyroscope: vqf (VQF, offline), fusion (x-io's Fusion AHRS, causal) or none (each sample's "
        "accelerometer and magnetometer alone, right only at rest); default vqf when the log has a gyroscope and "
        "sample times, none otherwise (vqf and fusion need pip install 'rumbo[fusion]')",
    )
    parser.add_argument(
        "--causal", action="store_true", help="with --filter vqf: VQF sample by sample, as a vehicle computes it"
    )


def filter_of(args: argparse.Namespace, log: SensorLog) -> str:
    """The --filter asked for, or the default for this log (:func:`rumbo.assess.in_motion.default_filter`)."""
    method = args.filter or default_filter(log)
    if args.causal and method != "vqf":
        raise InputError("--causal applies to --filter vqf (fusion is always causal, none has no memory)")
    return method


def fused_orientation(
    args: argparse.Namespace,
    log: SensorLog,
    accelerometer: np.ndarray,
    magnetometer: np.ndarray,
    method: str,
    declination_deg: float | None,
) -> Orientation:
    """The fused orientation of ``log`` with its calibrated ``magnetometer`` (notes printed on stderr)."""
    gravity, note = log_gravity(dataclasses.replace(log, accelerometer=accelerometer), args.gravity)
    notes = [note] if note else []
    if log.time is not None:
        notes += sampling(len(log), time=log.time).notes
    for text in notes:
        print(f"rumbo: note: {text}", file=sys.stderr)
    return log_estimate(
        log,
        magnetometer,
        method=method,
        accelerometer=accelerometer,
        gravity=gravity,
        causal=args.causal,
        declination_deg=declination_deg,
    )
