"""``rumbo apply``: calibrate a log with a saved calibration."""

from __future__ import annotations

import argparse

from ..io import format_delimited
from ..io.log import signal_columns
from ..model import Calibration
from .common import add_log_arguments, emit_text, read_log_of
from .compensation import calibrated_field


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "apply",
        help="calibrate the samples of a log with a calibration file",
        description=(
            "Apply CAL.json to LOG; writes mx,my,mz calibrated, the log's other signals (gx..gz in rad/s, "
            "the attitude as quaternion columns, position, current, throttle) and other numeric columns unchanged. "
            "A calibration with a motors' field (rumbo fit --compensate) removes it with the log's current or "
            "throttle, which the log must have."
        ),
    )
    parser.add_argument("calibration", metavar="CAL.json", help="calibration written by 'rumbo fit -o'")
    add_log_arguments(parser)
    parser.add_argument("-o", "--output", metavar="OUT.csv", default="-", help="output CSV (default: stdout)")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    calibration = Calibration.load(args.calibration)
    log = read_log_of(args, args.log)
    calibrated = calibrated_field(log, calibration)
    columns = {}
    if log.time is not None:
        columns["t"] = log.time
    columns.update({"mx": calibrated[:, 0], "my": calibrated[:, 1], "mz": calibrated[:, 2]})
    if log.accelerometer is not None:
        columns.update({"ax": log.accelerometer[:, 0], "ay": log.accelerometer[:, 1], "az": log.accelerometer[:, 2]})
    columns.update(signal_columns(log))
    columns.update(log.extra)
    emit_text(format_delimited(columns), args.output, inputs=[args.log, args.calibration])
    return 0
