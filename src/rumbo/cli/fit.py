"""``rumbo fit``: calibration parameters from a log of raw samples."""

from __future__ import annotations

import argparse

from ..assess.trust import UNCERTAINTY_METHODS
from ..errors import InputError
from ..fit.ellipsoid import ESTIMATORS
from ..fit.forms import MATRIX_FORMS
from ..fit.robust import LOSSES
from ..model import INTERFERENCE_SOURCES
from ..pipeline import HEADING_REFERENCES, METHODS, SENSORS, CardResult, Result, Settings, calibrate, deviation_card
from .commands import add_command
from .common import (
    add_force_argument,
    add_log_arguments,
    check_outputs,
    emit_text,
    json_text,
    load_calibration,
    parse_field_strength,
    print_notes,
    read_log_of,
    read_logs,
)
from .earth_field import add_earth_field_arguments, earth_field
from .progress import ProgressBar
from .text import format_alignment, format_calibration, format_orientations, format_quality

#: ``--fix-radius`` given without a value: the magnitude of --field or --location/--date.
FROM_EARTH_FIELD = "earth-field"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "fit",
        description=(
            "Fit hard- and soft-iron calibration parameters to raw magnetometer samples: an ellipsoid "
            "(the seed's second method), optionally aligned to the body by gravity or known poses, or "
            "a full K from known orientations (the seed's first method: stated poses, or the attitude a "
            "vehicle logged, against the WMM field at its logged position and date), or a 2-D compass's "
            "deviation card (--method deviation). --sensor accelerometer fits the accelerometer's gravity "
            "sphere with the same model."
        ),
    )
    add_log_arguments(parser, many=True)
    add_fit_options(parser)
    parser.add_argument(
        "-o", "--output", metavar="CAL.json", help="write the calibration JSON file (or the deviation card) here"
    )
    parser.add_argument("--json", action="store_true", help="print the calibration and quality as one JSON object")
    add_force_argument(parser)
    add_strict_argument(parser)
    parser.set_defaults(run=run)


def add_strict_argument(parser: argparse.ArgumentParser) -> None:
    """``--strict``: a ``poor`` verdict ends with exit status 3 (for scripts)."""
    parser.add_argument(
        "--strict",
        action="store_true",
        help="exit with status 3 when the verdict is poor (outputs are still written); 2 stays bad input",
    )


def verdict_status(args: argparse.Namespace, verdict: str) -> int:
    """The exit status of a run that ended with ``verdict``."""
    from . import POOR_VERDICT_STATUS

    return POOR_VERDICT_STATUS if getattr(args, "strict", False) and verdict == "poor" else 0


def add_fit_options(parser: argparse.ArgumentParser) -> None:
    """The options that make the pipeline's :class:`~rumbo.pipeline.Settings` (also ``rumbo report``'s)."""
    parser.add_argument(
        "--method", choices=METHODS, default="ellipsoid",
        help="model to fit (default: ellipsoid; auto: the richest model the data determine, and why); "
        "orientations: known poses, from yaw_deg,pitch_deg,roll_deg columns or the log's own attitude (ArduPilot, "
        "PX4, ROS 2, BROAD), against the WMM field at the log's GPS position and date unless --field/--location "
        "say otherwise; deviation: a 2-D compass's deviation card every 15 deg (boats, rovers)",
    )  # fmt: skip
    parser.add_argument("--matrix", choices=MATRIX_FORMS, help="form of K (default: symmetric)")
    parser.add_argument(
        "--field-strength",
        metavar="X[UNIT]",
        help="radius of the calibrated field, e.g. 23uT or 0.23gauss (default: 1, normalised)",
    )
    parser.add_argument(
        "--estimator", choices=ESTIMATORS,
        help="the algebraic fit: als (adjusted least squares, free of the noise's bias; the default) or "
        "li-griffiths (Magneto's and the seed's family)",
    )  # fmt: skip
    parser.add_argument(
        "--refine", action="store_true",
        help="with --estimator li-griffiths: refine the fit geometrically (radially; biased itself on partial coverage)",
    )  # fmt: skip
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
        help="orientations: also estimate a yaw offset common to all poses (a table aligned to a rough landmark, "
        "a logged yaw with a constant bias)",
    )  # fmt: skip
    parser.add_argument(
        "--heading-reference", choices=HEADING_REFERENCES, default="auto",
        help="deviation: the reference headings: poses (a yaw_deg column), attitude (the log's yaw), course (GPS "
        "course over ground), or auto (the first of those the log has)",
    )  # fmt: skip
    parser.add_argument(
        "--min-speed", type=float, default=1.5, metavar="M/S",
        help="deviation with the GPS course: the slowest ground speed whose course is the heading (default 1.5)",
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
            poses = read_log_of(args, rest[0], selection=False)
        elif align not in ("gravity", "auto"):
            raise InputError(f"--align must be 'gravity', 'auto' or 'poses LOG2'; got {align!r}")
    return Settings(
        method=args.method,
        matrix=args.matrix,
        estimator=args.estimator,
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
            load_calibration(args.accelerometer_calibration) if args.accelerometer_calibration else None
        ),
        max_rate_dps=args.max_rate_dps if args.max_rate_dps > 0 else None,
        heading_offset=args.heading_offset,
        field_units=args.units,
        heading_reference=args.heading_reference,
        min_speed=args.min_speed,
        compensate=args.compensate,
    )


