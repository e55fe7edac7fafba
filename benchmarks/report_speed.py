"""Report: what drawing costs next to fitting, side by side in one process.

On the bundled demo sweep (3000 samples) and table run (450 samples), 5 interleaved rounds (each
round runs every step once; ratios per round, median and range):

1. fit + assess only (what ``rumbo fit`` does);
2. the report without a reference (4 figures);
3. the report with the table run as reference (8 figures with rumbo.orientation.heading);
4. one 3-D figure at MAX_POINTS samples against the same figure with every sample of a
   30 000-sample log (thinning is for legibility; this shows what it saves in time).

Ratios are the point; absolute times depend on the machine.

Run: ``.venv/bin/python benchmarks/report_speed.py`` (``--check``: 1 round; ``--write``: into BENCHMARKS.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo import plot
from rumbo.assess.quality import assess
from rumbo.fit import EllipsoidCalibrator
from rumbo.pipeline import calibrate
from rumbo.report import build_report
from rumbo.seed_study import run_demo


def main() -> None:
    args = _harness.parser(__doc__).parse_args()
    rounds = 1 if args.check else 5
    with _harness.section(args, __file__, packages=("matplotlib",)):
        measure(rounds)


def measure(rounds: int) -> None:
    demo = run_demo()
    sweep, table = demo.sweep, demo.table
    fitted = calibrate(sweep)
    calibration = demo.fits[0].calibration
    big = np.tile(sweep.magnetometer, (10, 1))

    def fit_only():
        calibration = EllipsoidCalibrator().fit(sweep.magnetometer).calibration_
        assess(calibration, sweep.magnetometer)

    times = _harness.interleaved(
        {
            "fit + assess": fit_only,
            "report, no reference (4 figures)": lambda: build_report(sweep, fitted),
            "report with reference (8 figures)": lambda: build_report(sweep, fitted, reference=table),
            f"one 3-D figure, {plot.MAX_POINTS} of {len(big)} samples drawn": lambda: plot.figure_png(
                plot.calibrated_sphere(big, calibration)
            ),
            f"the same figure, all {len(big)} samples": lambda: plot.figure_png(
                plot.calibrated_sphere(big, calibration, max_points=None)
            ),
        },
        rounds,
    )
    names = list(times)
    print(f"{rounds} interleaved rounds after a warm-up round; ratio per round, median (min–max):\n")
    print("| step | time (median) | ÷ fit + assess | ÷ the thinned figure |\n| --- | ---: | ---: | ---: |")
    for name in names:
        by_fit = _harness.spread(_harness.ratios(times, name, names[0]))
        by_figure = _harness.spread(_harness.ratios(times, name, names[3])) if name in names[3:] else ""
        print(f"| {name} | {1e3 * float(np.median(times[name])):.1f} ms | {by_fit} | {by_figure} |")


if __name__ == "__main__":
    main()
