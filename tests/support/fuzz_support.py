"""What the fuzz tests share: hypothesis settings, case counts, and the ``rumbo fit`` property.

``make test`` runs each fuzzer with its small default count; ``make fuzz`` sets
``RUMBO_FUZZ_CASES=10000``, which raises every fuzzer to at least that many cases.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import os
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck

from rumbo.cli import main

__all__ = ["FAST", "cases", "run_fit", "check_signals_shape"]

#: Deterministic (CI is reproducible), no example database, no deadline: the binary
#: parsers' first call imports their library.
FAST = dict(derandomize=True, database=None, deadline=None, suppress_health_check=list(HealthCheck))


def cases(default: int) -> int:
    """The number of cases a fuzzer runs: ``default``, or ``RUMBO_FUZZ_CASES`` when larger."""
    return max(default, int(os.environ.get("RUMBO_FUZZ_CASES", "0")))


def run_fit(folder: Path, content: bytes, options: list[str], suffix: str = ".csv") -> None:
    """``rumbo fit`` on ``content`` exits 0 with its output written, or 2 with one
    ``rumbo: error:`` line (after any ``rumbo: note:`` and one-line ``rumbo: warning:`` lines:
    a damaged file's numbers can be odd data that rumbo warns about, such as a MATLAB file's
    gyroscope turned too fast) and no output file, not even a temporary; never an internal
    error (1), a traceback or a numpy warning."""
    log = folder / f"log{suffix}"
    log.write_bytes(content)
    output = folder / "cal.json"
    output.unlink(missing_ok=True)
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err), warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # numpy's would reach the user's terminal: exit 1 here
        try:
            status = main(["fit", str(log), "-o", str(output), *options])
        except SystemExit as stop:  # argparse usage errors
            status = stop.code
    message = err.getvalue()
    assert status in (0, 2), message
    if status == 2:
        errors = [line for line in message.splitlines() if not line.startswith(("rumbo: note: ", "rumbo: warning: "))]
        assert len(errors) == 1 and errors[0].startswith("rumbo: error: "), message
        assert not output.exists() and not list(folder.glob(".cal.json.*"))
    else:
        assert output.exists()


#: Per-sample signals and the width of their rows (1 for a plain array of N values).
_WIDTHS = {"accelerometer": 3, "gyroscope": 3, "attitude": 4, "position": 3, "current": 1, "throttle": 1}


def check_signals_shape(log) -> None:
    """The signals beside the magnetometer are well formed: one row per sample; the
    gyroscope finite; the attitude unit quaternions or NaN rows; position, current and
    throttle finite or NaN (never infinite), throttle within 0..1; a timezone-aware UTC
    start; metadata of strings."""
    n = len(log)
    for name, width in _WIDTHS.items():
        values = getattr(log, name)
        if values is None:
            continue
        assert values.shape == ((n,) if width == 1 else (n, width)), (name, values.shape)
        assert not np.isinf(values).any(), name
    if log.gyroscope is not None:
        assert np.isfinite(log.gyroscope).all()
    if log.attitude is not None:
        known = np.isfinite(log.attitude).all(axis=1)
        assert np.isnan(log.attitude[~known]).all(), "partly NaN attitude rows"
        np.testing.assert_allclose(np.linalg.norm(log.attitude[known], axis=1), 1.0, atol=1e-6)
        assert log.attitude_source
    if log.throttle is not None:
        known = log.throttle[np.isfinite(log.throttle)]
        assert ((known >= 0) & (known <= 1)).all()
    assert log.start_utc is None or (
        isinstance(log.start_utc, datetime.datetime) and log.start_utc.utcoffset() == datetime.timedelta(0)
    )
    assert all(isinstance(key, str) and isinstance(value, str) for key, value in log.metadata.items())
