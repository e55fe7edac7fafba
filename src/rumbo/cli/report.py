"""``rumbo report``: one self-contained HTML page judging a calibration."""

from __future__ import annotations

import argparse
import shlex

from ..assess.reference import reference_angles, with_reference_angles
from ..io import SensorLog, in_units_of
from ..model import Calibration
from ..pipeline import OrientationSettings, calibrate, compare_in_motion, judge
from ..report import build_report
from .commands import add_command
from .common import (
    add_force_argument,
    add_log_arguments,
    check_outputs,
    load_calibration,
    print_notes,
    read_log_of,
    read_logs,
)
from .fit import add_fit_options, add_strict_argument, settings_of, verdict_status
from .orientation_options import add_filter_arguments
from .progress import ProgressBar


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "report",
        description=(
            "Judge a calibration on LOG and write one self-contained HTML file (images embedded, "
            "nothing fetched from the network). Without --calibration, LOG is fitted first, with the options "
            "of 'rumbo fit'."
        ),
    )
    add_log_arguments(parser, many=True)
    parser.add_argument("--calibration", metavar="CAL.json", help="calibration to judge (default: fit LOG)")
    add_fit_options(parser)
    parser.add_argument(
        "--reference",
        metavar="REF.csv",
        help="recording with the true attitude (yaw_deg, pitch_deg, roll_deg columns, or a reference orientation "
        "such as a BROAD recording's): heading and per-pose errors (default: LOG itself when it has a reference "
        "orientation)",
    )
    parser.add_argument(
        "--reference-columns", metavar="ROLE=COL,...", help="column mapping of the reference recording (as --columns)"
    )
    parser.add_argument(
        "--declination-deg",
        type=float,
        default=0.0,
        metavar="DEG",
        help="east-positive declination added to the measured heading before comparing it with the reference (default 0)",
    )
    parser.add_argument(
        "--reference-orientation",
        action="store_true",
        help="compare the heading in motion with LOG's own reference orientation (BROAD's optical reference, or "
        "reference_qw..qz columns): BROAD's errors of the fused and the per-sample heading, raw and calibrated, "
        "and the heading error over time",
    )
    add_filter_arguments(parser)
    parser.add_argument(
        "--gravity", type=float, metavar="G", help="size of 1 g in accelerometer units (default: from the log)"
    )
    parser.add_argument("--title", default="rumbo calibration report", help="title of the page")
    parser.add_argument(
        "-o", "--output", metavar="REPORT.html", default="report.html", help="output file (default: report.html)"
    )
    add_force_argument(parser)
    add_strict_argument(parser)
    parser.set_defaults(run=run)


def _reference(reference: SensorLog | None, log: SensorLog, calibration: Calibration) -> tuple[SensorLog | None, str]:
    """The reference recording with yaw/pitch/roll columns, in the calibration's raw unit (LOG
    itself when no --reference is given and it has a reference orientation), and a note."""
    if reference is None:
        if reference_angles(log) is None:
            return None, ""
        reference = log
    reference, note = with_reference_angles(reference)
    reference, converted = in_units_of(reference, calibration.raw_units, calibration.raw_sensitivity)
    return reference, "; ".join(part for part in (note, converted) if part)


def run(args: argparse.Namespace) -> int:
    inputs = [*args.logs, *(p for p in (args.calibration, args.reference) if p)]
    check_outputs(args, [args.output], inputs=inputs)
    with ProgressBar("rumbo report", quiet=args.quiet) as bar:
        bar(0, 0, "reading")
        settings = None if args.calibration else settings_of(args)
        log = read_logs(args, args.logs).log
        reference = None
        if args.reference:
            reference = read_log_of(args, args.reference, columns_text=args.reference_columns, selection=False)
        bar(0, 0, "fitting" if args.calibration is None else "assessing")
        if args.calibration:
            result = judge(log, load_calibration(args.calibration))
        else:
            result = calibrate(log, settings)
        reference, note = _reference(reference, log, result.calibration)
        print_notes(args, [note])
        motion = None
        if args.reference_orientation:
            bar(0, 0, "orientation in motion")
            motion = compare_in_motion(
                log,
                OrientationSettings(result.calibration, filter=args.filter, causal=args.causal, gravity=args.gravity),
            )
        report = build_report(
            log,
            result,
            reference=reference,
            declination_deg=args.declination_deg,
            motion=motion,
            command=shlex.join(getattr(args, "command_line", ["rumbo", "report", *args.logs])),
            title=args.title,
            progress=bar,
        )
        report.save(args.output)
    print_notes(args, result.notes)
    print(f"verdict           {report.quality.verdict}")
    print(f"written           {args.output}")
    return verdict_status(args, report.quality.verdict)
