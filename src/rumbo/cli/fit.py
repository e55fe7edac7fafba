"""``rumbo fit``: calibration parameters from a log of raw samples."""

from __future__ import annotations

import argparse

from ..fit import METHODS, make_calibrator
from ..fit.forms import MATRIX_FORMS
from ..quality import assess
from .common import add_log_arguments, emit_text, json_text, load_logs, parse_field_strength
from .summary import format_calibration, format_quality


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "fit",
        help="fit a calibration to raw magnetometer samples",
        description="Fit hard- and soft-iron calibration parameters to raw magnetometer samples.",
    )
    add_log_arguments(parser, many=True)
    parser.add_argument("--method", choices=METHODS, default="ellipsoid", help="model to fit (default: ellipsoid)")
    parser.add_argument("--matrix", choices=MATRIX_FORMS, default="symmetric", help="form of K (default: symmetric)")
    parser.add_argument(
        "--field-strength",
        metavar="X[UNIT]",
        help="radius of the calibrated field, e.g. 23uT or 0.23gauss (default: 1, normalised)",
    )
    parser.add_argument("--refine", action="store_true", help="refine the algebraic fit geometrically")
    parser.add_argument(
        "--reject", choices=("magneto",), help="drop outliers before fitting (magneto: raw length beyond 2 sigma)"
    )
    parser.add_argument("-o", "--output", metavar="CAL.json", help="write the calibration JSON file here")
    parser.add_argument("--json", action="store_true", help="print the calibration and quality as one JSON object")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    log = load_logs(args.logs, args.columns)
    strength, units = parse_field_strength(args.field_strength, log.magnetometer_units)
    settings = dict(
        matrix=args.matrix,
        field_strength=strength,
        units=units,
        raw_units=log.magnetometer_units,
        refine=args.refine,
    )
    if args.reject:
        settings["outlier_rejection"] = args.reject
    calibrator = make_calibrator(args.method, **settings)
    calibrator.fit(log.magnetometer)
    calibration = calibrator.calibration_
    quality = assess(calibration, log.magnetometer, condition_number=getattr(calibrator, "condition_number_", None))
    document = {**calibration.to_dict(), "quality": quality.to_dict(), "source": log.source}
    if args.output:
        emit_text(json_text(document), args.output, inputs=args.logs)
    if args.json:
        emit_text(json_text(document), None)
    else:
        print(format_calibration(calibration))
        print(format_quality(quality))
        if args.output:
            print(f"written           {args.output}")
    return 0
