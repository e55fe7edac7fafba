"""The parts of ``rumbo fit`` that use what is known besides the raw samples: poses
(``--method orientations``, ``--align poses LOG2``) and gravity (``--align gravity``)."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..errors import InputError
from ..fit.alignment import Alignment, align_to_gravity, align_to_poses
from ..fit.orientations import OrientationCalibrator
from ..geomag import GeomagneticField
from ..io import SensorLog, read_log
from ..model import Calibration
from .common import log_options, parse_columns

__all__ = ["POSE_COLUMNS", "poses_of", "fit_orientations", "align", "format_orientations", "format_alignment"]

#: Columns that carry the known attitude of each row (ZYX, body FRD relative to NED).
POSE_COLUMNS = ("yaw_deg", "pitch_deg", "roll_deg")


def poses_of(log: SensorLog) -> np.ndarray:
    """The (N, 3) yaw, pitch, roll columns of ``log``, or a clear error."""
    missing = [name for name in POSE_COLUMNS if name not in log.extra]
    if missing:
        raise InputError(
            f"{log.source} has no numeric {', '.join(missing)} column: known orientations need the attitude of "
            "every row in yaw_deg,pitch_deg,roll_deg (ZYX degrees, body FRD relative to NED); a column with an "
            "empty or non-numeric cell is not read as numbers"
        )
    return np.column_stack([log.extra[name] for name in POSE_COLUMNS])


def _required_field(field_vector: np.ndarray | None, what: str) -> np.ndarray:
    if field_vector is None:
        raise InputError(
            f"{what} needs the Earth's field: give --field N,E,D (in --field-units) or --location LAT,LON --date YYYY-MM-DD"
        )
    return field_vector


def fit_orientations(args: argparse.Namespace, field_vector: np.ndarray | None):
    """``--method orientations``: returns (calibrator, samples, summary dict, source)."""
    reference = _required_field(field_vector, "--method orientations")
    columns = parse_columns(args.columns)
    logs = [read_log(path, columns, **log_options(args)) for path in args.logs]
    samples = np.vstack([log.magnetometer for log in logs])
    poses = np.vstack([poses_of(log) for log in logs])
    calibrator = OrientationCalibrator(
        field_ned=reference,
        units=args.units,
        raw_units=logs[0].magnetometer_units,
        estimate_heading_offset=args.heading_offset,
    ).fit(samples, poses)
    summary: dict[str, Any] = {
        "field_ned": reference.tolist(),
        "field_error": calibrator.field_error_.to_dict(),
        "n_poses": calibrator.n_poses_,
        "heading_offset_deg": calibrator.heading_offset_deg_ if args.heading_offset else None,
        "heading_offset_std_deg": calibrator.heading_offset_std_deg_ if args.heading_offset else None,
        "downweighted_rows": int(np.count_nonzero(calibrator.weights_ < 0.5)),
    }
    return calibrator, samples, summary, ", ".join(log.source for log in logs)


def align(
    args: argparse.Namespace,
    log: SensorLog,
    calibration: Calibration,
    field_vector: np.ndarray | None,
    wmm: GeomagneticField | None,
) -> Alignment:
    """``--align gravity`` or ``--align poses LOG2`` applied to ``calibration``."""
    mode, rest = args.align[0], args.align[1:]
    if mode == "gravity":
        if rest:
            raise InputError(f"--align gravity takes no file; got {' '.join(rest)}")
        if log.accelerometer is None:
            raise InputError(
                f"{log.source} has no accelerometer columns: --align gravity needs ax,ay,az recorded with the "
                "magnetometer (or map them with --columns)"
            )
        inclination = None
        if wmm is not None:
            inclination = wmm.inclination_deg
        elif field_vector is not None:
            inclination = float(np.degrees(np.arctan2(field_vector[2], np.hypot(field_vector[0], field_vector[1]))))
        accelerometer_calibration = None
        if args.accelerometer_calibration:
            accelerometer_calibration = Calibration.load(args.accelerometer_calibration)
            if accelerometer_calibration.sensor != "accelerometer":
                raise InputError(f"{args.accelerometer_calibration} is a {accelerometer_calibration.sensor} calibration, not an accelerometer's")
        return align_to_gravity(
            calibration,
            log.magnetometer,
            log.accelerometer,
            inclination_deg=inclination,
            accelerometer_calibration=accelerometer_calibration,
            time=log.time,
            max_rate_dps=args.max_rate_dps if args.max_rate_dps > 0 else None,
        )
    if mode == "poses":
        if len(rest) != 1:
            raise InputError("--align poses takes one log of known poses: --align poses LOG2")
        reference = _required_field(field_vector, "--align poses")
        poses_log = read_log(rest[0], parse_columns(args.columns), **log_options(args))
        return align_to_poses(calibration, poses_log.magnetometer, poses_of(poses_log), reference, units=args.units)
    raise InputError(f"--align must be 'gravity' or 'poses LOG2'; got {mode!r}")


def format_orientations(summary: dict[str, Any], units: str) -> str:
    """The seed's field-error numbers and the heading offset, for the terminal."""
    error = summary["field_error"]
    lines = [
        f"poses             {summary['n_poses']} distinct"
        + (f", {summary['downweighted_rows']} rows down-weighted as outliers" if summary["downweighted_rows"] else ""),
        f"field error       mean {error['mean']:+.2e} {units}, std {error['std']:.3g} {units}   (the seed's numbers)",
        f"angle error       {error['angle_rms_deg']:.2f} deg RMS, {error['angle_max_deg']:.2f} deg max "
        "(calibrated vs expected field)",
    ]
    if summary["heading_offset_deg"] is not None:
        lines.append(
            f"heading offset    {summary['heading_offset_deg']:+.2f} ± {summary['heading_offset_std_deg']:.2f} deg "
            "(true yaw = stated yaw + offset)"
        )
    return "\n".join(lines)


def format_alignment(alignment: dict[str, Any]) -> str:
    """The rotation found, its uncertainty and (for gravity) the dip."""
    axis = ", ".join(f"{value:+.3f}" for value in alignment["axis"])
    lines = [
        f"alignment         {alignment['method']}: rotated {alignment['angle_deg']:.2f} deg about ({axis}), "
        f"± {alignment['worst_uncertainty_deg']:.2g} deg on its weakest axis",
    ]
    if alignment["method"] == "gravity":
        source = "held at the reference field's inclination" if alignment["dip_source"] == "given" else "fitted"
        lines += [
            f"dip               {alignment['dip_deg']:+.2f} deg, spread {alignment['dip_std_deg']:.2f} deg over "
            f"{alignment['n_used']} of {alignment['n_samples']} samples (quasi-static; {source})",
            f"tilt spread       {alignment['tilt_spread_deg']:.1f} deg RMS of the static down directions",
            "quasi-static      |a| within 5% of g, "
            + (f"turning slower than {alignment['rate_limit_dps']:g} deg/s" if alignment["rate_limit_dps"]
               else "turn rate not checked (no time column, or --max-rate-dps 0)"),
        ]  # fmt: skip
    else:
        lines.append(
            f"poses fit         {alignment['n_used']} rows, {alignment['residual_rms_deg']:.2f} deg RMS direction residual, "
            f"scale {alignment['scale']:.5g}"
        )
    return "\n".join(lines)
