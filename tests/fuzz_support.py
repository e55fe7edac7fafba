"""What the fuzz tests share: hypothesis settings, case counts, and the ``rumbo fit`` property.

``make test`` runs each fuzzer with its small default count; ``make fuzz`` sets
``RUMBO_FUZZ_CASES=10000``, which raises every fuzzer to at least that many cases.
"""

from __future__ import annotations

import contextlib
import io
import os
import warnings
from pathlib import Path

from hypothesis import HealthCheck

from rumbo.cli import main

__all__ = ["FAST", "cases", "run_fit"]

#: Deterministic (CI is reproducible), no example database, no deadline: the binary
#: parsers' first call imports their library.
FAST = dict(derandomize=True, database=None, deadline=None, suppress_health_check=list(HealthCheck))


def cases(default: int) -> int:
    """The number of cases a fuzzer runs: ``default``, or ``RUMBO_FUZZ_CASES`` when larger."""
    return max(default, int(os.environ.get("RUMBO_FUZZ_CASES", "0")))


def run_fit(folder: Path, content: bytes, options: list[str], suffix: str = ".csv") -> None:
    """``rumbo fit`` on ``content`` exits 0 with its output written, or 2 with one
    ``rumbo: error:`` line (after any ``rumbo: note:`` lines) and no output file, not even
    a temporary; never an internal error (1), a traceback or a numpy warning."""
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
        errors = [line for line in message.splitlines() if not line.startswith("rumbo: note: ")]
        assert len(errors) == 1 and errors[0].startswith("rumbo: error: "), message
        assert not output.exists() and not list(folder.glob(".cal.json.*"))
    else:
        assert output.exists()
