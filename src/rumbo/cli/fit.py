"""``rumbo fit``: calibration parameters from a log of raw samples."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from ..errors import InputError
from ..fit import METHODS, make_calibrator
from ..fit.alignment import check_accelerometer
from ..fit.forms import MATRIX_FORMS
from ..quality import assess, with_numbers_of
from .common import add_log_arguments, emit_text, json_text, load_logs, log_options, parse_field_strength
from .fit_stream import stream_logs, streamable
from .fit_trust import add_trust_arguments, field_magnitude, fit_and_assess, format_trust
from .known import align, fit_orientations, format_alignment, format_orientations
from .progress import add_quiet_argument
from .reference import add_reference_arguments, reference_field
from .summary import format_calibration, format_quality, format_sphere

SENSORS = ("magnetometer", "accelerometer")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "fit",
        help="fit a calibration to raw magnetometer (or accelerometer) samples",
        description=(
            "Fit hard- and soft-iron calibration parameters to raw magnetometer samples: an ellipsoid "
            "(the seed's second method), optionally aligned to the body by gravity or known poses, or "
            "a full K from known orientations (the seed's first method). --sensor accelerometer fits "
            "the accelerometer's gravity sphere with the same model."
        ),
    )
    add_log_arguments(parser, many=True)
    parser.add_argument(
        "--method", choices=METHODS + ("auto", "orientations"), default="ellipsoid",
        help="model to fit (default: ellipsoid; auto: the richest model the data determine, and why); "
        "orientations needs yaw_deg,pitch_deg,roll_deg columns",
    )  # fmt: skip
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
    parser.add_argument("--sensor", choices=SENSORS, default="magnetometer", help="which sensor to calibrate")
    add_reference_arguments(parser)
    parser.add_argument(
        "--field-units", dest="units", default="uT", metavar="UNIT",
        help="unit of --field and of the output when the field is known (default uT; also nT, gauss, ...)",
    )  # fmt: skip
    parser.add_argument(
        "--heading-offset", action="store_true",
        help="orientations: also estimate a yaw offset common to all poses (table aligned to a rough landmark)",
    )  # fmt: skip
    parser.add_argument(
        "--align", nargs="+", metavar="MODE",
        help="align the ellipsoid to the body: 'gravity' (needs ax,ay,az) or 'poses LOG2' (a log of known poses); "
        "give it after LOG",
    )  # fmt: skip
    parser.add_argument(
        "--accelerometer-calibration", metavar="ACAL.json",
        help="with --align gravity: calibrate the accelerometer first (from 'rumbo fit --sensor accelerometer')",
    )  # fmt: skip
    parser.add_argument(
        "--max-rate-dps", type=float, default=10.0, metavar="DPS",
        help="with --align gravity and a time column: quasi-static samples turn slower than this (default 10; "
        "0 to keep every sample whose |a| is near 1 g, e.g. for logs of separate static poses)",
    )  # fmt: skip
    add_trust_arguments(parser)
    parser.add_argument("-o", "--output", metavar="CAL.json", help="write the calibration JSON file here")
    parser.add_argument("--json", action="store_true", help="print the calibration and quality as one JSON object")
    add_quiet_argument(parser)
    parser.set_defaults(run=run)


def _check_combinations(args: argparse.Namespace) -> None:
    if args.sensor == "accelerometer" and (args.method == "orientations" or args.align or args.field or args.location):
        raise InputError(
            "--sensor accelerometer fits gravity's sphere: it takes no --method orientations, --align or magnetic field"
        )
    if args.align and args.align[0] == "poses" and args.field_strength:
        raise InputError("with --align poses the field strength comes from --field or --location; drop --field-strength")
    if args.method == "orientations" and args.align:
        raise InputError("--method orientations is already aligned to the body by its poses; drop --align")
    if args.method == "orientations" and args.field_strength:
        raise InputError("with --method orientations the field strength comes from --field or --location; drop --field-strength")
    if args.heading_offset and args.method != "orientations":
        raise InputError("--heading-offset applies to --method orientations only")
    if args.fix_radius and (args.sensor == "accelerometer" or args.method == "orientations"):
        raise InputError("--fix-radius applies to a magnetometer fit by sphere, diagonal, ellipsoid or auto")
    if args.accelerometer_calibration and not (args.align and args.align[0] == "gravity"):
        raise InputError("--accelerometer-calibration is used by --align gravity only")


def run(args: argparse.Namespace) -> int:
    _check_combinations(args)
    field_vector, wmm = reference_field(args, args.units)
    extra: dict = {}
    if args.method == "orientations":
        calibrator, samples, extra["orientations"], source = fit_orientations(args, field_vector)
        calibration = calibrator.calibration_
        quality = assess(calibration, samples)
    else:
        streamed = stream_logs(args) if streamable(args) else None
        log = streamed.thinned if streamed else load_logs(args.logs, args.columns, **log_options(args))
        source = log.source
        samples = _sensor_samples(log, args.sensor)
        raw_units = log.magnetometer_units if args.sensor == "magnetometer" else log.accelerometer_units
        strength, units = parse_field_strength(args.field_strength, raw_units)
        if strength is None and args.sensor == "accelerometer":
            units = "g"
        elif strength is None and field_vector is not None:
            strength, units = float(np.linalg.norm(field_vector)), args.units
        settings = dict(matrix=args.matrix, field_strength=strength, units=units, raw_units=raw_units, refine=args.refine)
        known_radius = None
        if args.sensor == "magnetometer":
            settings["known_radius"], known_radius = field_magnitude(args.fix_radius, field_vector, args.units, raw_units)
        if args.reject:
            settings["outlier_rejection"] = args.reject
        magnetic = args.sensor == "magnetometer"
        inclination = args.inclination if args.inclination is not None else (wmm.inclination_deg if wmm else None)
        calibrator, quality = fit_and_assess(
            args, samples, settings,
            accelerometer=log.accelerometer if magnetic else None, time=log.time, inclination_deg=inclination,
            moments=streamed.moments.moments if streamed else None, known_radius=known_radius,
        )  # fmt: skip
        calibration = calibrator.calibration_
        extra["rejected_fraction"] = quality.trust.rejected_fraction
        if streamed:
            extra["streamed"] = {"rows": streamed.rows, "assessed_every": streamed.stride, "reader": streamed.backend}
        if not magnetic:
            calibration = dataclasses.replace(calibration, sensor="accelerometer")
        if args.align:
            alignment = align(args, log, calibration, field_vector, wmm)
            calibration = alignment.calibration
            extra["alignment"] = alignment.to_dict()
            quality = with_numbers_of(quality, assess(calibration, samples[calibrator.inlier_mask_]))
    # Known poses fix K whatever the coverage, so the ellipsoid's coverage verdict does not apply.
    judged = {"sphere_fit": quality.sphere.to_dict()} if args.method == "orientations" else {"quality": quality.to_dict()}
    document = {**calibration.to_dict(), **judged, **extra, "source": source}
    if wmm is not None:
        document["reference_field"] = wmm.to_dict(args.units)
    if args.output:
        emit_text(json_text(document), args.output, inputs=args.logs + (args.align[1:] if args.align else []))
    if args.json:
        emit_text(json_text(document), None)
        return 0
    print(format_calibration(calibration))
    if "orientations" in extra:
        print(format_orientations(extra["orientations"], calibration.units))
    if "alignment" in extra:
        print(format_alignment(extra["alignment"]))
    if args.method == "orientations":
        print(format_sphere(quality.sphere))
    else:
        print(format_quality(quality))
        print(format_trust(quality.trust, calibration.raw_units, heading=calibration.sensor == "magnetometer"))
    if args.output:
        print(f"written           {args.output}")
    return 0


def _sensor_samples(log, sensor: str):
    if sensor == "magnetometer":
        return log.magnetometer
    if log.accelerometer is None:
        raise InputError(
            f"{log.source} has no accelerometer columns; name them ax,ay,az or map them with --columns "
            "(a file of three bare accelerometer columns: --columns mx=1,my=2,mz=3,ax=1,ay=2,az=3)"
        )
    return check_accelerometer(log.accelerometer, min_samples=10)
