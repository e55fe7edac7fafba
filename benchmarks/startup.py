"""Start-up: ``rumbo --version`` and ``rumbo fit`` on 300 samples beside ``python -c pass``
(and ``import numpy``, the floor of any command that computes).

Each command is a fresh interpreter (a subprocess), run round-robin, ``REPEATS`` rounds,
so they are timed under the same machine load; the table gives each one's best and median
time, its ratio to ``python -c pass`` (the interpreter's own start-up) per round (median and
range), then what the issue's targets (``rumbo --version`` ≤ 0.3 s, ``rumbo fit`` on 300
samples ≤ 0.8 s, absolute times: read them with the load average) say of the best time.

``--baseline PYTHON`` also times both rumbo commands with another installation's
interpreter (e.g. a checkout before this change), in the same round-robin.

Run: ``.venv/bin/python benchmarks/startup.py [--repeats N] [--baseline PYTHON]`` (``--check``: 2 rounds;
``--write``: into BENCHMARKS.md).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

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
        times: dict[str, list[float]] = {name: [] for name in commands}
        for _ in range(repeats):
            for name, command in commands.items():
                times[name].append(_seconds(command))
    print(f"{repeats} rounds, round-robin:\n")
    print("| command | best [s] | median [s] | ÷ `python -c pass` per round | target [s], of the best |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, seconds in times.items():
        best = min(seconds)
        target = TARGETS.get(name)
        verdict = "" if target is None else f"{target:g} ({'met' if best <= target else 'missed'})"
        ratio = _harness.spread(_harness.ratios(times, name, "`python -c pass`"))
        print(f"| {name} | {best:.3f} | {float(np.median(seconds)):.3f} | {ratio} | {verdict} |")


if __name__ == "__main__":
    options = _harness.parser(__doc__)
    options.add_argument("--repeats", type=int, help=f"rounds (default {REPEATS}; 2 with --check)")
    options.add_argument("--baseline", metavar="PYTHON", help="another installation's interpreter to time beside")
    arguments = options.parse_args()
    with _harness.section(arguments, __file__):
        main(arguments.repeats or (2 if arguments.check else REPEATS), arguments.baseline)
