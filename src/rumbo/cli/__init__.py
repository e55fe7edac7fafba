"""The ``rumbo`` command line. It only parses, calls the library and formats.

Every command module has ``register(subparsers)``, which adds its parser and sets
``run``. Errors a user can cause (:class:`~rumbo.errors.RumboError`, unreadable files)
end as one line on stderr and exit status 2; nothing is left half-written.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from ..errors import RumboError, one_line
from . import (
    apply,
    batch,
    bearing,
    compare,
    demo,
    evaluate,
    export,
    field,
    fit,
    heading,
    live,
    record,
    report,
    simulate,
)
from .common import ArgumentParser

__all__ = ["main", "build_parser"]

#: Command modules, in the order ``rumbo --help`` lists them.
COMMANDS = (fit, apply, compare, report, export, record, live, heading, evaluate, bearing, field, simulate, batch, demo)


def build_parser() -> ArgumentParser:
    """The top-level parser with every command registered."""
    from .. import __version__

    parser = ArgumentParser(
        prog="rumbo",
        description="Magnetometer calibration and heading you can trust.",
    )
    parser.add_argument("--version", action="version", version=f"rumbo {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    subparsers.required = True
    for module in COMMANDS:
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        args.command_line = ["rumbo", *(sys.argv[1:] if argv is None else argv)]  # shown in reports
        status = args.run(args)
        return int(status or 0)
    except RumboError as exc:
        print(f"rumbo: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("rumbo: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        sys.stderr.close()
        return 0
    except SystemExit:
        raise
    except Exception as exc:  # a bug in rumbo, not in the user's input
        if os.environ.get("RUMBO_DEBUG"):
            raise
        print(
            f"rumbo: internal error: {type(exc).__name__}: {exc} (set RUMBO_DEBUG=1 for the traceback; please report it)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
