"""The page in a real browser: Playwright driving Debian's Chromium against ``rumbo live``.

Fast on purpose: the simulator and the replay run at many times real time.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.io import write_delimited
from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, recording_columns, simulate_recording
from rumbo.sim.faults import near_magnet, segment

WAIT_MS = 60_000


@pytest.fixture
def page(chromium):
    context = chromium.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("requestfailed", lambda request: errors.append(f"failed: {request.url}"))
    yield page
    context.close()
    assert not errors, errors


def _number(page, selector: str) -> float:
    return float(page.locator(selector).get_attribute("data-value"))


def test_the_sphere_fills_the_fit_converges_and_save_is_rumbo_fit(live, page, tmp_path):
    server = live("--simulate", "--speed", "15", "--duration", "60")
    requests: list[str] = []
    page.on("request", lambda request: requests.append(request.url))
    page.goto(server.url)
    page.wait_for_function(
        "() => window.rumbo.count > 300 && window.rumbo.fit && window.rumbo.fit.coverage", timeout=WAIT_MS
    )
    early_count, early_coverage = _number(page, "#count"), _number(page, "#coverage")
    page.wait_for_function("() => document.getElementById('verdict').textContent === 'good'", timeout=WAIT_MS)
    page.wait_for_function("() => window.rumbo.status && window.rumbo.status.source.state === 'ended'", timeout=WAIT_MS)
    page.wait_for_function("() => window.rumbo.fit.count === 6000 && window.rumbo.count === 6000", timeout=WAIT_MS)
    assert _number(page, "#count") == 6000 > early_count
    assert _number(page, "#coverage") > early_coverage and _number(page, "#coverage") >= 0.9
    assert page.locator("#numbers tr").count() > 8
    assert page.evaluate("window.rumbo.drawn") > 0  # three.js drew the views
    page.click("#save")
    page.wait_for_function("() => document.getElementById('saved').dataset.file", timeout=WAIT_MS)
    saved = server.folder / page.locator("#saved").get_attribute("data-file")
    out = tmp_path / "fit.json"
    assert main(["fit", str(server.folder / "session.csv"), "-o", str(out), "--quiet"]) == 0
    assert saved.read_text() == out.read_text()
    assert json.loads(saved.read_text())["quality"]["verdict"] == "good"
    page.click("#export-c-header")
    page.wait_for_function("() => !document.getElementById('export-text').hidden", timeout=WAIT_MS)
    assert "rumboCalibration" in page.locator("#export-text").text_content()
    assert all(url.startswith(server.base) for url in requests), requests  # nothing from the network


def test_a_reconnected_page_gets_the_state_back(live, page):
    server = live("--simulate", "--speed", "20", "--duration", "20")
    page.goto(server.url)
    page.wait_for_function("() => window.rumbo.status && window.rumbo.status.source.state === 'ended'", timeout=WAIT_MS)
    page.wait_for_function("() => window.rumbo.count === 2000 && window.rumbo.fit.count === 2000", timeout=WAIT_MS)
    page.reload()
    page.wait_for_function(
        "() => window.rumbo.count === 2000 && window.rumbo.fit && window.rumbo.fit.verdict", timeout=WAIT_MS
    )
    assert page.locator("#verdict").text_content() in ("good", "marginal", "poor")


def test_a_replay_with_a_magnet_shows_the_disturbance(live, page, tmp_path):
    sensor = SEED_MAGNETOMETER
    recording = simulate_recording(sensor, n=3000, attitude="tumble", accelerometer=Accelerometer(noise=0.004), seed=5)
    # a magnet beside the board for 10 % of the sweep: 8 µT against the Earth's 23 µT
    disturbed = near_magnet(recording, sensor, where=segment(3000, 0.1, 0.6), disturbance_ned=(8.0, 0.0, 0.0))
    log = tmp_path / "magnet.csv"
    write_delimited(log, recording_columns(disturbed))
    server = live("--replay", str(log), "--speed", "20")
    page.goto(server.url)
    page.wait_for_function("() => window.rumbo.fit && window.rumbo.fit.count === 3000", timeout=WAIT_MS)
    page.wait_for_function(
        "() => document.querySelectorAll('#disturbances li:not(.muted)').length > 0", timeout=WAIT_MS
    )
    text = page.locator("#disturbances").text_content()
    assert "magnitude" in text and "stronger" in text
    assert "t = 36" in text  # where the magnet was: 60 % into a 60 s sweep


def test_the_page_needs_its_token_beyond_the_loopback(live, page):
    server = live("--simulate", "--duration", "10", "--host", "0.0.0.0")
    response = page.goto(server.base)
    assert response.status == 403 and "token" in page.content()
    page.goto(server.url)
    page.wait_for_function("() => window.rumbo.count > 0 && window.rumbo.hello", timeout=WAIT_MS)
    assert page.locator("#connection").text_content() == "connected"
    assert np.isfinite(_number(page, "#count"))
