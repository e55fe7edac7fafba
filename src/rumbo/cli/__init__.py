"""The ``rumbo`` command line. It only parses, calls the library and formats.

Every command module has ``register(subparsers)``, which adds its parser and sets
``run``; only the command being run is imported (:mod:`rumbo.cli.commands` lists them
all), so ``rumbo --version`` and ``rumbo --help`` import no numpy.

Exit status: 0 done; 1 an internal error (a bug in rumbo: please report it); 2 bad input
(:class:`~rumbo.errors.RumboError`, unreadable files, a usage error), one line on stderr
(the whole message; wrapped on a terminal narrower than it: :func:`~rumbo.cli.commands.error_text`),
nothing left half-written; 3 a ``poor`` verdict under ``--strict`` (``rumbo fit``,
``rumbo report``); 130 interrupted.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Sequence

from ..errors import RumboError, one_line, whole_line
from .commands import COMMANDS, ArgumentParser, error_text

__all__ = ["main", "build_parser", "command_of", "POOR_VERDICT_STATUS"]

#: Exit status of ``--strict`` on a ``poor`` verdict (1 is an internal error, 2 bad input).
POOR_VERDICT_STATUS = 3


def command_of(argv: Sequence[str]) -> str | None:
    """The command an argument list runs (its first word that is not an option), if any.

    Examples
    --------
    >>> command_of(["fit", "log.csv", "-o", "cal.json"]), command_of(["--version"])
    ('fit', None)
    """
    for token in argv:
        if not token.startswith("-"):
            return token if token in COMMANDS else None
    return None


def build_parser(command: str | None = None) -> ArgumentParser:
    """The top-level parser: every command registered in full, or only ``command`` (the
    others then appear in ``rumbo --help`` but their modules are not imported)."""
    from .. import __version__

    parser = ArgumentParser(
        prog="rumbo",
        description="Magnetometer calibration and heading you can trust.",
    )
    parser.add_argument("--version", action="version", version=f"rumbo {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    subparsers.required = True
    for name, help_line in COMMANDS.items():
        if command is None or name == command:
            importlib.import_module(f"{__name__}.{name}").register(subparsers)
        else:
            subparsers.add_parser(name, help=help_line, add_help=False)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    words = sys.argv[1:] if argv is None else list(argv)
    command = command_of(words)
    parser = build_parser(command or "")
    try:
        args = parser.parse_args(words)
        args.command_line = ["rumbo", *words]  # shown in reports
        status = args.run(args)
        return int(status or 0)
    except RumboError as exc:
        sys.stderr.write(error_text("rumbo: error: ", whole_line(exc)))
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
        message = f"{type(exc).__name__}: {one_line(exc)} (set RUMBO_DEBUG=1 for the traceback; please report it)"
        sys.stderr.write(error_text("rumbo: internal error: ", message))
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
