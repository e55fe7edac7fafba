"""``rumbo compare``: two calibrations on the same log, side by side (the seed's §1.4.3)."""

from __future__ import annotations

import argparse

from .commands import add_command
from .common import add_log_arguments, json_text, print_notes, read_log_of


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "compare",
        description=(
            "Apply CAL_A and CAL_B to LOG, normalise, fit a sphere to each and print centre, radius, mean "
            "radius error and spread side by side, then the rotation between the two calibrations and the "
            "heading difference it makes on LOG (tilt from its accelerometer, or level without one)."
        ),
    )
    parser.add_argument("calibration_a", metavar="CAL_A", help="a calibration written by 'rumbo fit -o'")
    parser.add_argument("calibration_b", metavar="CAL_B", help="another calibration")
    add_log_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..assess.comparison import compare
    from ..errors import InputError
    from ..io import in_units_of
    from ..model import Calibration
    from ..pipeline.interference import interference_signal

    calibrations = [Calibration.load(args.calibration_a), Calibration.load(args.calibration_b)]
    a_units, b_units = ((c.raw_units, c.raw_sensitivity) for c in calibrations)
    if a_units != b_units:
        raise InputError(
            f"{args.calibration_a} takes raw {a_units[0]} and {args.calibration_b} raw {b_units[0]} (or counts of "
            "another stated size); compare calibrations of the same raw unit"
        )
    log = read_log_of(args, args.log)
    log, converted = in_units_of(log, *a_units)
    print_notes(args, [converted])
    sources = {  # a calibration with a motors' field needs the log's current or throttle (one line without)
        calibration.interference_source: interference_signal(log, calibration.interference_source)
        for calibration in calibrations
        if calibration.interference is not None
    }
    result = compare(*calibrations, log.magnetometer, log.accelerometer, sources=sources)
    if args.json:
        document = {"a": args.calibration_a, "b": args.calibration_b, "log": log.source, **result.to_dict()}
        print(json_text(document), end="")
        return 0
    a, b = result.spheres

    def centre(sphere) -> str:
        return " ".join(f"{value:+.2e}" for value in sphere.centre)

    width = 2 + max(len(f"A: {args.calibration_a}"), len(calibrations[0].method), len(centre(a)))

    def row(label: str, left: str, right: str) -> str:
        return f"{label:18s}{left:{width}s}{right}"

    heading = result.heading
    basis = "tilt from the accelerometer" if result.heading_basis == "accelerometer" else "board assumed level"
    axis = ", ".join(f"{value:+.3f}" for value in result.axis)
    lines = [
        row("", f"A: {args.calibration_a}", f"B: {args.calibration_b}"),
        row("method", calibrations[0].method or "-", calibrations[1].method or "-"),
        row("sphere centre", centre(a), centre(b)),
        row("sphere radius", f"{a.radius:.4f}", f"{b.radius:.4f}"),
        row("radius error mean", f"{a.radius_error_mean:+.2e}", f"{b.radius_error_mean:+.2e}"),
        row("radius error std", f"{a.radius_error_std:.2e}", f"{b.radius_error_std:.2e}"),
        f"samples           {a.n_samples} from {log.source} (each output divided by its field strength)",
        f"rotation B to A   {result.angle_deg:.2f} deg about ({axis})",
        f"heading A - B     mean {heading.mean_deg:+.2f} deg, std {heading.std_deg:.2f}, RMS {heading.rms_deg:.2f}, "
        f"max {heading.max_abs_deg:.2f} deg over {heading.n} samples ({basis})",
    ]
    if heading.n_undefined:
        lines.append(
            f"                  {heading.n_undefined} samples have no heading (nose near vertical, or field along gravity)"
        )
    print("\n".join(lines))
    return 0
