"""Shared by the report tests: a simulated sweep and table run, and an HTML outline."""

from __future__ import annotations

import dataclasses
import functools
import html.parser

import numpy as np

from rumbo.io import SensorLog
from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, recording_columns, simulate_recording

REFERENCE_NAMES = ("yaw_deg", "pitch_deg", "roll_deg")


def as_log(recording, source: str) -> SensorLog:
    columns = recording_columns(recording)
    return SensorLog(
        magnetometer=recording.magnetometer,
        accelerometer=recording.accelerometer,
        extra={name: columns[name] for name in REFERENCE_NAMES},
        source=source,
    )


def seed_runs(noise: bool = True, sweep_samples: int = 1200, per_pose: int = 10):
    """A tumbled sweep and the 18 table poses of the seed's magnetometer (optionally noise-free)."""
    sensor = SEED_MAGNETOMETER if noise else dataclasses.replace(SEED_MAGNETOMETER, noise=0.0, quantise=False)
    accelerometer = Accelerometer(noise=0.004 if noise else 0.0)
    sweep = simulate_recording(sensor, n=sweep_samples, attitude="tumble", accelerometer=accelerometer, seed=11)
    table = simulate_recording(sensor, n=18 * per_pose, attitude="table", accelerometer=accelerometer, seed=12)
    return sweep, table


@functools.lru_cache(maxsize=1)
def reference_report():
    """One report with a reference run, built once for every test module that reads it."""
    from rumbo.pipeline import calibrate
    from rumbo.report import build_report

    sweep, table = seed_runs()
    log = as_log(sweep, "sweep.csv")
    return build_report(
        log,
        calibrate(log),
        reference=as_log(table, "table <positions>.csv"),
        command="rumbo report sweep.csv --reference 'table <positions>.csv'",
    )


@dataclasses.dataclass
class Outline(html.parser.HTMLParser):
    """Ids, image sources, links, meta tags and text of a page."""

    def __post_init__(self) -> None:
        super().__init__()
        self.ids: list[str] = []
        self.images: list[str] = []
        self.links: list[str] = []
        self.meta: list[dict] = []
        self.sections: list[str] = []
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        if "id" in attributes:
            self.ids.append(attributes["id"])
        if tag == "section":
            self.sections.append(attributes.get("id"))
        if tag == "img":
            self.images.append(attributes["src"])
        if "href" in attributes:
            self.links.append(attributes["href"])
        if "src" in attributes and tag != "img":
            self.links.append(attributes["src"])
        if tag == "meta":
            self.meta.append(attributes)

    def handle_data(self, data):
        self.text.append(data)


def outline(page: str) -> Outline:
    parser = Outline()
    parser.feed(page)
    parser.close()
    return parser


def section_text(page: str, identifier: str) -> str:
    start = page.index(f'<section id="{identifier}">')
    return page[start : page.index("</section>", start)]


def strict_parse(page: str):
    """Parse with html5lib in strict mode: any HTML5 parse error raises."""
    import html5lib

    return html5lib.HTMLParser(strict=True, namespaceHTMLElements=False).parse(page)


__all__ = ["as_log", "seed_runs", "reference_report", "outline", "section_text", "strict_parse", "np"]
