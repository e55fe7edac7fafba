"""``rumbo simulate``: a log from a simulated sensor with known truth."""

from __future__ import annotations

import argparse

from ..io import format_delimited
from ..sim.simulator import (
    MONTEVIDEO_2012_FIELD_NED_UT,
    Accelerometer,
    Magnetometer,
    recording_columns,
    simulate_recording,
)
from .commands import add_command
from .common import add_force_argument, check_outputs, emit_text, json_text, parse_vector

ATTITUDES = ("sphere", "vehicle", "cap", "tumble", "table")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "simulate",
        description=(
            "Simulate raw = gain·D·field + hard_iron + noise for a sequence of attitudes and write "
            "t, mx, my, mz[, ax, ay, az], yaw_deg, pitch_deg, roll_deg as CSV."
        ),
    )
    parser.add_argument("--samples", type=int, default=2000, help="number of samples (default 2000)")
    parser.add_argument("--attitude", choices=ATTITUDES, default="sphere", help="attitude sequence (default sphere)")
    parser.add_argument("--max-tilt-deg", type=float, default=30.0, help="tilt limit of --attitude vehicle")
    parser.add_argument("--cap-deg", type=float, default=60.0, help="half-angle of the missing cap of --attitude cap")
    parser.add_argument("--hard-iron", default="0,0,0", metavar="X,Y,Z", help="offset in counts")
    parser.add_argument("--scale", default="1,1,1", metavar="X,Y,Z", help="per-axis gain error")
    parser.add_argument("--nonorthogonality-deg", default="0,0,0", metavar="A,B,C", help="axis skew angles")
    parser.add_argument("--misalignment-deg", default="0,0,0", metavar="X,Y,Z", help="sensor-to-body rotation vector")
    parser.add_argument("--gain", type=float, default=1.0, help="counts per field unit (default 1)")
    parser.add_argument("--noise", type=float, default=0.0, help="noise standard deviation in counts")
    parser.add_argument("--quantise", action="store_true", help="round readings to whole counts")
    parser.add_argument("--saturation", type=float, help="clip readings to ±this many counts")
    parser.add_argument(
        "--field-ned",
        default=",".join(str(v) for v in MONTEVIDEO_2012_FIELD_NED_UT),
        metavar="N,E,D",
        help="Earth field in field units (default: Montevideo 2012 in µT)",
    )
    parser.add_argument("--accelerometer", action="store_true", help="also write ax, ay, az in g")
    parser.add_argument("--accelerometer-noise", type=float, default=0.005, help="accelerometer noise in g")
    parser.add_argument("--rate-hz", type=float, default=50.0, help="sample rate (default 50)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("-o", "--output", metavar="LOG.csv", default="-", help="output CSV (default: stdout)")
    parser.add_argument("--truth", metavar="TRUTH.json", help="also write the true calibration")
    add_force_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..errors import InputError

    check_outputs(args, [args.output, args.truth])
    if args.samples < 1:
        raise InputError(f"--samples must be a positive integer; got {args.samples}")
    if args.noise < 0 or args.gain <= 0:
        raise InputError("--noise must be >= 0 and --gain > 0")
    sensor = Magnetometer(
        hard_iron=parse_vector(args.hard_iron, "--hard-iron"),
        scale=parse_vector(args.scale, "--scale"),
        nonorthogonality_deg=parse_vector(args.nonorthogonality_deg, "--nonorthogonality-deg"),
        misalignment_deg=parse_vector(args.misalignment_deg, "--misalignment-deg"),
        gain=args.gain,
        noise=args.noise,
        quantise=args.quantise,
        saturation=args.saturation,
    )
    accelerometer = Accelerometer(noise=args.accelerometer_noise) if args.accelerometer else None
    recording = simulate_recording(
        sensor,
        n=args.samples,
        attitude=args.attitude,
        field_ned=parse_vector(args.field_ned, "--field-ned"),
        accelerometer=accelerometer,
        rate_hz=args.rate_hz,
        seed=args.seed,
        max_tilt_deg=args.max_tilt_deg,
        cap_deg=args.cap_deg,
    )
    emit_text(format_delimited(recording_columns(recording)), args.output, force=args.force)
    if args.truth:
        emit_text(json_text(recording.truth.to_dict()), args.truth, force=args.force)
    return 0
