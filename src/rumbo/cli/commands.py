"""The commands of ``rumbo``, named once, with the line ``rumbo --help`` shows for each.

The top-level parser lists every command from this table without importing any of them;
only the command being run is imported (with numpy and what it needs), so ``rumbo
--version`` and ``rumbo --help`` start at once.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import textwrap
from typing import NoReturn, TextIO

__all__ = ["COMMANDS", "ArgumentParser", "add_command", "error_text"]

#: Command name → its one-line help, in the order ``rumbo --help`` lists them.
COMMANDS: dict[str, str] = {
    "inspect": "show how a log is read and what it holds: format, columns, units, frame, rate, sensors",
    "fit": "fit a calibration to raw magnetometer (or accelerometer) samples",
    "apply": "calibrate the samples of a log with a calibration file",
    "compare": "compare two calibrations on the same log",
    "report": "write an HTML report: parameters, quality numbers with verdicts, plots, exports",
    "export": "write a calibration in an autopilot's or firmware's format",
    "record": "record a board's serial output to a CSV log",
    "live": "live calibration in the browser: watch the sphere fill, fit as you turn, save and export",
    "heading": "heading, pitch, roll and attitude quaternion of a log, fused with its gyroscope or per sample",
    "evaluate": "error statistics of heading, pitch and roll against reference angles in the log",
    "bearing": "grid bearing, meridian convergence and true bearing between two map points",
    "field": "the Earth's magnetic field at a place and date (World Magnetic Model)",
    "simulate": "write a log of a simulated magnetometer (and accelerometer)",
    "batch": "calibrate a fleet's logs on Dask and follow each vehicle's compasses over time",
    "demo": "calibrate the bundled recording and explain the numbers",
}


def add_command(subparsers: argparse._SubParsersAction, name: str, **options) -> argparse.ArgumentParser:
    """The parser of command ``name``, with its help line from :data:`COMMANDS` and the
    options every command takes (``-q/--quiet``)."""
    parser = subparsers.add_parser(name, help=COMMANDS[name], **options)
    parser.add_argument(
        "-q", "--quiet", action="store_true",
        help="no notes and no progress display (warnings and errors are still printed)",
    )  # fmt: skip
    return parser


def error_text(prefix: str, message: str, stream: TextIO | None = None) -> str:
    """``prefix`` and ``message`` as the command line prints an error on ``stream`` (default
    stderr): the whole message, never cut; one line, except on a terminal narrower than it,
    where it is wrapped at spaces to the terminal's width with continuation lines indented
    by two spaces (a word longer than a line, such as a path, is kept whole).

    Examples
    --------
    >>> import io
    >>> error_text("rumbo: error: ", "a long message " * 20, io.StringIO()).count(chr(10))
    1
    """
    line = prefix + message
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    if isatty is None or not isatty():
        return line + "\n"
    width = max(40, shutil.get_terminal_size().columns - 1)
    if len(line) <= width:
        return line + "\n"
    return textwrap.fill(
        line, width, subsequent_indent="  ", break_long_words=False, break_on_hyphens=False
    ) + "\n"  # fmt: skip


class ArgumentParser(argparse.ArgumentParser):
    """An argparse parser whose usage errors are one line (wrapped on a narrow terminal, see
    :func:`error_text`) and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, error_text(f"{self.prog}: error: ", f"{message} (see '{self.prog} --help')"))
