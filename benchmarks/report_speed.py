"""Report: what drawing costs next to fitting, side by side in one process.

On the bundled demo sweep (3000 samples) and table run (450 samples), best of 3:

1. fit + assess only (what ``rumbo fit`` does);
2. the report without a reference (4 figures);
3. the report with the table run as reference (8 figures with rumbo.orientation.heading);
4. one 3-D figure at MAX_POINTS samples against the same figure with every sample of a
   30 000-sample log (thinning is for legibility; this shows what it saves in time).

Ratios are the point; absolute times depend on the machine.

Run: ``.venv/bin/python benchmarks/report_speed.py``.
"""

from __future__ import annotations

import numpy as np
from heading import best_of  # benchmarks/heading.py: the same best-of-N timer

from rumbo import plot
from rumbo.assess.quality import assess
from rumbo.fit import EllipsoidCalibrator
from rumbo.pipeline import calibrate
from rumbo.report import build_report
from rumbo.seed_study import run_demo


def main() -> None:
    demo = run_demo()
    sweep, table = demo.sweep, demo.table
    fitted = calibrate(sweep)
    build_report(sweep, fitted)  # warm up: imports matplotlib, fonts

    def fit_only():
        calibration = EllipsoidCalibrator().fit(sweep.magnetometer).calibration_
        assess(calibration, sweep.magnetometer)

    fit_time = best_of(fit_only, 3)
    plain = best_of(lambda: build_report(sweep, fitted), 3)
    with_reference = best_of(lambda: build_report(sweep, fitted, reference=table), 3)
    print(f"fit + assess                  {1e3 * fit_time:8.1f} ms   1.0x")
    print(f"report, no reference          {1e3 * plain:8.1f} ms   {plain / fit_time:6.0f}x")
    print(f"report with reference         {1e3 * with_reference:8.1f} ms   {with_reference / fit_time:6.0f}x")

    calibration = demo.fits[0].calibration
    big = np.tile(sweep.magnetometer, (10, 1))
    thinned = best_of(lambda: plot.figure_png(plot.calibrated_sphere(big, calibration)), 3)
    full = best_of(lambda: plot.figure_png(plot.calibrated_sphere(big, calibration, max_points=None)), 3)
    print(f"3-D figure, {plot.MAX_POINTS} of {len(big)} samples {1e3 * thinned:8.1f} ms   1.0x")
    print(f"3-D figure, all {len(big)} samples  {1e3 * full:8.1f} ms   {full / thinned:6.1f}x")


if __name__ == "__main__":
    main()
