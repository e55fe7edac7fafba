"""The commands of ``rumbo``, named once, with the line ``rumbo --help`` shows for each.

The top-level parser lists every command from this table without importing any of them;
only the command being run is imported (with numpy and what it needs), so ``rumbo
--version`` and ``rumbo --help`` start at once.
"""

from __future__ import annotations

import argparse
from typing import NoReturn

__all__ = ["COMMANDS", "ArgumentParser", "add_command"]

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
    """The parser of command ``name``, with its help line from :data:`COMMANDS`."""
    return subparsers.add_parser(name, help=COMMANDS[name], **options)


class ArgumentParser(argparse.ArgumentParser):
    """An argparse parser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")
