"""``rumbo demo``: the main job on the bundled recording, with a readable summary."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from ..demo import run_demo
from ..errors import OutputError
from ..io import write_delimited
from ..io.atomic import write_text_atomic
from .common import json_text
from .demo_report import write_demo_report
from .progress import add_quiet_argument
from .summary import format_calibration, format_quality

INTRO = """\
rumbo demo: the seed's magnetometer study, on a simulated copy of its experiment
  an HMC5883 magnetometer (counts) on a Mongoose IMU at Montevideo, 2012 (23.1 uT, dip -39.9 deg);
  {n_sweep} samples of a hand-tumbled sweep, and {n_table} samples at the seed's 18 table positions.
  The seed's second method: fit an ellipsoid, map it onto the unit sphere, K in two forms."""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="calibrate the bundled recording and explain the numbers",
        description="Run the main job on the bundled demo recording and write its outputs to a folder.",
    )
    parser.add_argument(
        "--output-dir", default="rumbo-demo", metavar="DIR", help="folder for the outputs (default: ./rumbo-demo)"
    )
    add_quiet_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    result = run_demo()
    folder = Path(args.output_dir)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create output folder {folder}: {exc.strerror}") from None
    lines = [INTRO.format(n_sweep=len(result.sweep), n_table=len(result.table)), ""]
    for fit in result.fits:
        name = f"calibration-{fit.form}.json"
        document = {**fit.calibration.to_dict(), "quality": fit.quality_sweep.to_dict(), "source": "bundled demo sweep"}
        write_text_atomic(folder / name, json_text(document))
        calibrated = fit.calibration.apply(result.sweep.magnetometer)
        write_delimited(
            folder / f"sweep-calibrated-{fit.form}.csv",
            {"mx": calibrated[:, 0], "my": calibrated[:, 1], "mz": calibrated[:, 2]},
        )
        lines += [
            f"== K {fit.form} " + "=" * (60 - len(fit.form)),
            format_calibration(fit.calibration),
            "-- on the sweep it was fitted to",
            format_quality(fit.quality_sweep),
            "-- applied to the 18 table positions (data it never saw; their few directions say nothing of coverage)",
            f"sphere radius     {fit.quality_table.sphere.radius:.4f}, radius error std "
            f"{fit.quality_table.sphere.radius_error_std:.2e}, radial spread {fit.quality_table.radial_spread_percent:.2f} %",
            f"frame turned      {fit.rotation_from_truth_deg:.2f} deg from the true body frame "
            "(known here because the data is simulated)",
            f"written           {folder / name}",
            "",
        ]
    symmetric, cholesky = result.fits
    lines += [
        "What the numbers say",
        f"  Both forms make the same sphere (radius spread {symmetric.quality_sweep.radial_spread_percent:.2f} % vs "
        f"{cholesky.quality_sweep.radial_spread_percent:.2f} %): the ellipsoid fixes only K^T K.",
        f"  They differ by a rotation: the symmetric K turns the frame {symmetric.rotation_from_truth_deg:.1f} deg "
        f"from the body (the sensor's real mounting error), the seed's Cholesky K {cholesky.rotation_from_truth_deg:.1f} deg.",
        "  A rotation of the frame is a heading error; aligning the calibrated frame to the body needs",
        "  an accelerometer or known poses, which no ellipsoid fit alone can give.",
    ]
    lines += write_demo_report(folder, result, shlex.join(getattr(args, "command_line", ["rumbo", "demo"])), quiet=args.quiet)
    lines += [f"Outputs are in {folder}/"]
    text = "\n".join(lines) + "\n"
    write_text_atomic(folder / "summary.txt", text)
    print(text, end="")
    return 0
