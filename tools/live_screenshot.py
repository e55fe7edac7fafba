"""The README's picture of rumbo live: docs/images/live.png.

Runs ``rumbo live --simulate`` at 10x real time, opens it in Debian's Chromium (Playwright),
waits until the sphere is mostly filled and the verdict is good, and saves a screenshot
reduced to a 128-colour palette (under 200 KB). Run: ``.venv/bin/python tools/live_screenshot.py``.
"""

from __future__ import annotations

import io
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images" / "live.png"


def main() -> int:
    from PIL import Image
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, "-m", "rumbo.cli", "live", "--simulate", "--speed", "10", "--seed", "3"]
        process = subprocess.Popen(
            [*command, "--no-browser", "-o", folder], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
        )
        url = next(m.group(1) for line in process.stdout if (m := re.search(r"open (http\S+)", line)))
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(
                executable_path="/usr/bin/chromium", args=["--enable-unsafe-swiftshader"]
            )
            page = browser.new_page(viewport={"width": 1280, "height": 820})
            page.goto(url)
            page.wait_for_function(
                "() => window.rumbo.fit && window.rumbo.fit.verdict === 'good' && window.rumbo.fit.coverage.fraction >= 0.9",
                timeout=180_000,
            )
            page.wait_for_timeout(1500)
            png = page.screenshot()
            browser.close()
        process.terminate()
        process.wait()
    image = Image.open(io.BytesIO(png)).convert("RGB").quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    image.save(OUT, optimize=True)
    print(f"{OUT}: {OUT.stat().st_size // 1024} KB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
