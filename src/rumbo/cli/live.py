"""``rumbo live``: live calibration in the browser (a local web app; ``pip install 'rumbo[live]'``)."""

from __future__ import annotations

import argparse
import datetime
import sys
import webbrowser

from ..errors import InputError
from ..io.capture import LINE_FORMATS
from .commands import add_command
from .common import add_reading_arguments, read_log_of, reading_of
from .fit import add_fit_options, settings_of

#: ``dest`` of the options add_fit_options adds (filled in by register), to repeat them as ``rumbo fit`` options.
_FIT_OPTIONS: list[argparse.Action] = []


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "live",
        description=(
            "Start a local web page that shows the samples of a board (--port), a log replayed in real time "
            "(--replay) or the simulator's hand tumble (--simulate) as they arrive: raw samples and the fitted "
            "ellipsoid, calibrated samples on the unit sphere, the coverage cells filling, which way to turn next, "
            "the live fit and its verdict; buttons save the calibration and its exports into the session folder. "
            "Every sample is written to the session's CSV as it arrives; 'save' gives what 'rumbo fit' gives on it."
        ),
    )
    source = parser.add_argument_group("source (one of)").add_mutually_exclusive_group(required=True)
    source.add_argument("--port", help="serial port of the board, e.g. /dev/ttyUSB0 or COM3")
    source.add_argument("--replay", metavar="LOG", help="replay a log (any format rumbo reads) in real time")
    source.add_argument("--simulate", action="store_true", help="the simulator's hand tumble, in real time")
    parser.add_argument("--baud", type=int, default=115200, help="with --port: baud rate (default 115200)")
    parser.add_argument(
        "--format",
        dest="line_format",
        choices=tuple(LINE_FORMATS),
        default="mongoose",
        help="with --port: what the board prints (default mongoose; motioncal: MotionCal's Raw: lines)",
    )
    parser.add_argument("--speed", type=float, default=1.0, help="--replay/--simulate: times real time (default 1)")
    parser.add_argument(
        "--rate", type=float, default=100.0, metavar="HZ",
        help="--simulate: samples per second (default 100); --replay: of a log without times",
    )  # fmt: skip
    parser.add_argument("--duration", type=float, metavar="SECONDS", help="--simulate: stop after this long")
    parser.add_argument("--seed", type=int, default=0, help="--simulate: the simulation's seed (default 0)")
    add_reading_arguments(
        parser.add_argument_group(
            "reading the --replay log (rumbo fit's options; --log-format is its --format, --log-units its --units)"
        ),
        format_flags=("--log-format",),
        units_flags=("--units", "--log-units"),
    )
    parser.add_argument(
        "-o", "--output-dir", metavar="DIR",
        help="the session folder, where everything is written (default: a new rumbo-live-DATE-TIME folder here)",
    )  # fmt: skip
    parser.add_argument(
        "--host", default="127.0.0.1",
        help="address to listen on (default 127.0.0.1, this machine only); any other needs the printed token",
    )  # fmt: skip
    parser.add_argument("--http-port", type=int, default=0, help="TCP port of the page (default: any free one)")
    parser.add_argument("--no-browser", action="store_true", help="print the address only; do not open a browser")
    before = len(parser._actions)
    add_fit_options(parser)
    _FIT_OPTIONS[:] = parser._actions[before:]
    parser.set_defaults(run=run)


def fit_arguments(args: argparse.Namespace) -> list[str]:
    """The ``rumbo fit`` options given to ``rumbo live`` (the page shows the command they make)."""
    words: list[str] = []
    for action in _FIT_OPTIONS:
        value = getattr(args, action.dest, None)
        if value == action.default or value is None:
            continue
        words.append(
            action.option_strings[-1] if action.option_strings[-1].startswith("--") else action.option_strings[0]
        )
        if action.nargs == 0:
            continue
        words += [str(v) for v in value] if isinstance(value, list) else [str(value)]
    return words


def _check_reading(args: argparse.Namespace) -> None:
    """The log-reading options read --replay's log: refused with --port or --simulate rather than ignored."""
    if args.replay:
        return
    flags = {"format": "--log-format", "sensor": "--sensor"}
    given = [flags.get(key, "--" + key.replace("_", "-")) for key, value in reading_of(args).items() if value]
    if given:
        raise InputError(
            f"{', '.join(given)} read{'s' if len(given) == 1 else ''} the log of --replay; drop "
            f"{'it' if len(given) == 1 else 'them'} with --port or --simulate"
        )


def _source(args: argparse.Namespace):
    from ..live.sources import ReplaySource, SerialSource, SimulatedSource

    if args.simulate:
        return SimulatedSource(rate_hz=args.rate, speed=args.speed, seed=args.seed, duration_s=args.duration)
    if args.replay:
        log = read_log_of(args, args.replay)
        return ReplaySource(log, speed=args.speed, rate_hz=args.rate)
    return SerialSource(args.port, line_format=args.line_format, baud=args.baud)


def _folder(args: argparse.Namespace) -> str:
    if args.output_dir:
        return args.output_dir
    return f"rumbo-live-{datetime.datetime.now().strftime('%Y%m%d-%H%M%S')}"


def run(args: argparse.Namespace) -> int:
    from ..live.controller import Controller
    from ..live.server import create_app, is_loopback, new_token, open_socket, serve
    from ..live.session import Session

    settings = settings_of(args)
    settings.check()
    if settings.sensor != "magnetometer" or settings.method == "orientations":
        raise InputError("rumbo live fits the magnetometer's ellipsoid: drop --sensor and --method orientations")
    if not 0 <= args.http_port <= 65535:
        raise InputError(f"--http-port must be a TCP port number (0 for any free one); got {args.http_port}")
    _check_reading(args)
    source = _source(args)
    token = None if is_loopback(args.host) else new_token()
    sock = open_socket(args.host, args.http_port)
    port = sock.getsockname()[1]
    session = Session(_folder(args), units=source.units, source=source.description)
    controller = Controller(session, source, settings, fit_arguments(args))
    app = create_app(controller, port=port, token=token)
    shown = "127.0.0.1" if args.host in ("0.0.0.0", "::", "") else args.host
    url = f"http://{'[' + shown + ']' if ':' in shown else shown}:{port}/" + (f"?token={token}" if token else "")
    print(f"rumbo live: {source.description}; recording to {session.csv_path}", flush=True)
    print(f"rumbo live: open {url}  (Ctrl-C to stop)", flush=True)
    if token:
        print(
            f"rumbo live: listening on {args.host}: other machines can reach this page with the token in the address",
            file=sys.stderr,
        )
    controller.start()
    if not args.no_browser:
        webbrowser.open(url)
    try:
        serve(app, sock)
    finally:
        controller.close()
        print(
            f"rumbo live: {session.count} samples in {session.csv_path}; the same fit again: "
            f"{controller.hello()['command']}",
            flush=True,
        )
    return 0
