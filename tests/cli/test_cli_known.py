"""``rumbo fit`` with known orientations, alignment and --sensor accelerometer."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.data import demo_path
from rumbo.io import read_log, write_delimited
from rumbo.model import Calibration
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, SEED_MAGNETOMETER

TABLE = str(demo_path("table"))
SWEEP = str(demo_path("sweep"))
SITE = ["--location", "-34.90,-56.16", "--date", "2012-07-01"]
STRENGTH = float(np.linalg.norm(MONTEVIDEO_2012_FIELD_NED_UT))


def run_json(argv: list[str], capsys) -> dict:
    assert main(argv + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def rotation_from_truth_deg(document: dict) -> float:
    truth = SEED_MAGNETOMETER.true_calibration(1.0, earth_field=STRENGTH)
    fitted = np.array(document["soft_iron_matrix"]) / document["field_strength"]
    return Calibration(np.zeros(3), fitted @ np.linalg.inv(truth.soft_iron_matrix)).rotation_deg


def error_line(argv: list[str], capsys) -> str:
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("rumbo: error: ") and captured.err.count("\n") == 1
    return captured.err


def copy_with(tmp_path: Path, source: str, name: str, change) -> str:
    log = read_log(source)
    columns = {"t": log.time, "mx": log.magnetometer[:, 0], "my": log.magnetometer[:, 1], "mz": log.magnetometer[:, 2]}
    if log.accelerometer is not None:
        columns.update({f"a{axis}": log.accelerometer[:, i] for i, axis in enumerate("xyz")})
    columns.update({key: value.copy() for key, value in log.extra.items()})
    change(columns)
    path = tmp_path / name
    write_delimited(path, columns)
    return str(path)


def test_orientations_on_the_bundled_table(capsys, tmp_path):
    output = tmp_path / "cal.json"
    document = run_json(["fit", TABLE, "--method", "orientations", *SITE, "-o", str(output)], capsys)
    assert document["method"].startswith("orientations/")
    assert document["units"] == "uT" and document["reference_field"]["model"] == "WMM-2010"
    assert document["orientations"]["n_poses"] == 18
    # The demo sensor's noise is 2 counts (plus quantisation) at 9.2 counts/uT; 10 % on 1350 residuals.
    assert document["orientations"]["field_error"]["std"] == pytest.approx(np.sqrt(4 + 1 / 12) / 9.2, rel=0.1)
    assert rotation_from_truth_deg(document) < 0.2  # the poses align K to the body
    assert Calibration.load(output).allclose(Calibration.from_dict(document))
    assert "sphere_fit" in document and "quality" not in document


def test_orientations_with_an_explicit_field_in_gauss(capsys):
    field = ",".join(str(v / 100.0) for v in MONTEVIDEO_2012_FIELD_NED_UT)
    document = run_json(["fit", TABLE, "--method", "orientations", "--field", field, "--field-units", "gauss"], capsys)
    assert document["units"] == "gauss" and document["field_strength"] == pytest.approx(STRENGTH / 100.0)
    text_capture = main(["fit", TABLE, "--method", "orientations", "--field", field, "--field-units", "gauss"])
    assert text_capture == 0 and "field error" in capsys.readouterr().out


def test_heading_offset_of_the_table(capsys, tmp_path):
    def shift(columns):
        columns["yaw_deg"] = columns["yaw_deg"] - 6.0  # the landmark's bearing was taken 6 deg short

    shifted = copy_with(tmp_path, TABLE, "shifted.csv", shift)
    document = run_json(["fit", shifted, "--method", "orientations", *SITE, "--heading-offset"], capsys)
    offset = document["orientations"]["heading_offset_deg"]
    std = document["orientations"]["heading_offset_std_deg"]
    assert abs(offset - 6.0) < 4 * std and std < 0.2


def test_align_gravity_on_the_bundled_sweep(capsys):
    plain = run_json(["fit", SWEEP], capsys)
    document = run_json(["fit", SWEEP, "--align", "gravity", *SITE, "--max-rate-dps", "0"], capsys)
    assert rotation_from_truth_deg(plain) > 3.0
    assert rotation_from_truth_deg(document) < 0.15
    alignment = document["alignment"]
    assert alignment["dip_source"] == "given" and alignment["dip_deg"] == pytest.approx(-39.89, abs=0.1)
    assert document["field_strength"] == pytest.approx(STRENGTH, rel=1e-4)  # the WMM's total, in uT


def test_align_gravity_refuses_a_continuous_sweep_without_pauses(capsys):
    message = error_line(["fit", SWEEP, "--align", "gravity"], capsys)
    assert "quasi-static" in message and "--max-rate-dps" in message


def test_align_poses_combines_a_sweep_and_the_table(capsys):
    document = run_json(["fit", SWEEP, "--align", "poses", TABLE, *SITE], capsys)
    assert document["alignment"]["method"] == "poses"
    assert rotation_from_truth_deg(document) < 0.2
    assert document["units"] == "uT" and document["field_strength"] == pytest.approx(STRENGTH, rel=1e-4)


def test_accelerometer_calibration_and_its_use(capsys, tmp_path):
    def distort(columns):
        columns["ax"] = 1.03 * columns["ax"] + 0.02
        columns["az"] = 0.97 * columns["az"] - 0.01

    distorted = copy_with(tmp_path, SWEEP, "distorted.csv", distort)
    acal = tmp_path / "acal.json"
    document = run_json(["fit", distorted, "--sensor", "accelerometer", "-o", str(acal)], capsys)
    assert document["sensor"] == "accelerometer" and document["units"] == "g"
    assert np.allclose(document["hard_iron_offset"], [0.02, 0.0, -0.01], atol=2e-3)
    aligned = run_json(
        [
            "fit",
            distorted,
            "--align",
            "gravity",
            *SITE,
            "--max-rate-dps",
            "0",
            "--accelerometer-calibration",
            str(acal),
        ],
        capsys,
    )
    assert rotation_from_truth_deg(aligned) < 0.15


def test_accelerometer_fit_reproduces_magneto(shared_data, capsys):
    # Magneto 1.4's published result on jremington's raw ICM-20948 accelerometer log
    # (2-sigma rejection, Hm = 16604): B printed to 0.01 and Ainv to 1e-5, so a right
    # answer is within half of that.
    path = str(shared_data("jremington-icm20948", "icm_20948_cal_acc.csv"))
    document = run_json(
        ["fit", path, "--sensor", "accelerometer", "--reject", "magneto", "--estimator", "li-griffiths", "--field-strength", "16604",
         "--columns", "mx=1,my=2,mz=3,ax=1,ay=2,az=3"],
        capsys,
    )  # fmt: skip
    assert document["sensor"] == "accelerometer"
    assert np.allclose(document["hard_iron_offset"], [79.60, -18.56, 383.31], atol=0.005 + 1e-9)
    ainv = [[1.00847, 0.00470, -0.00428], [0.00470, 1.00846, -0.00328], [-0.00428, -0.00328, 0.99559]]
    assert np.allclose(document["soft_iron_matrix"], ainv, atol=5e-6 + 1e-12)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--method", "orientations"], "needs the Earth's field"),
        (["--method", "orientations", "--field", "0,0,0"], "zero length"),
        (["--method", "orientations", "--location", "-34.9,-56.2"], "go together"),
        (["--method", "orientations", "--align", "gravity", *SITE], "already aligned"),
        (["--align", "sideways"], "'gravity', 'auto' or 'poses LOG2'"),
        (["--align", "poses"], "one log of known poses"),
        (["--heading-offset"], "orientations only"),
        (["--sensor", "accelerometer", "--align", "gravity"], "no --method orientations or deviation, --align"),
        (["--sensor", "accelerometer", *SITE], "magnetic field"),
        (["--align", "poses", TABLE, *SITE, "--field-strength", "23uT"], "drop --field-strength"),
        (["--field", "1,2,3", *SITE], "not both"),
    ],
)
def test_option_errors(argv, message, capsys):
    assert message in error_line(["fit", TABLE, *argv], capsys)


def test_bad_pose_columns(capsys, tmp_path):
    def lose(columns):
        columns["pitch_deg"][10:14] = np.nan

    def steep(columns):
        columns["roll_deg"][3] = 400.0

    def drop(columns):
        del columns["yaw_deg"]

    for name, change, message in (
        ("missing.csv", lose, "4 rows have no pose"),
        ("steep.csv", steep, "roll_deg must be within ±360 degrees"),
        ("dropped.csv", drop, "no numeric yaw_deg column"),
    ):
        path = copy_with(tmp_path, TABLE, name, change)
        assert message in error_line(["fit", path, "--method", "orientations", *SITE], capsys)


def test_bad_accelerometer_columns(capsys, tmp_path):
    def stuck(columns):
        columns["ay"][:] = 0.0

    path = copy_with(tmp_path, SWEEP, "stuck.csv", stuck)
    assert "axis y is constant" in error_line(["fit", path, "--align", "gravity", "--max-rate-dps", "0"], capsys)
    assert "axis y is constant" in error_line(["fit", path, "--sensor", "accelerometer"], capsys)

    def none(columns):
        for axis in "xyz":
            del columns[f"a{axis}"]

    bare = copy_with(tmp_path, SWEEP, "bare.csv", none)
    assert "no accelerometer columns" in error_line(["fit", bare, "--align", "gravity"], capsys)
    assert "no accelerometer columns" in error_line(["fit", bare, "--sensor", "accelerometer"], capsys)
