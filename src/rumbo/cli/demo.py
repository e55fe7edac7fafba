"""``rumbo demo``: the main job on the bundled recording, with a readable summary."""

from __future__ import annotations

import argparse
import dataclasses
import shlex
from pathlib import Path

import numpy as np

from .._optional import MissingExtraError, require
from ..errors import OutputError
from ..io import write_delimited
from ..io.atomic import open_atomic, write_text_atomic
from ..pipeline import Result
from ..seed_study import DEMO_SITE, DemoResult, run_demo
from .commands import add_command
from .common import add_force_argument, check_outputs, json_text
from .progress import ProgressBar
from .text import format_calibration, format_quality

INTRO = """\
rumbo demo: the seed's magnetometer study, on a simulated copy of its experiment
  an HMC5883 magnetometer (counts) on a Mongoose IMU, mounted 3.3 deg off the body axes;
  {n_sweep} samples of a hand-tumbled sweep and {n_table} samples at the seed's 18 table positions, with accelerometer;
  the site: Montevideo, {date} ({edition}): {total:.2f} uT, inclination {inclination:.1f} deg, declination {declination:.2f} deg."""

HEADER = (
    "calibration                                 sphere fit of the sweep (seed 1.4.3)   frame vs   true heading error at the\n"
    "                                            radius   error std   |centre|          body       18 table poses: mean, std, max"
)

MEANING = """\
What the numbers say
  Every calibration makes the sweep a unit sphere to within the sensor's noise (error std ~0.0099): the sphere
  fit cannot tell them apart, and it cannot see how the sensor sits on the body.
  The ellipsoid fixes only K^T K. The symmetric K keeps the sensor's own mounting error ({symmetric:.1f} deg); the
  seed's upper-triangular K adds its own rotation on top ({cholesky:.1f} deg): both are heading errors.
  The seed's first method (known poses) and rumbo's gravity alignment (the dip is the same in every
  orientation) turn the frame onto the body ({orientations:.2f} and {gravity:.2f} deg): the heading error's bias goes away
  and what remains is noise. The seed, on its real board, measured mean -4.61 / std 3.83 deg (method 1)
  and -7.10 / 3.28 deg (method 2)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "demo",
        description="Run the main job on the bundled demo recording and write its outputs to a folder.",
    )
    parser.add_argument(
        "--output-dir", default="rumbo-demo", metavar="DIR", help="folder for the outputs (default: ./rumbo-demo)"
    )
    add_force_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    folder = Path(args.output_dir)
    fits = ("cholesky", "symmetric", "orientations", "gravity")  # the names of run_demo's fits
    written = ["summary.txt", "report.html", "sweep-calibrated.csv", *(f"calibration-{name}.json" for name in fits)]
    check_outputs(args, [folder / name for name in written])
    result = run_demo()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create output folder {folder}: {exc.strerror}") from None
    site = result.site
    lines = [
        INTRO.format(
            n_sweep=len(result.sweep), n_table=len(result.table), date=DEMO_SITE["date"],
            edition=site.model, total=site.total_nT / 1000, inclination=site.inclination_deg,
            declination=site.declination_deg,
        ),
        "",
        HEADER,
    ]  # fmt: skip
    for fit in result.fits:
        sphere, heading = fit.quality_sweep.sphere, fit.heading
        lines.append(
            f"{fit.label:43s} {sphere.radius:7.4f}   {sphere.radius_error_std:9.4f}   {np.linalg.norm(sphere.centre):8.4f}"
            f"          {fit.rotation_from_truth_deg:5.2f} deg  {heading.mean_deg:+6.2f} {heading.std_deg:6.2f} {heading.max_abs_deg:6.2f} deg"
        )
        name = f"calibration-{fit.name}.json"
        document = {
            **fit.calibration.to_dict(),
            "quality": fit.quality_sweep.to_dict(),
            "source": "bundled demo recording",
        }
        write_text_atomic(folder / name, json_text(document))
    best = result.fit("gravity")
    calibrated = best.calibration.apply(result.sweep.magnetometer)
    write_delimited(
        folder / "sweep-calibrated.csv", {"mx": calibrated[:, 0], "my": calibrated[:, 1], "mz": calibrated[:, 2]}
    )
    lines += [
        "(frame vs body is known here because the data is simulated)",
        "",
        f"== the recommended calibration: {best.label} " + "=" * 20,
        format_calibration(best.calibration),
        format_quality(result.trusted, best.calibration.raw_units),
        "",
        MEANING.format(**{fit.name: fit.rotation_from_truth_deg for fit in result.fits}),
        "",
        f"calibrations      {', '.join(f'calibration-{fit.name}.json' for fit in result.fits)}",
        "calibrated sweep  sweep-calibrated.csv (the recommended calibration)",
    ]
    lines += write_demo_report(
        folder, result, shlex.join(getattr(args, "command_line", ["rumbo", "demo"])), quiet=args.quiet
    )
    lines += [f"Outputs are in {folder}/"]
    text = "\n".join(lines) + "\n"
    write_text_atomic(folder / "summary.txt", text)
    print(text, end="")
    return 0


def write_demo_report(folder: Path, result: DemoResult, command: str, *, quiet: bool = False) -> list[str]:
    """Write ``folder/report.html`` and ``folder/figures/*.png``; returns summary lines.

    The report judges the recommended (gravity-aligned) fit on the sweep, with the table
    positions as the known-orientation reference and the site's WMM declination.
    """
    try:
        require("matplotlib", "plot", "the demo's report.html")
    except MissingExtraError as exc:
        return [f"report            not written: {exc}"]
    from ..report import build_report

    fit = result.fit("gravity")
    sweep = dataclasses.replace(result.sweep, source="the bundled demo sweep (montevideo_sweep.csv)")
    with ProgressBar("rumbo demo report", quiet=quiet) as bar:
        report = build_report(
            sweep,
            Result(calibration=fit.calibration, quality=result.trusted, source=sweep.source),
            reference=dataclasses.replace(result.table, source="the bundled table positions (montevideo_table.csv)"),
            declination_deg=result.site.declination_deg,
            command=command,
            title=f"rumbo demo: the seed's magnetometer study — {fit.label}",
            progress=bar,
        )
    figures = folder / "figures"
    try:
        figures.mkdir(exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create folder {figures}: {exc.strerror}") from None
    for item in report.figures:
        with open_atomic(figures / f"{item.name}.png", "wb") as stream:
            stream.write(item.png)
    report.save(folder / "report.html")
    return [f"report            {folder / 'report.html'} (figures in {figures}/)"]