def run(args: argparse.Namespace) -> int:
    check_outputs(args, [args.output], inputs=args.logs + (args.align[1:] if args.align else []))
    settings = settings_of(args)
    settings.check()
    with ProgressBar("reading", quiet=args.quiet, unit="B") as bar:
        loaded = read_logs(
            args,
            args.logs,
            settings=settings,
            progress=lambda path, done, total: bar(done, total, path.rsplit("/", 1)[-1]),
        )
    if settings.method == "deviation":
        return _run_deviation(args, loaded)
    result = calibrate(loaded, settings)
    print_notes(args, result.notes)
    document = result.to_dict()
    if args.output:
        inputs = args.logs + (args.align[1:] if args.align else [])
        emit_text(json_text(document), args.output, inputs=inputs, force=args.force)
    if args.json:
        emit_text(json_text(document), None)
        return verdict_status(args, result.verdict)
    print(format_result(result))
    if args.output:
        print(f"written           {args.output}")
    return verdict_status(args, result.verdict)


def _run_deviation(args: argparse.Namespace, loaded) -> int:
    """``rumbo fit --method deviation``: the card, printed and written."""
    result = deviation_card(loaded, settings_of(args))
    print_notes(args, result.notes)
    document = result.to_dict()
    if args.output:
        emit_text(json_text(document), args.output, inputs=args.logs, force=args.force)
    if args.json:
        emit_text(json_text(document), None)
        return 0
    print(format_card_result(result, document))
    if args.output:
        print(f"written           {args.output}")
    return 0


def format_card_result(result: CardResult, document: dict) -> str:
    """What ``rumbo fit --method deviation`` prints: the card's table, its fit and its tilt."""
    from ..export.deviation_card import format_card_text  # the export package imports scipy

    fit, tilt = result.fit, result.tilt
    lines = [
        format_card_text(document).rstrip("\n"),
        f"reference         {result.reference}",
        f"residual          {fit.residual_rms_deg:.2f} deg RMS; largest heading gap {fit.largest_gap_deg:.0f} deg"
        + (f"; {document['fit']['outliers']} samples down-weighted as outliers" if document["fit"]["outliers"] else ""),
    ]
    if "rms_deg" in tilt:
        lines.append(
            f"tilt              {tilt['rms_deg']:.1f} deg RMS ({tilt['max_deg']:.1f} max, from {tilt['known_from']}): "
            f"a level compass errs {tilt['heeling_error_rms_deg']:.1f} deg RMS from it (levelled before the fit)"
        )
    lines.append(
        f"tilt limit        {tilt['limit_deg']:.1f} deg (a level compass errs 1 deg there at the dip of "
        f"{result.inclination_deg:+.1f} deg)"
    )
    lines += [f"warning           {warning}" for warning in result.warnings]
    return "\n".join(lines)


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
    if result.mounting is not None:
        parts.append(f"mounting          {result.mounting.describe()}")
    if result.field_changes is not None and result.field_changes.changed:
        parts.append(f"field changed     at {', '.join(f'{t:.1f} s' for t in result.field_changes.times_s)}")
    parts.append(format_quality(result.quality, calibration.raw_units))
    return "\n".join(parts)
