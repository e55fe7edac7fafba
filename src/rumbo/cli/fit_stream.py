"""``rumbo fit`` on CSV logs too long to hold: stream them (:mod:`rumbo.io.stream`).

A plain fit (ellipsoid, diagonal or sphere of the magnetometer, no --align, --robust,
--reject or bootstrap) of CSV logs totalling at least :data:`STREAM_BYTES` is fitted from
the moments of every row, read chunk by chunk; the quality and trust checks (and
--refine) run on a thinned copy of at most :data:`rumbo.io.stream.KEEP_ROWS` rows, every
k-th row in time order, and a note says so. Smaller logs are read whole, as before.
"""

from __future__ import annotations

import argparse
import os
import sys

from ..fit import METHODS
from ..io import detect_format
from ..io.stream import StreamedLog, stream_csv
from .common import log_options, parse_columns
from .progress import ProgressBar

__all__ = ["STREAM_BYTES", "streamable", "stream_logs"]

#: Logs (all CSV, together) at least this large are streamed (~1e6 rows of 3-7 columns).
STREAM_BYTES = 32 << 20


def streamable(args: argparse.Namespace) -> bool:
    """Whether ``rumbo fit``'s options and logs allow the streamed fit."""
    options = log_options(args)
    if set(options) - {"format", "units", "accelerometer_units"}:
        return False
    plain = args.method in METHODS and not (args.align or args.robust or args.reject)
    if not plain or args.uncertainty != "jacobian" or args.sensor != "magnetometer":
        return False
    try:
        if any(detect_format(path, options["format"]) != "csv" for path in args.logs):
            return False
        return sum(os.path.getsize(path) for path in args.logs) >= STREAM_BYTES
    except Exception:  # unreadable or missing: the ordinary reader reports it
        return False


def stream_logs(args: argparse.Namespace) -> StreamedLog:
    """Stream ``args.logs`` with a progress bar (bytes read, on a terminal, not with ``--quiet``);
    notes on stderr as ``load_logs`` prints them."""
    options = log_options(args)
    with ProgressBar("reading", quiet=args.quiet, unit="B") as bar:
        streamed = stream_csv(
            args.logs,
            parse_columns(args.columns),
            units=options["units"],
            accelerometer_units=options["accelerometer_units"],
            progress=lambda path, done, total: bar(done, total, os.path.basename(path)),
        )
    if streamed.stride > 1:
        print(
            f"rumbo: note: fitted all {streamed.rows:,} rows; quality and trust checks (and --refine) "
            f"use every {streamed.stride}th row ({len(streamed.thinned):,} rows)",
            file=sys.stderr,
        )
    return streamed
