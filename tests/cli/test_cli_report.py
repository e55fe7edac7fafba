"""``rumbo report`` and the demo's report: files written, errors as one line, progress only on a terminal."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from rumbo.cli import main  # noqa: E402
from rumbo.cli.progress import ProgressBar  # noqa: E402
from rumbo.io import write_delimited  # noqa: E402
from rumbo.report import SECTIONS  # noqa: E402
from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, recording_columns, simulate_recording  # noqa: E402


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    accelerometer = Accelerometer(noise=0.004)
    sweep = simulate_recording(SEED_MAGNETOMETER, n=800, attitude="tumble", accelerometer=accelerometer, seed=5)
    table = simulate_recording(SEED_MAGNETOMETER, n=180, attitude="table", accelerometer=accelerometer, seed=6)
    write_delimited(folder / "sweep.csv", recording_columns(sweep))
    write_delimited(folder / "table.csv", recording_columns(table))
    columns = recording_columns(table)
    write_delimited(folder / "plain.csv", {k: columns[k] for k in ("mx", "my", "mz")})
    return folder


def test_report_command_writes_a_page_with_every_section(logs, tmp_path, capsys):
    out = tmp_path / "out.html"
    status = main(
        [
            "report",
            str(logs / "sweep.csv"),
            "--reference",
            str(logs / "table.csv"),
            "--declination-deg",
            "-9.83",
            "-o",
            str(out),
        ]
    )
    captured = capsys.readouterr()
    assert status == 0
    assert captured.err == ""  # not a terminal: no progress bar
    assert "written" in captured.out and str(out) in captured.out
    page = out.read_text(encoding="utf-8")
    for identifier, _ in SECTIONS:
        assert f'<section id="{identifier}">' in page
    assert f"rumbo report {logs / 'sweep.csv'} --reference {logs / 'table.csv'} --declination-deg -9.83" in page


def test_report_judges_a_given_calibration(logs, tmp_path):
    calibration = tmp_path / "cal.json"
    assert main(["fit", str(logs / "sweep.csv"), "-o", str(calibration)]) == 0
    out = tmp_path / "judged.html"
    assert main(["report", str(logs / "table.csv"), "--calibration", str(calibration), "-o", str(out), "--quiet"]) == 0
    assert "ellipsoid/als/symmetric" in out.read_text(encoding="utf-8")


def test_output_that_is_an_input_is_refused(logs, capsys):
    log = logs / "sweep.csv"
    before = log.read_bytes()
    assert main(["report", str(log), "-o", str(log)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rumbo: error: ") and err.count("\n") == 1
    assert log.read_bytes() == before


def test_reference_without_attitude_is_one_line(logs, tmp_path, capsys):
    out = tmp_path / "never.html"
    assert main(["report", str(logs / "sweep.csv"), "--reference", str(logs / "plain.csv"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "yaw_deg" in err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []  # no temporary file left behind


def test_missing_calibration_file_is_one_line(logs, tmp_path, capsys):
    assert (
        main(
            [
                "report",
                str(logs / "sweep.csv"),
                "--calibration",
                str(tmp_path / "nope.json"),
                "-o",
                str(tmp_path / "r.html"),
            ]
        )
        == 2
    )
    assert "does not exist" in capsys.readouterr().err


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_draws_only_on_a_terminal_and_not_when_quiet():
    pytest.importorskip("tqdm")
    terminal = Terminal()
    with ProgressBar("rumbo report", stream=terminal) as bar:
        assert bar.enabled
        bar(0, 0, "reading")
        bar(2, 4, "coverage-map")
    assert "rumbo report" in terminal.getvalue() and "coverage-map" in terminal.getvalue()
    quiet = Terminal()
    with ProgressBar("rumbo report", quiet=True, stream=quiet) as bar:
        bar(1, 2, "x")
    assert quiet.getvalue() == "" and not bar.enabled
    piped = io.StringIO()
    with ProgressBar("rumbo report", stream=piped) as bar:
        bar(1, 2, "x")
    assert piped.getvalue() == ""


def test_demo_writes_its_report_and_figures(tmp_path, capsys):
    folder = tmp_path / "demo"
    assert main(["demo", "--output-dir", str(folder), "--quiet"]) == 0
    assert "report.html" in capsys.readouterr().out
    page = (folder / "report.html").read_text(encoding="utf-8")
    for identifier, _ in SECTIONS:
        assert f'<section id="{identifier}">' in page
    assert f"rumbo demo --output-dir {folder} --quiet" in page
    names = {path.stem for path in (folder / "figures").glob("*.png")}
    assert {"raw-ellipsoid", "calibrated-sphere", "coverage-map", "cross-application", "pose-field-error"} <= names


def test_readme_images_are_committed_pngs():
    images = Path(__file__).resolve().parents[2] / "docs" / "images"
    for name in ("raw-ellipsoid", "calibrated-sphere"):
        assert (images / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
