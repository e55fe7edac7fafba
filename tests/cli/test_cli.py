"""The command line: results, the JSON schema, and one clear line + exit 2 on bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.io import write_delimited
from rumbo.sim import Magnetometer, simulate_recording

SENSOR = Magnetometer(hard_iron=(33.0, -120.0, 5.0), scale=(1.0, 1.04, 0.885), gain=9.2, noise=2.0, quantise=True)


@pytest.fixture
def log_file(tmp_path) -> Path:
    rec = simulate_recording(SENSOR, n=2000, attitude="tumble", seed=3)  # a log in time order
    path = tmp_path / "log.csv"
    write_delimited(path, {"MX": rec.magnetometer[:, 0], "My": rec.magnetometer[:, 1], "mz": rec.magnetometer[:, 2]})
    return path


def run(argv, capsys):
    status = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_fit_json_schema_and_recovery(log_file, capsys):
    status, out, err = run(["fit", log_file, "--json"], capsys)
    assert status == 0 and err == ""
    document = json.loads(out)
    for key in ("hard_iron_offset", "soft_iron_matrix", "field_strength", "method", "quality", "schema_version"):
        assert key in document
    # noise 2 counts (+ quantisation), 2000 samples: centre standard error sigma*sqrt(3/N), 5 of them
    tolerance = 5 * np.sqrt(4 + 1 / 12) * np.sqrt(3 / 2000)
    np.testing.assert_allclose(document["hard_iron_offset"], SENSOR.hard_iron, atol=tolerance)
    assert document["quality"]["verdict"] == "good"


def test_fit_writes_calibration_and_apply_uses_it(log_file, tmp_path, capsys):
    cal = tmp_path / "cal.json"
    status, out, _ = run(["fit", log_file, "--matrix", "cholesky", "--field-strength", "23uT", "-o", cal], capsys)
    assert status == 0 and "verdict" in out and cal.exists()
    document = json.loads(cal.read_text())
    assert document["units"] == "uT" and document["field_strength"] == 23.0
    assert np.allclose(np.tril(document["soft_iron_matrix"], -1), 0)
    out_csv = tmp_path / "out.csv"
    status, _, _ = run(["apply", cal, log_file, "-o", out_csv], capsys)
    assert status == 0
    calibrated = np.loadtxt(out_csv, delimiter=",", skiprows=1)
    assert np.linalg.norm(calibrated, axis=1).mean() == pytest.approx(23.0, rel=2e-3)


def test_simulate_then_fit_recovers_truth(tmp_path, capsys):
    log, truth = tmp_path / "sim.csv", tmp_path / "truth.json"
    status, _, _ = run(
        [
            "simulate",
            "--samples",
            "3000",
            "--hard-iron",
            "100,-50,25",
            "--gain",
            "10",
            "--noise",
            "1.5",
            "--quantise",
            "--accelerometer",
            "--seed",
            "9",
            "-o",
            log,
            "--truth",
            truth,
        ],
        capsys,
    )
    assert status == 0
    header = log.read_text().splitlines()[0].split(",")
    assert header[:7] == ["t", "mx", "my", "mz", "ax", "ay", "az"] and "yaw_deg" in header
    status, out, _ = run(["fit", log, "--json"], capsys)
    fitted = json.loads(out)
    tolerance = 5 * np.sqrt(1.5**2 + 1 / 12) * np.sqrt(3 / 3000)
    np.testing.assert_allclose(
        fitted["hard_iron_offset"], json.loads(truth.read_text())["hard_iron_offset"], atol=tolerance
    )


def test_header_less_three_columns_and_several_files(tmp_path, capsys):
    rec = simulate_recording(SENSOR, n=1000, seed=4)
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    np.savetxt(a, rec.magnetometer[:500], delimiter=",", fmt="%d")
    np.savetxt(b, rec.magnetometer[500:], delimiter="\t", fmt="%d")
    status, out, _ = run(["fit", a, b, "--json"], capsys)
    assert status == 0 and json.loads(out)["quality"]["n_samples"] == 1000


def test_columns_option_maps_named_columns(tmp_path, capsys):
    rec = simulate_recording(SENSOR, n=500, seed=5)
    path = tmp_path / "named.csv"
    write_delimited(
        path,
        {"time": rec.time, "Bx": rec.magnetometer[:, 0], "By": rec.magnetometer[:, 1], "Bz": rec.magnetometer[:, 2]},
    )
    status, _, err = run(["fit", path], capsys)
    assert status == 2 and "--columns" in err
    status, _, _ = run(["fit", path, "--columns", "mx=Bx,my=By,mz=bz", "--json"], capsys)
    assert status == 0


def plane_log(path: Path) -> None:
    angle = np.linspace(0, 2 * np.pi, 200)
    np.savetxt(path, np.column_stack([200 * np.cos(angle), 200 * np.sin(angle), np.zeros(200)]) + 30, delimiter=",")


def hyperboloid_log(path: Path) -> None:
    rng = np.random.default_rng(0)
    u, angle = rng.uniform(-2, 2, 500), rng.uniform(0, 2 * np.pi, 500)
    r = np.sqrt(1 + u**2)
    np.savetxt(path, np.column_stack([r * np.cos(angle), r * np.sin(angle), u]) * 100, delimiter=",")


BAD_INPUTS = {
    "nan": (lambda p: p.write_text("mx,my,mz\n" + "1,2,3\n" * 20 + "nan,1,2\n"), "NaN"),
    "inf": (lambda p: p.write_text("mx,my,mz\n" + "1,2,3\n" * 20 + "inf,1,2\n"), "infinite"),
    "few": (lambda p: p.write_text("mx,my,mz\n" + "".join(f"{i},{i * i},{3 - i}\n" for i in range(5))), "at least 10"),
    "plane": (plane_log, "one axis"),
    "line": (lambda p: p.write_text("mx,my,mz\n" + "".join(f"{i},{2 * i},{3 * i}\n" for i in range(50))), "line"),
    "hyperboloid": (hyperboloid_log, "hyperboloid"),
    "missing-columns": (lambda p: p.write_text("a,b,c,d\n1,2,3,4\n"), "no magnetometer column"),
    "ambiguous": (lambda p: p.write_text("mx,mag_x,my,mz\n1,2,3,4\n"), "could all be mx"),
    "text-in-column": (lambda p: p.write_text("mx,my,mz\n1,2,3\n4,five,6\n"), "line 3"),
    "empty": (lambda p: p.write_text(""), "empty"),
    "binary": (lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00"), "binary"),
    "four-bare-columns": (lambda p: p.write_text("1,2,3,4\n5,6,7,8\n"), "no header row and 4 columns"),
    "missing-file": (lambda p: None, "does not exist"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_gives_one_line_exit_2_and_no_output(case, tmp_path, capsys):
    make, message = BAD_INPUTS[case]
    log = tmp_path / "bad.csv"
    make(log)
    output = tmp_path / "cal.json"
    output.write_text("previous good calibration\n")
    status, out, err = run(["fit", log, "-o", output, "--force"], capsys)  # even when replacing is allowed
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("rumbo: error: ") and message in err
    assert "Traceback" not in err
    assert output.read_text() == "previous good calibration\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary left


def test_apply_refuses_to_overwrite_its_input(log_file, tmp_path, capsys):
    cal = tmp_path / "cal.json"
    run(["fit", log_file, "-o", cal], capsys)
    before = log_file.read_text()
    status, _, err = run(["apply", cal, log_file, "-o", log_file], capsys)
    assert status == 2 and "is the input" in err
    assert log_file.read_text() == before


def test_bad_calibration_file_and_usage_errors(log_file, tmp_path, capsys):
    cal = tmp_path / "cal.json"
    cal.write_text('{"schema": "something else"}')
    status, _, err = run(["apply", cal, log_file], capsys)
    assert status == 2 and "not a rumbo calibration" in err
    with pytest.raises(SystemExit) as info:
        main(["fit", str(log_file), "--method", "banana"])
    assert info.value.code == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_console_script_prints_no_traceback(tmp_path):
    """A real process: what a user's shell sees."""
    missing = tmp_path / "nope.csv"
    result = subprocess.run([sys.executable, "-m", "rumbo.cli", "fit", str(missing)], capture_output=True, text=True)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and "does not exist" in result.stderr


