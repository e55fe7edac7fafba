"""rumbo live's cost: the server's CPU at 200 samples/s, and the page's frame rate with 20 000 points.

Server: ``rumbo live --simulate --rate 200`` in real time with the page open in Chromium (so the
WebSocket streams every sample and the refits run), its process CPU time (user + system, from
/proc) over a window of wall time. Page: the same app after 20 000 samples, Chromium's
requestAnimationFrame count over a window — still (the page draws only when something
changes), spinning (both views redrawn every frame), and spinning while 200 samples/s arrive.

Run: ``.venv/bin/python benchmarks/live.py`` (needs /usr/bin/chromium and the test extra; about two
minutes). Prints a Markdown table and writes build/live-benchmark.json; ``--write`` also puts the table
in BENCHMARKS.md; ``--check`` runs 2 s windows and 2 000 points and writes nothing.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

WINDOW_S = 25.0
ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
import _harness  # noqa: E402


def _start(*args: str, folder: str) -> tuple[subprocess.Popen, str]:
    command = [sys.executable, "-m", "rumbo.cli", "live", *args, "--no-browser", "-o", folder]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    for line in process.stdout:
        match = re.search(r"open (http\S+)", line)
        if match:
            return process, match.group(1)
    raise RuntimeError("rumbo live printed no address")


def _cpu_s(pid: int) -> float:
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _rate(page, key: str, seconds: float) -> float:
    before, start = page.evaluate(f"window.rumbo.{key}"), time.monotonic()
    time.sleep(seconds)
    return (page.evaluate(f"window.rumbo.{key}") - before) / (time.monotonic() - start)


def main() -> int:
    args = _harness.parser(__doc__).parse_args()
    with _harness.section(args, __file__, packages=("playwright", "starlette", "uvicorn")):
        return measure(window_s=2.0 if args.check else WINDOW_S, points=2_000 if args.check else 20_000,
                       save=not args.check)  # fmt: skip


def measure(window_s: float, points: int, save: bool) -> int:
    from playwright.sync_api import sync_playwright

    results: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as folder, sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path="/usr/bin/chromium", args=["--enable-unsafe-swiftshader"])
        page = browser.new_page(viewport={"width": 1400, "height": 900})

        # 1. the server at 200 samples/s, the page open: a board's stream (a replayed hand tumble,
        # so that the simulator's own cost is not counted), then the simulator itself
        from rumbo.io import write_delimited
        from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, recording_columns, simulate_recording

        tumble = simulate_recording(
            SEED_MAGNETOMETER, n=200 * 90, attitude="tumble", accelerometer=Accelerometer(noise=0.004), rate_hz=200.0
        )
        board = f"{folder}/board.csv"
        write_delimited(board, recording_columns(tumble))
        for name, args in (("replay", ("--replay", board)), ("simulate", ("--simulate", "--rate", "200"))):
            process, url = _start(*args, folder=f"{folder}/cpu-{name}")
            page.goto(url)
            page.wait_for_function("() => window.rumbo.count > 200", timeout=60_000)
            for phase in ("filling", "covered"):  # the first 25 s (coverage still poor), the next 25 s
                cpu0, wall0, count0 = _cpu_s(process.pid), time.monotonic(), page.evaluate("window.rumbo.count")
                time.sleep(window_s)
                cpu1, wall1, count1 = _cpu_s(process.pid), time.monotonic(), page.evaluate("window.rumbo.count")
                results[f"server_cpu_{name}_{phase}"] = (cpu1 - cpu0) / (wall1 - wall0)
                results[f"samples_per_s_{name}_{phase}"] = (count1 - count0) / (wall1 - wall0)
                results[f"verdict_{name}_{phase}"] = page.evaluate("window.rumbo.fit.verdict")
            process.terminate()
            process.wait()

        # 2. the page with 20 000 points: 200 samples/s, the first 20 000 at 50x real time
        process, url = _start(
            "--simulate", "--rate", "200", "--speed", "50", "--duration", str(points // 200), folder=f"{folder}/fps"
        )
        page.goto(url)
        page.wait_for_function(
            f"() => window.rumbo.count === {points} && window.rumbo.fit.count === {points}", timeout=120_000
        )
        time.sleep(1.0)
        results["points"] = page.evaluate("window.rumbo.count")
        results["still_frames_per_s"] = _rate(page, "frames", 5.0)
        page.evaluate("window.rumboViews.spin(true)")
        time.sleep(1.0)
        results["spinning_frames_per_s"] = _rate(page, "frames", 5.0)
        results["spinning_views_drawn_per_s"] = _rate(page, "drawn", 5.0)
        process.terminate()
        process.wait()
        browser.close()
    results["renderer"] = "SwiftShader (software WebGL: this machine has no GPU)"
    results["cores"] = os.cpu_count()
    results["load_average_1min"] = os.getloadavg()[0]
    if save:
        out = ROOT / "build" / "live-benchmark.json"
        out.parent.mkdir(exist_ok=True)
        out.write_text(json.dumps(results, indent=2) + "\n")
    print("| measure | value | target |")
    print("| --- | --- | --- |")
    for name, what in (("replay", "a board's stream (replayed)"), ("simulate", "the simulator in the server")):
        for phase in ("filling", "covered"):
            print(
                f"| server CPU, {what}, {results[f'samples_per_s_{name}_{phase}']:.0f} samples/s, page open, "
                f"{phase} (verdict then: {results[f'verdict_{name}_{phase}']}) | "
                f"{100 * results[f'server_cpu_{name}_{phase}']:.1f} % of a core | < 10 % |"
            )
    print(f"| page, {results['points']} points, still | {results['still_frames_per_s']:.0f} frames/s | ≥ 30 |")
    print(
        f"| page, {results['points']} points, both views turning | {results['spinning_frames_per_s']:.1f} frames/s "
        f"({results['spinning_views_drawn_per_s'] / 2:.1f} redraws of both views/s) | ≥ 30 |"
    )
    print(f"\n{results['renderer']}; {results['cores']} cores, load average {results['load_average_1min']:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
