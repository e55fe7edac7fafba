"""Helpers of the live app's tests: ``rumbo live`` as a real process, and Debian's Chromium.

The browser tests skip when Playwright or /usr/bin/chromium is missing, and fail instead
under RUMBO_REQUIRE_TOOLCHAINS=1 (CI sets it after tools/install_toolchains.sh, which
installs chromium). Playwright's own browsers are never downloaded.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request

import pytest

pytest.importorskip("starlette")
pytest.importorskip("uvicorn")

CHROMIUM = pathlib.Path("/usr/bin/chromium")
#: Bound on any wait, so that a broken test fails instead of hanging.
HANG_GUARD_S = 60.0


def require(condition: bool, reason: str) -> None:
    if condition:
        return
    if os.environ.get("RUMBO_REQUIRE_TOOLCHAINS") == "1":
        pytest.fail(reason + " (RUMBO_REQUIRE_TOOLCHAINS=1)")
    pytest.skip(reason)


class Live:
    """``rumbo live ARGS --no-browser`` in a subprocess; ``url`` is the address it printed."""

    def __init__(self, *args: str, folder: pathlib.Path) -> None:
        self.folder = folder
        command = [sys.executable, "-m", "rumbo.cli", "live", *args, "--no-browser", "-o", str(folder)]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines: list[str] = []
        self.url = ""
        deadline = time.monotonic() + HANG_GUARD_S
        while not self.url:
            line = self.process.stdout.readline()
            if not line:
                raise RuntimeError(f"rumbo live ended: {self.process.stderr.read()}")
            self.lines.append(line)
            match = re.search(r"open (http\S+)", line)
            if match:
                self.url = match.group(1)
            if time.monotonic() > deadline:
                raise TimeoutError("rumbo live printed no address")
        self.base = self.url.split("?")[0]
        self.stderr: list[str] = []
        threading.Thread(target=lambda: self.stderr.extend(self.process.stderr), daemon=True).start()
        threading.Thread(target=lambda: self.lines.extend(self.process.stdout), daemon=True).start()

    def get(self, path: str, **headers: str) -> tuple[int, bytes]:
        request = urllib.request.Request(self.base + path.lstrip("/"), headers=headers)
        try:
            with urllib.request.urlopen(request, timeout=10) as response:
                return response.status, response.read()
        except urllib.error.HTTPError as error:
            return error.code, error.read()

    def post(self, path: str, body: dict | None = None, **headers: str) -> tuple[int, dict]:
        data = json.dumps(body or {}).encode()
        request = urllib.request.Request(
            self.base + path.lstrip("/"),
            data=data,
            method="POST",
            headers={"content-type": "application/json", **headers},
        )
        try:
            with urllib.request.urlopen(request, timeout=60) as response:
                return response.status, json.loads(response.read())
        except urllib.error.HTTPError as error:
            body = error.read()
            try:
                return error.code, json.loads(body or b"{}")
            except json.JSONDecodeError:
                return error.code, {"text": body.decode()}

    def state(self) -> dict:
        status, body = self.get("/api/state")
        assert status == 200, body
        return json.loads(body)

    def wait(self, condition, what: str) -> dict:
        deadline = time.monotonic() + HANG_GUARD_S
        while True:
            state = self.state()
            if condition(state):
                return state
            if time.monotonic() > deadline:
                raise TimeoutError(f"rumbo live never reached: {what}; last state {json.dumps(state)[:2000]}")
            time.sleep(0.1)

    def close(self) -> int:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        return self.process.returncode


@pytest.fixture
def live(tmp_path):
    """Start ``rumbo live`` with ``live(*args)``; every one started is stopped after the test."""
    started: list[Live] = []

    def start(*args: str) -> Live:
        server = Live(*args, folder=tmp_path / f"session{len(started) + 1}")
        started.append(server)
        return server

    yield start
    for server in started:
        server.close()


@pytest.fixture(scope="session")
def chromium():
    """Playwright driving Debian's Chromium (never a downloaded browser)."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        require(False, "playwright is not installed (pip install -e '.[test]')")
    require(CHROMIUM.exists(), f"{CHROMIUM} is missing (tools/install_toolchains.sh installs Debian's chromium)")
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=["--enable-unsafe-swiftshader"])
        yield browser
        browser.close()
