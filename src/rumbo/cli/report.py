"""``rumbo report``: one self-contained HTML page judging a calibration."""

from __future__ import annotations

import argparse
import shlex

from ..assess.in_motion import compare_in_motion
from ..io.atomic import check_not_input
from ..model import Calibration
from ..pipeline import calibrate, judge
from ..report import build_report
from .common import add_log_arguments, read_log_of, read_logs
from .filter_options import add_filter_arguments, filter_of
from .fit import add_fit_options, settings_of
from .progress import ProgressBar, add_quiet_argument


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "report",
        help="write an HTML report: parameters, quality numbers with verdicts, plots, exports",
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
        help="recording with the true attitude (yaw_deg, pitch_deg, roll_deg columns): heading and per-pose errors",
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
    add_quiet_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    inputs = [*args.logs, *(p for p in (args.calibration, args.reference) if p)]
    check_not_input(args.output, inputs)
    with ProgressBar("rumbo report", quiet=args.quiet) as bar:
        bar(0, 0, "reading")
        settings = None if args.calibration else settings_of(args)
        log = read_logs(args, args.logs).log
        reference = read_log_of(args, args.reference, columns_text=args.reference_columns) if args.reference else None
        bar(0, 0, "fitting" if args.calibration is None else "assessing")
        if args.calibration:
            result = judge(log, Calibration.load(args.calibration))
        else:
            result = calibrate(log, settings)
        motion = None
        if args.reference_orientation:
            bar(0, 0, "orientation in motion")
            motion = compare_in_motion(
                log, result.calibration, method=filter_of(args, log), gravity=args.gravity, causal=args.causal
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
    print(f"verdict           {report.quality.verdict}")
    print(f"written           {args.output}")
    return 0
