"""``rumbo evaluate``: heading, pitch and roll errors of a log against its reference angles."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..pipeline.orient import MotionComparison

from ..errors import InputError
from .commands import add_command
from .common import add_force_argument, check_outputs, emit_text, json_text
from .orientation_options import add_orientation_arguments, log_orientation

DEFAULT_REFERENCE = "yaw=yaw_deg,pitch=pitch_deg,roll=roll_deg"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "evaluate",
        description=(
            "Compute heading, pitch and roll as 'rumbo heading' does and compare them with reference "
            "columns of LOG (by default yaw_deg, pitch_deg, roll_deg, as 'rumbo simulate' writes them): "
            "errors measured - reference wrapped to (-180, 180], with mean, sample std, RMS, max |error| and n. "
            "Yaw is the forward heading, or the on-end heading where |pitch| > 85 deg; it is compared as true "
            "heading when the declination is known, as magnetic heading otherwise. A log with a reference "
            "attitude (a BROAD HDF5 recording's optical reference, or the reference_qw..qz columns 'rumbo apply' "
            "writes of it) is compared with that attitude's ZYX angles, and its orientation errors are given as "
            "BROAD gives them (heading error 2 atan|z/w| and inclination error 2 acos sqrt(w^2 + z^2) of "
            "q_est * q_ref^-1, RMS, with the constant heading offset between the reference's frame and magnetic "
            "north removed) for the filter and for none, on the raw and the calibrated field."
        ),
    )
    add_orientation_arguments(parser)
    parser.add_argument(
        "--reference",
        metavar="ANGLE=COL,...",
        default=DEFAULT_REFERENCE,
        help=f"reference columns for yaw, pitch, roll (default {DEFAULT_REFERENCE}); missing ones are skipped",
    )
    parser.add_argument(
        "--remove-bias", action="store_true", help="subtract each angle's mean error (the seed's suggestion)"
    )
    parser.add_argument("--json", action="store_true", help="print the statistics as JSON")
    parser.add_argument(
        "-o", "--output", metavar="OUT", default="-", help="write the table (or JSON) here (default: stdout)"
    )
    add_force_argument(parser)
    parser.set_defaults(run=run)


def _reference_columns(text: str) -> dict[str, str]:
    mapping = {}
    for item in text.split(","):
        angle, sep, column = item.partition("=")
        angle = angle.strip().lower()
        if not sep or angle not in ("yaw", "pitch", "roll") or not column.strip():
            raise InputError(f"--reference takes yaw=COL,pitch=COL,roll=COL; got {item!r}")
        mapping[angle] = column.strip()
    return mapping


def run(args: argparse.Namespace) -> int:
    from ..assess.angle_errors import angle_error_stats
    from ..assess.reference import reference_angles
    from ..assess.world_field import world_field
    from ..pipeline.orient import compare_in_motion

    wanted = _reference_columns(args.reference)
    check_outputs(args, [args.output], inputs=[args.log, args.calibration])
    oriented, settings, note, inputs = log_orientation(args)
    result, log = oriented.orientation, oriented.log
    extra = {name.lower(): values for name, values in log.extra.items()}
    reference = log.reference_attitude
    if (
        args.reference == DEFAULT_REFERENCE
        and not any(column in extra for column in wanted.values())
        and reference is not None
    ):
        extra.update({f"reference_{name}": values for name, values in reference_angles(log).items()})
        wanted = {angle: f"reference_{angle}_deg" for angle in ("yaw", "pitch", "roll")}
    measured = {"yaw": result.yaw_deg(), "pitch": result.pitch_deg, "roll": result.roll_deg}
    table = {}
    for angle, column in wanted.items():
        if column.lower() in extra:
            if not np.isfinite(measured[angle]).any():
                raise InputError(
                    f"no sample of {args.log} has a defined {angle} (see the warning above; check --gravity and the calibrations)"
                )
            table[angle] = angle_error_stats(extra[column.lower()], measured[angle], remove_bias=args.remove_bias)
    if not table:
        raise InputError(
            f"{args.log} has none of the reference columns {', '.join(wanted.values())}; name them with --reference"
        )
    on_end = int(np.count_nonzero(np.isfinite(result.on_end_heading_deg)))
    world = None
    if reference is not None:  # the field in the reference's world frame: raw beside calibrated
        world = {
            "raw": world_field(log.magnetometer, reference),
            "calibrated": world_field(oriented.magnetometer, reference),
        }
        motion = compare_in_motion(log, settings, align=True)
        _check_dip(args, log, oriented.magnetometer, reference)
    if args.json:
        document = {
            "declination_deg": result.declination_deg,
            "note": note,
            "on_end_samples": on_end,
            "angles": {angle: stats.to_dict() for angle, stats in table.items()},
        }
        if world is not None:
            document["world_field"] = {name: value.to_dict() for name, value in world.items()}
            document["orientation_errors"] = motion.to_dict()
        emit_text(json_text(document), args.output, inputs=inputs, force=args.force)
        return 0
    lines = [f"{'angle':<7}{'n':>6}{'mean':>10}{'std':>10}{'rms':>10}{'max|e|':>10}{'undefined':>11}   (degrees)"]
    for angle, stats in table.items():
        lines.append(
            f"{angle:<7}{stats.n:>6}{stats.mean_deg:>10.2f}{stats.std_deg:>10.2f}{stats.rms_deg:>10.2f}"
            f"{stats.max_abs_deg:>10.2f}{stats.n_undefined:>11}"
        )
    lines.append(f"{note}; errors are measured - reference, wrapped to (-180, 180]")
    if on_end:
        lines.append(
            f"{on_end} samples stand on end (|pitch| > 85 deg): yaw is their on-end heading, roll is undefined"
        )
    if args.remove_bias:
        lines.append("bias removed: rms and max|e| are after subtracting each mean")
    if world is not None:
        lines += [
            "",
            f"{'field':<12}{'n':>7}{'heading spread':>16}{'dip':>9}{'dip spread':>12}   (degrees, in the reference's world frame)",
        ]
        for name, value in world.items():
            lines.append(
                f"{name:<12}{value.n_samples:>7}{value.heading_spread_deg:>16.2f}{value.dip_deg:>9.2f}{value.dip_spread_deg:>12.2f}"
            )
        lines.append(
            "a perfect calibration of an undisturbed field has no spread: the field is one vector in the world"
        )
        lines += ["", *_motion_lines(motion), *_alignment_lines(motion)]
    emit_text("\n".join(lines) + "\n", args.output, inputs=inputs, force=args.force)
    return 0


def _check_dip(args: argparse.Namespace, log, field: np.ndarray, reference: np.ndarray) -> None:
    """With --location: the calibrated field's dip in the reference's world against the World
    Magnetic Model's, warned of (naming the convention that fits) when more than 10 deg off."""
    from ..conventions import ReferenceConvention, reference_from_frd_ned
    from ..io.reference import DIP_LIMIT_DEG, check_reference_convention
    from .earth_field import location_field

    used = log.metadata.get("reference_convention")
    wmm = location_field(args) if getattr(args, "location", None) is not None else None
    if wmm is None or used is None:
        return
    convention = ReferenceConvention.parse(used)
    fitting, scores = check_reference_convention(
        log,
        convention,
        raw=reference_from_frd_ned(reference, convention),
        field=field,
        expected_dip_deg=wmm.inclination_deg,
        warn=False,
    )
    mine = next((score for score in scores if score.convention == convention), None)
    if mine is None or not abs(mine.dip_error_deg) > DIP_LIMIT_DEG:
        return
    advice = (
        f"read as {fitting.label()} it fits: give --reference-convention {fitting.label()}"
        if fitting is not None and fitting != convention
        else "no common convention fits it: check the reference columns, and the calibration"
    )
    print(
        f"rumbo: warning: {log.source or 'the log'}: the calibrated field's dip in the reference's world is "
        f"{mine.dip_error_deg:.1f} deg (median) off the World Magnetic Model's ({wmm.inclination_deg:.1f} deg) with the "
        f"reference read as {convention.label()}; {advice}",
        file=sys.stderr,
    )


