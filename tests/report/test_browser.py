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
