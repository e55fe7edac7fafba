"""``rumbo export``: a calibration file in the form an autopilot or firmware loads."""

from __future__ import annotations

import argparse
import inspect
import sys

from ..errors import InputError
from ..export import EXPORTERS, SYMMETRIC_ONLY, export
from ..export._common import symmetric_part
from ..model import Calibration
from .commands import add_command
from .common import emit_text

_TARGETS = {"ardupilot": "ArduPilot", "px4": "PX4", "nxp": "NXP"}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "export",
        description=(
            "Convert CAL.json (from 'rumbo fit -o') to: json, c-header, ardupilot (COMPASS_* parameters), "
            "px4 (CAL_MAGn_* parameters), matlab (magcal's A, b, expmfs), nxp (V, invW, B; MotionCal's packet), "
            "uquad (imu_calib.txt magnetometer block). See docs/io.md for each target's formula."
        ),
    )
    parser.add_argument("calibration", metavar="CAL.json", help="calibration written by 'rumbo fit -o'")
    parser.add_argument("--format", dest="export_format", required=True, choices=tuple(EXPORTERS), help="target format")
    parser.add_argument(
        "--instance",
        type=int,
        help="compass number in the target's own numbering: ArduPilot 1-3 (default 1), PX4 0-3 (default 0)",
    )
    parser.add_argument("-o", "--output", metavar="FILE", default="-", help="output file (default: stdout)")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    calibration = Calibration.load(args.calibration)
    exporter = EXPORTERS[args.export_format]
    options = {}
    if args.instance is not None:
        if "instance" not in inspect.signature(exporter).parameters:
            raise InputError(f"--instance applies to the ardupilot and px4 formats, not {args.export_format}")
        options["instance"] = args.instance
    text = export(calibration, args.export_format, **options)
    emit_text(text, args.output, inputs=[args.calibration])
    if args.export_format in SYMMETRIC_ONLY:
        _, discarded = symmetric_part(calibration, _TARGETS[args.export_format])
        if discarded.angle_deg >= 0.005:  # below what the note prints (2 decimals) there is nothing to say
            print(f"rumbo: note: {discarded.message(_TARGETS[args.export_format])}", file=sys.stderr)
    return 0