def _alignment_lines(motion: MotionComparison) -> list[str]:
    a = motion.alignment
    if a is None:
        return []
    lines = [
        f"aligned: the reference turned by the constant world and body rotations that best fit {motion.method} "
        f"calibrated ({a.n} samples, {a.n_rejected} left out as outliers, residual {a.residual_rms_deg:.2f} deg rms): "
        f"world {a.world_angle_deg:.2f} deg (heading {a.world_heading_deg:.2f}, tilt {a.world_tilt_deg:.2f}), "
        f"body {a.body_angle_deg:.2f} deg"
    ]
    if not a.identifiable:
        lines.append(
            "the motion turned about one axis only: the split of the alignment between world and body is arbitrary"
        )
    if a.world_tilt_deg > 20.0 or a.body_angle_deg > 20.0:
        lines.append(
            "a large constant turn: the reference is probably in another convention (see --reference-convention); "
            "the aligned errors hold either way"
        )
    return lines


def _motion_lines(motion: MotionComparison) -> list[str]:
    aligned = motion.aligned_errors
    lines = [
        f"{'filter':<8}{'field':<12}{'n':>7}{'heading rms':>13}{'max':>8}{'offset':>9}{'inclination rms':>17}{'max':>8}"
        + (f"{'aligned: heading':>18}{'inclination':>13}" if aligned is not None else "")
        + "   (degrees, BROAD's errors against the reference orientation)"
    ]
    for name, fields in motion.errors.items():
        for field, e in fields.items():
            line = (
                f"{name:<8}{field:<12}{e.n:>7}{e.heading_rms_deg:>13.2f}{e.heading_max_deg:>8.2f}"
                f"{e.heading_offset_deg:>9.2f}{e.inclination_rms_deg:>17.2f}{e.inclination_max_deg:>8.2f}"
            )
            if aligned is not None:
                line += (
                    f"{aligned[name][field].heading_rms_deg:>18.2f}{aligned[name][field].inclination_rms_deg:>13.2f}"
                )
            lines.append(line)
    lines.append(
        "heading errors after removing each row's offset (the reference frame's turn from magnetic north); "
        "none: each sample's accelerometer and magnetometer alone"
    )
    return lines