def test_demo_runs_and_writes_its_outputs(tmp_path, capsys):
    status, out, _ = run(["demo", "--output-dir", tmp_path / "demo"], capsys)
    assert status == 0
    names = {p.name for p in (tmp_path / "demo").iterdir()}
    assert {
        "calibration-symmetric.json",
        "calibration-cholesky.json",
        "calibration-orientations.json",
        "calibration-gravity.json",
        "summary.txt",
        "report.html",
    } <= names
    assert "What the numbers say" in out and "verdict           good" in out


def test_outputs_get_ordinary_file_permissions(log_file, tmp_path, capsys):
    import os
    import stat

    cal = tmp_path / "cal.json"
    umask = os.umask(0o022)
    try:
        run(["fit", log_file, "-o", cal], capsys)
    finally:
        os.umask(umask)
    assert stat.S_IMODE(cal.stat().st_mode) == 0o644


def test_demo_tells_the_seeds_story():
    """The demo's four calibrations behave as the physics says: the ellipsoid alone keeps the
    sensor's 3.3° mounting error (Cholesky adds more), known poses and gravity alignment remove
    it; the heading bias at the table poses follows."""
    from rumbo.seed_study import run_demo

    result = run_demo()
    rotation = {fit.name: fit.rotation_from_truth_deg for fit in result.fits}
    assert rotation["symmetric"] == pytest.approx(3.3, abs=0.2)  # the simulated misalignment is 3.33°
    assert rotation["cholesky"] > rotation["symmetric"] + 0.5
    assert rotation["orientations"] < 0.3 and rotation["gravity"] < 0.3
    for name in ("orientations", "gravity"):
        heading = result.fit(name).heading
        # 450 samples at 18 poses; 2-count noise on 212 counts is ~0.5° of heading per sample
        assert abs(heading.mean_deg) < 0.3 and heading.std_deg < 1.5
    assert abs(result.fit("cholesky").heading.mean_deg) > 1.0
