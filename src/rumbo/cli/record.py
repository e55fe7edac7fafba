"""``rumbo record``: capture a board's serial stream to a CSV log."""

from __future__ import annotations

import argparse
import sys

from ..io.capture import LINE_FORMATS, CaptureStatus, capture
from .commands import add_command

_ENDINGS = {
    "interrupted": "stopped (Ctrl-C)",
    "disconnected": "the port disconnected",
    "samples": "sample count reached",
    "duration": "duration reached",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "record",
        description=(
            "Read mongoose, uquad or csv lines from a serial port and write t,mx,my,mz[,ax,ay,az],... rows to "
            "a new CSV file, flushed line by line. Ctrl-C ends the recording; every complete line is kept."
        ),
    )
    parser.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0 or COM3")
    parser.add_argument("--baud", type=int, default=115200, help="baud rate (default 115200)")
    parser.add_argument(
        "--format",
        dest="line_format",
        choices=tuple(LINE_FORMATS),
        default="mongoose",
        help="what the board prints (default mongoose)",
    )
    parser.add_argument(
        "-o", "--output", required=True, metavar="SESSION.csv", help="new CSV file (an existing one only with --force)"
    )
    parser.add_argument(
        "--force", action="store_true", help="replace the output file if it exists (refused without it)"
    )
    parser.add_argument("--samples", type=int, help="stop after this many samples")
    parser.add_argument("--duration", type=float, metavar="SECONDS", help="stop after this long")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..assess.coverage import coverage_fraction
    from ..errors import InputError

    if args.samples is not None and args.samples < 1:
        raise InputError(f"--samples must be a positive integer; got {args.samples}")
    interactive = sys.stderr.isatty()

    def show(status: CaptureStatus) -> None:
        if not args.quiet:
            end = "\r" if interactive else "\n"
            print(f"recording: {status.line()}", end=end, file=sys.stderr, flush=True)

    status = capture(
        args.port,
        args.output,
        line_format=args.line_format,
        baud=args.baud,
        max_samples=args.samples,
        duration_s=args.duration,
        progress=show,
        coverage=coverage_fraction,
        replace=args.force,
    )
    if interactive and not args.quiet:
        print(file=sys.stderr)
    print(
        f"recorded {status.samples} samples to {args.output} ({_ENDINGS.get(status.ended_by, status.ended_by)}); "
        f"{status.parse_errors} lines skipped, rough coverage {status.coverage:.0%} (of the raw directions about "
        "their box's centre; rumbo fit counts the calibrated ones)"
    )
    return 0
