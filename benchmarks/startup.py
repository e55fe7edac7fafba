"""Start-up: ``rumbo --version`` and ``rumbo fit`` on 300 samples beside ``python -c pass``
(and ``import numpy``, the floor of any command that computes).

Each command is a fresh interpreter (a subprocess), run round-robin, best of ``REPEATS``,
so the three are timed under the same machine load; the table gives each time and its
ratio to ``python -c pass`` (the interpreter's own start-up), then what the issue's
targets (``rumbo --version`` ≤ 0.3 s, ``rumbo fit`` on 300 samples ≤ 0.8 s) say.

``--baseline PYTHON`` also times both rumbo commands with another installation's
interpreter (e.g. a checkout before this change), in the same round-robin.

Run: ``.venv/bin/python benchmarks/startup.py [--repeats N] [--baseline PYTHON]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPEATS = 10
TARGETS = {"`rumbo --version`": 0.3, "`rumbo fit` on 300 samples": 0.8}


def _log(folder: Path) -> Path:
    """300 samples of an ICM-20948-like magnetometer in counts (a hand-turned calibration log)."""
    rng = np.random.default_rng(14)
    directions = rng.normal(size=(300, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    samples = np.round(directions * [330.0, 310.0, 300.0] + [-20.0, 55.0, -120.0] + rng.normal(0, 2, (300, 3)))
    path = folder / "log.csv"
    np.savetxt(path, samples, fmt="%.0f", delimiter=",", header="mx,my,mz", comments="")
    return path


def _seconds(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main(repeats: int = REPEATS, baseline: str | None = None) -> None:
    with tempfile.TemporaryDirectory() as folder:
        log = _log(Path(folder))
        commands = {
            "`python -c pass`": [sys.executable, "-c", "pass"],
            "`python -c 'import numpy'`": [sys.executable, "-c", "import numpy"],  # what any computing command costs
        }
        for python, label in ((sys.executable, ""), (baseline, " (baseline)")):
            if python is not None:
                commands[f"`rumbo --version`{label}"] = [python, "-m", "rumbo.cli", "--version"]
                commands[f"`rumbo fit` on 300 samples{label}"] = [python, "-m", "rumbo.cli", "fit", str(log), "--quiet"]
        best = dict.fromkeys(commands, np.inf)
        for _ in range(repeats):
            for name, command in commands.items():
                best[name] = min(best[name], _seconds(command))
    floor = best["`python -c pass`"]
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}, best of {repeats}\n")
    print("| command | time [s] | ÷ `python -c pass` | target [s] |")
    print("| --- | ---: | ---: | ---: |")
    for name, seconds in best.items():
        target = TARGETS.get(name)
        verdict = "" if target is None else f"{target:g} ({'met' if seconds <= target else 'missed'})"
        print(f"| {name} | {seconds:.3f} | {seconds / floor:.1f} | {verdict} |")


if __name__ == "__main__":
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--repeats", type=int, default=REPEATS)
    options.add_argument("--baseline", metavar="PYTHON", help="another installation's interpreter to time beside")
    arguments = options.parse_args()
    main(arguments.repeats, arguments.baseline)
