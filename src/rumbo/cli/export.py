"""``rumbo export``: a calibration file in the form an autopilot or firmware loads."""

from __future__ import annotations

import argparse
import inspect
import json

from .commands import add_command
from .common import add_force_argument, check_outputs, emit_text, print_notes

_TARGETS = {"ardupilot": "ArduPilot", "px4": "PX4", "nxp": "NXP"}
#: Export formats (rumbo.export.EXPORTERS, named here so that the parser imports no exporter).
_FORMATS = ("json", "c-header", "ardupilot", "px4", "matlab", "nxp", "uquad")
#: A deviation card's formats (rumbo.export.deviation_card.CARD_EXPORTERS).
_CARD_FORMATS = ("text", "csv", "json")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "export",
        description=(
            "Convert CAL.json (from 'rumbo fit -o') to: json, c-header, ardupilot (COMPASS_* parameters), "
            "px4 (CAL_MAGn_* parameters), matlab (magcal's A, b, expmfs), nxp (V, invW, B; MotionCal's packet), "
            "uquad (imu_calib.txt block). ardupilot, px4 and nxp need the raw samples in a field unit or counts of a "
            "stated size (rumbo fit --units counts:0.15uT). See docs/io.md for each target's formula. A deviation "
            "card (from 'rumbo fit --method deviation -o') exports to text, csv or json."
        ),
    )
    parser.add_argument(
        "calibration", metavar="CAL.json", help="calibration (or deviation card) written by 'rumbo fit -o'"
    )
    parser.add_argument(
        "--format",
        dest="export_format",
        required=True,
        choices=tuple(dict.fromkeys([*_FORMATS, *_CARD_FORMATS])),
        help="target format (a deviation card: text, csv or json)",
    )
    parser.add_argument(
        "--instance",
        type=int,
        help="compass number in the target's own numbering: ArduPilot 1-3 (default 1), PX4 0-3 (default 0)",
    )
    parser.add_argument(
        "--name",
        help="c-header: the calibration's C name (letters and digits; its macros, include guard and Fusion symbols "
        "follow it), so that several headers can be included together (default rumboCalibration, "
        "rumboAccelerometerCalibration for an accelerometer)",
    )
    parser.add_argument("-o", "--output", metavar="FILE", default="-", help="output file (default: stdout)")
    add_force_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..errors import FileFormatError, InputError
    from ..export import EXPORTERS, SYMMETRIC_ONLY, export
    from ..export._common import symmetric_part
    from ..export.deviation_card import is_card
    from ..export.uquad import BLOCKS
    from ..io.atomic import read_text
    from ..model import Calibration
    from ..pipeline.calibrate import check_document

    check_outputs(args, [args.output], inputs=[args.calibration])
    text = read_text(args.calibration, what="calibration file")
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"calibration is not valid JSON ({exc.msg} at line {exc.lineno})") from None
    if is_card(document):
        return _export_card(args, document)
    if args.export_format not in EXPORTERS:
        raise InputError(f"--format {args.export_format} is for deviation cards; {args.calibration} is a calibration")
    calibration = Calibration.from_dict(document)
    check_document(calibration, document)
    exporter = EXPORTERS[args.export_format]
    options = {}
    for option, value in (("instance", args.instance), ("name", args.name)):
        if value is not None:
            if option not in inspect.signature(exporter).parameters:
                takers = [
                    name for name, function in EXPORTERS.items() if option in inspect.signature(function).parameters
                ]
                raise InputError(
                    f"--{option} applies to the {' and '.join(takers)} format{'s' if len(takers) > 1 else ''}, "
                    f"not {args.export_format}"
                )
            options[option] = value
    text = export(calibration, args.export_format, **options)
    emit_text(text, args.output, inputs=[args.calibration], force=args.force)
    if args.export_format == "uquad":
        block = BLOCKS.get(calibration.sensor, "third")
        print_notes(args, [f"this is the {block} block of uQuad's imu_calib.txt ({calibration.sensor})"])
    if args.export_format in SYMMETRIC_ONLY:
        _, discarded = symmetric_part(calibration, _TARGETS[args.export_format])
        if discarded.angle_deg >= 0.005:  # below what the note prints (2 decimals) there is nothing to say
            print_notes(args, [discarded.message(_TARGETS[args.export_format])])
    return 0


def _export_card(args: argparse.Namespace, document: dict) -> int:
    """A deviation card as a text table, CSV or JSON."""
    from ..errors import InputError
    from ..export.deviation_card import CARD_EXPORTERS

    if args.export_format not in CARD_EXPORTERS:
        raise InputError(
            f"{args.calibration} is a deviation card: it exports to {', '.join(CARD_EXPORTERS)}, not "
            f"{args.export_format} (a card corrects headings; firmware formats hold a calibration)"
        )
    if args.instance is not None:
        raise InputError("--instance applies to the ardupilot and px4 formats, not to a deviation card")
    emit_text(CARD_EXPORTERS[args.export_format](document), args.output, inputs=[args.calibration], force=args.force)
    return 0
