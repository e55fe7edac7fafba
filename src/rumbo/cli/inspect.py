"""``rumbo inspect``: what each log holds and how rumbo read it (:mod:`rumbo.pipeline.inspect`)."""

from __future__ import annotations

import argparse

from .commands import add_command
from .common import add_force_argument, add_log_arguments, check_outputs, emit_text, json_text, read_log_of


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "inspect",
        description=(
            "Show how each LOG is read and what it holds: the format and why, which column is which sensor, the "
            "units (from the header, the format, or your options), the body frame, the rate and its jitter, gaps, "
            "time order, repeated samples, the sensors present and each one's size against what it should be (the "
            "World Magnetic Model's field where the log records its place and date, 1 g), and the option that "
            "would change each decision. The same reading options as 'rumbo fit'."
        ),
    )
    add_log_arguments(parser, many=True)
    parser.add_argument("--json", action="store_true", help="print the summaries as JSON")
    parser.add_argument("-o", "--output", metavar="OUT", default="-", help="write here (default: stdout)")
    add_force_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..pipeline.inspect import inspect_log

    check_outputs(args, [args.output], inputs=args.logs)
    args.quiet = True  # the readers' notes are part of the summary
    found = [inspect_log(read_log_of(args, path)) for path in args.logs]
    if args.json:
        document = found[0].to_dict() if len(found) == 1 else [item.to_dict() for item in found]
        emit_text(json_text(document), args.output, inputs=args.logs, force=args.force)
        return 0
    blocks = []
    for item in found:
        lines = [f"{'log':<15} {item.source}"]
        lines += [f"{label:<15} {text}" for label, text in item.rows()]
        blocks.append("\n".join(lines))
    emit_text("\n\n".join(blocks) + "\n", args.output, inputs=args.logs, force=args.force)
    return 0
