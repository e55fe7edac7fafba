"""``rumbo fit``: calibration parameters from a log of raw samples."""

from __future__ import annotations

import argparse
import sys

from ..assess.trust import UNCERTAINTY_METHODS
from ..errors import InputError
from ..fit.forms import MATRIX_FORMS
from ..fit.robust import LOSSES
from ..model import INTERFERENCE_SOURCES, Calibration
from ..pipeline import METHODS, SENSORS, Result, Settings, calibrate
from .common import add_log_arguments, emit_text, json_text, parse_field_strength, read_log_of, read_logs
from .earth_field import add_earth_field_arguments, earth_field
from .progress import ProgressBar, add_quiet_argument
from .text import format_alignment, format_calibration, format_orientations, format_quality

#: ``--fix-radius`` given without a value: the magnitude of --field or --location/--date.
FROM_EARTH_FIELD = "earth-field"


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
    add_fit_options(parser)
    parser.add_argument("-o", "--output", metavar="CAL.json", help="write the calibration JSON file here")
    parser.add_argument("--json", action="store_true", help="print the calibration and quality as one JSON object")
    add_quiet_argument(parser)
    parser.set_defaults(run=run)


def add_fit_options(parser: argparse.ArgumentParser) -> None:
    """The options that make the pipeline's :class:`~rumbo.pipeline.Settings` (also ``rumbo report``'s)."""
    parser.add_argument(
        "--method", choices=METHODS, default="ellipsoid",
        help="model to fit (default: ellipsoid; auto: the richest model the data determine, and why); "
        "orientations needs yaw_deg,pitch_deg,roll_deg columns",
    )  # fmt: skip
    parser.add_argument("--matrix", choices=MATRIX_FORMS, help="form of K (default: symmetric)")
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
    add_earth_field_arguments(parser)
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
        help="align the ellipsoid to the body: 'gravity' (needs ax,ay,az; refused with the reason when it does not "
        "make the dip steadier on held-out data), 'auto' (gravity only when it helps) or 'poses LOG2' (a log of "
        "known poses); give it after LOG",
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
    parser.add_argument(
        "--robust", nargs="?", const="biweight", choices=LOSSES, metavar="LOSS",
        help="down-weight samples off the ellipsoid (near a magnet, steel, wires) by re-weighted least squares; "
        f"LOSS is one of {', '.join(LOSSES)} (default biweight, which rejects outright)",
    )  # fmt: skip
    parser.add_argument(
        "--fix-radius", nargs="?", const=FROM_EARTH_FIELD, metavar="X[UNIT]",
        help="hold the fitted field's radius at the known magnitude (from --field or --location/--date, or a value "
        "like 23.06uT): resolves offset and scale on partial coverage (a vehicle that only tilts); needs a log in a "
        "field unit (see --units); --method auto weighs these models by itself when the field is known",
    )  # fmt: skip
    parser.add_argument(
        "--inclination", type=float, metavar="DEG",
        help="the site's magnetic inclination in degrees, for the expected heading error and the dip of "
        "--align gravity (default: from --field or --location, else measured with the accelerometer)",
    )  # fmt: skip
    parser.add_argument(
        "--compensate", choices=INTERFERENCE_SOURCES, metavar="SOURCE",
        help="also fit the motors' field in proportion to the log's battery current ('current', amperes) or "
        "throttle ('throttle', 0 to 1), as ArduPilot's COMPASS_MOT and PX4's CAL_MAGn_COMP do; the log must have it "
        "and it must vary (idle, spin-up, hover, climbs)",
    )  # fmt: skip
    parser.add_argument(
        "--uncertainty", choices=UNCERTAINTY_METHODS, default="jacobian",
        help="how the parameter uncertainty is estimated (default: jacobian; bootstrap refits 100 resampled logs)",
    )  # fmt: skip


def settings_of(args: argparse.Namespace) -> Settings:
    """The pipeline settings of ``rumbo fit``'s options (also used by ``rumbo report``)."""
    strength, units = parse_field_strength(args.field_strength)
    fix_radius: bool | tuple[float, str | None] = False
    if args.fix_radius == FROM_EARTH_FIELD:
        fix_radius = True
    elif args.fix_radius is not None:
        fix_radius = parse_field_strength(args.fix_radius, option="--fix-radius")
    align = poses = None
    if args.align:
        align, rest = args.align[0], args.align[1:]
        if align in ("gravity", "auto") and rest:
            raise InputError(f"--align {align} takes no file; got {' '.join(rest)}")
        if align == "poses":
            if len(rest) != 1:
                raise InputError("--align poses takes one log of known poses: --align poses LOG2")
            poses = read_log_of(args, rest[0])
        elif align not in ("gravity", "auto"):
            raise InputError(f"--align must be 'gravity', 'auto' or 'poses LOG2'; got {align!r}")
    return Settings(
        method=args.method,
        matrix=args.matrix,
        sensor=args.sensor,
        robust=args.robust,
        reject=args.reject,
        refine=args.refine,
        field_strength=strength,
        units=units,
        earth_field=earth_field(args, args.units),
        fix_radius=fix_radius,
        inclination_deg=args.inclination,
        uncertainty=args.uncertainty,
        align=align,
        poses=poses,
        accelerometer_calibration=(
            Calibration.load(args.accelerometer_calibration) if args.accelerometer_calibration else None
        ),
        max_rate_dps=args.max_rate_dps if args.max_rate_dps > 0 else None,
        heading_offset=args.heading_offset,
        compensate=args.compensate,
    )


def run(args: argparse.Namespace) -> int:
    settings = settings_of(args)
    settings.check()
    with ProgressBar("reading", quiet=args.quiet, unit="B") as bar:
        loaded = read_logs(
            args,
            args.logs,
            settings=settings,
            progress=lambda path, done, total: bar(done, total, path.rsplit("/", 1)[-1]),
        )
    result = calibrate(loaded, settings)
    for note in result.notes:
        print(f"rumbo: note: {note}", file=sys.stderr)
    document = result.to_dict()
    if args.output:
        inputs = args.logs + (args.align[1:] if args.align else [])
        emit_text(json_text(document), args.output, inputs=inputs)
    if args.json:
        emit_text(json_text(document), None)
        return 0
    print(format_result(result))
    if args.output:
        print(f"written           {args.output}")
    return 0


def format_result(result: Result) -> str:
    """What ``rumbo fit`` prints: the calibration, then its poses, alignment and quality."""
    calibration = result.calibration
    parts = [format_calibration(calibration)]
    if result.orientations is not None:
        parts.append(format_orientations(result.orientations, calibration.units))
    if result.alignment is not None:
        parts.append(format_alignment(result.alignment.to_dict()))
    if result.alignment_check is not None:
        verdict = "applied" if result.alignment_check.applied else "not applied"
        parts.append(f"alignment check   {verdict}: {result.alignment_check.reason}")
    parts.append(format_quality(result.quality, calibration.raw_units))
    return "\n".join(parts)
