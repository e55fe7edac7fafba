"""The demo's report: ``report.html`` and its figures as PNG files, for the bundled data."""

from __future__ import annotations

import dataclasses
from pathlib import Path


from .._optional import MissingExtraError, require
from ..demo import DemoResult
from ..errors import OutputError
from ..io.atomic import open_atomic
from .progress import ProgressBar

__all__ = ["write_demo_report"]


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
    with ProgressBar("rumbo demo report", quiet=quiet) as bar:
        report = build_report(
            dataclasses.replace(result.sweep, source="the bundled demo sweep (montevideo_sweep.csv)"),
            calibration=fit.calibration,
            quality=result.trusted,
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
