"""Open a report in a real headless browser (Debian's chromium) and check it renders.

Skipped when chromium is not installed (``apt-get install chromium``), and fails instead
under ``RUMBO_REQUIRE_TOOLCHAINS=1`` (CI, after ``tools/install_toolchains.sh`` installed
it), so the check cannot go missing there; docs/report.md describes the same check by hand.
"""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

pytest.importorskip("matplotlib")

from support.report_helpers import reference_report  # noqa: E402

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)


def test_report_renders_in_headless_chromium(tmp_path):
    import matplotlib.image

    if CHROMIUM is None:
        reason = "chromium is not installed (apt-get install -y chromium, or tools/install_toolchains.sh)"
        if os.environ.get("RUMBO_REQUIRE_TOOLCHAINS") == "1":
            pytest.fail(reason + " (RUMBO_REQUIRE_TOOLCHAINS=1)")
        pytest.skip(reason)

    page = tmp_path / "report.html"
    reference_report().save(page)
    shot = tmp_path / "shot.png"
    home = tmp_path / "home"  # a throw-away profile: nothing of the user's is read or written
    home.mkdir()
    run = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--no-first-run",
            f"--user-data-dir={home / 'profile'}",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1200,7000",
            f"--screenshot={shot}",
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "HOME": str(home)},
        check=False,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    # The page forbids every network request (its content-security policy); a blocked
    # request or a script error would be logged to the console.
    for failure in ("Refused to", "Uncaught", "Failed to load resource", ":CONSOLE("):
        assert failure not in run.stderr, run.stderr[-2000:]
    image = matplotlib.image.imread(shot)[..., :3]
    assert image.shape[:2] == (7000, 1200)
    # The first plot draws raw samples in matplotlib's tab:red (214, 39, 40) at 60 %
    # opacity on white: (230, 125, 126) where one sample is, darker where they overlap.
    # Only the plots use that colour (text and badges are darker), so finding it shows the PNGs
    # were decoded and drawn.
    reddish = (image[..., 0] > 0.8) & (image[..., 1] < 0.6) & (image[..., 2] < 0.6)
    assert reddish.sum() > 200


#: Widths the report must fit without a table, code block or the page scrolling sideways.
LAYOUT_WIDTHS = (1280, 800)

#: Every table, code block and the page: [what, section, scrollWidth, clientWidth] where the content
#: is wider than its box, and [what, section, right edge, body's right edge] where a box sticks out.
_OVERFLOWS = """() => {
  const found = [], where = el => (el.closest('section') || {}).id || '';
  for (const el of [document.documentElement, document.body, ...document.querySelectorAll('table, pre')])
    if (el.scrollWidth > el.clientWidth) found.push([el.tagName, where(el), el.scrollWidth, el.clientWidth]);
  const right = document.body.getBoundingClientRect().right + 0.5;
  for (const el of document.querySelectorAll('table, pre, code, figure, img, p'))
    if (el.getBoundingClientRect().right > right)
      found.push([el.tagName + ' outside', where(el), el.getBoundingClientRect().right, right]);
  return found;
}"""


def _long_report():
    """A report whose values are long: a path without a break, a long command, the exports, and the
    heading error over time of a 50 000-sample log."""
    import numpy as np

    from rumbo.assess.orientation_errors import OrientationErrors
    from rumbo.pipeline import MotionComparison, calibrate
    from rumbo.report import build_report

    from support.report_helpers import as_log, seed_runs

    sweep, table = seed_runs()
    folder = "/data/" + "vehicle_42_flight_logs_" * 6
    log = as_log(sweep, folder + "sweep_recorded_with_the_board_upside_down.csv")
    n, rng = 50_000, np.random.default_rng(3)
    time = np.arange(n) / 100.0

    def errors(scale):
        heading = scale * (np.sin(time / 30.0) + rng.normal(0.0, 1.0, n))
        rms = float(np.sqrt(np.mean(heading**2)))
        return OrientationErrors(rms, float(np.abs(heading).max()), 0.0, rms, rms, n, 0, heading, np.abs(heading))

    motion = MotionComparison(
        "vqf", {name: {field: errors(scale) for field, scale in (("raw", 3.0), ("calibrated", 0.3))}
                for name in ("vqf", "none")}, time
    )  # fmt: skip
    command = f"rumbo report {folder}sweep.csv --reference {folder}table.csv " + " ".join(
        f"--option-{k} {'value' * 8}" for k in range(12)
    )
    return build_report(
        log, calibrate(log), reference=as_log(table, folder + "table.csv"), motion=motion, command=command
    )


def test_no_table_or_code_block_runs_past_the_page(tmp_path):
    """At 1280 and 800 px, in Chromium driven by Playwright: nothing is wider than its box or the page
    (tables wrap their cells, code blocks wrap their lines rather than clip them)."""
    if CHROMIUM is None:
        _missing("chromium is not installed (apt-get install -y chromium, or tools/install_toolchains.sh)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("playwright is not installed (pip install -e '.[test]')")
    import matplotlib.image

    page_path = tmp_path / "report.html"
    _long_report().save(page_path)
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--enable-unsafe-swiftshader"])
        try:
            for width in LAYOUT_WIDTHS:
                page = browser.new_page(viewport={"width": width, "height": 900})
                page.goto(page_path.as_uri())
                assert page.evaluate(_OVERFLOWS) == [], width
                assert page.locator("pre").count() >= 4 and page.locator("table").count() >= 3
                assert page.locator("#figure-heading-error-over-time img").count() == 1
                shot = tmp_path / f"report-{width}.png"
                page.screenshot(path=str(shot), full_page=True)
                assert matplotlib.image.imread(shot).shape[1] == width  # the full page is no wider
                page.close()
        finally:
            browser.close()


def _missing(reason: str) -> None:
    if os.environ.get("RUMBO_REQUIRE_TOOLCHAINS") == "1":
        pytest.fail(reason + " (RUMBO_REQUIRE_TOOLCHAINS=1)")
    pytest.skip(reason)
