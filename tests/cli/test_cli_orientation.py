"""The heading, evaluate and bearing commands, end to end on simulated logs with truth."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.io import read_delimited, write_delimited
from rumbo.model import Calibration
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, Accelerometer, Magnetometer, recording_columns, simulate_recording

FIELD = np.array(MONTEVIDEO_2012_FIELD_NED_UT)
DECLINATION = float(np.degrees(np.arctan2(FIELD[1], FIELD[0])))  # −9.83°, the simulator's field
SENSOR = Magnetometer(hard_iron=(30.0, -100.0, 5.0), scale=(1.1, 0.9, 1.0), gain=9.2)


def write_log(path, attitude, n, *, noise=0.0, seed=1):
    recording = simulate_recording(
        SENSOR if not noise else Magnetometer(hard_iron=SENSOR.hard_iron, scale=SENSOR.scale, gain=9.2, noise=noise),
        n=n,
        attitude=attitude,
        accelerometer=Accelerometer(noise=noise * 0.002),
        seed=seed,
    )
    write_delimited(path, recording_columns(recording))
    return recording


@pytest.fixture
def files(tmp_path):
    recording = write_log(tmp_path / "table.csv", "table", 180)
    recording.truth.save(tmp_path / "cal.json")
    return tmp_path


def angle_difference(a, b):
    return (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0


def test_heading_writes_the_columns_and_matches_the_truth(files):
    assert (
        main(
            [
                "heading",
                str(files / "table.csv"),
                "--calibration",
                str(files / "cal.json"),
                "--declination",
                str(DECLINATION),
                "-o",
                str(files / "out.csv"),
            ]
        )
        == 0
    )
    out = read_delimited(files / "out.csv", {"mx": "quaternion_x", "my": "quaternion_y", "mz": "quaternion_z"})
    names = set(out.extra)
    assert {"heading_deg", "pitch_deg", "roll_deg", "quaternion_w", "true_heading_deg", "on_end_heading_deg"} <= names
    truth = read_delimited(files / "table.csv").extra
    on_end = np.abs(truth["pitch_deg"]) > 85
    assert np.isnan(out.extra["heading_deg"][on_end]).all()  # never a silent wrong number
    # noise-free simulation with the true calibration: the only error is float rounding
    assert np.abs(angle_difference(out.extra["true_heading_deg"][~on_end], truth["yaw_deg"][~on_end])).max() < 1e-6
    assert np.abs(angle_difference(out.extra["true_on_end_heading_deg"][on_end], truth["yaw_deg"][on_end])).max() < 1e-6
    assert np.allclose(out.extra["pitch_deg"], truth["pitch_deg"], atol=1e-6)


def test_true_quaternion_is_the_attitude_relative_to_true_north(files):
    assert (
        main(
            [
                "heading",
                str(files / "table.csv"),
                "--calibration",
                str(files / "cal.json"),
                "--declination",
                str(DECLINATION),
                "-o",
                str(files / "out.csv"),
            ]
        )
        == 0
    )
    log = read_delimited(files / "out.csv", {"mx": "quaternion_x", "my": "quaternion_y", "mz": "quaternion_z"})
    out = dict(
        log.extra,
        quaternion_x=log.magnetometer[:, 0],
        quaternion_y=log.magnetometer[:, 1],
        quaternion_z=log.magnetometer[:, 2],
    )
    truth = read_delimited(files / "table.csv").extra
    angles = np.column_stack([truth[k] for k in ("yaw_deg", "pitch_deg", "roll_deg")])
    expected = Rotation.from_euler("ZYX", angles, degrees=True)
    measured = Rotation.from_quat(np.column_stack([out[f"true_quaternion_{k}"] for k in "xyzw"]))
    # noise-free with the true calibration, on end included (the quaternion has no gimbal lock):
    # float rounding, amplified to ~sqrt(eps) rad where the stated angles pass through pitch +-90 deg
    assert np.degrees((expected.inv() * measured).magnitude()).max() < 1e-5
    magnetic = Rotation.from_quat(np.column_stack([out[f"quaternion_{k}"] for k in "xyzw"]))
    turn = Rotation.from_euler("z", DECLINATION, degrees=True) * magnetic
    # both read back from a CSV of 10 significant digits: 1e-10 relative per component
    assert np.degrees((turn.inv() * measured).magnitude()).max() < 1e-7


def test_heading_without_declination_is_magnetic_and_has_no_true_column(files, capsys):
    assert main(["heading", str(files / "table.csv"), "--calibration", str(files / "cal.json")]) == 0
    header = capsys.readouterr().out.splitlines()[0].split(",")
    assert "true_heading_deg" not in header and header[:2] == ["t", "heading_deg"]


def test_heading_with_location_uses_the_world_magnetic_model(files, capsys):
    pytest.importorskip("pygeomag")
    assert (
        main(
            [
                "heading",
                str(files / "table.csv"),
                "--calibration",
                str(files / "cal.json"),
                "--location",
                "-34.90,-56.16",
                "--date",
                "2012-07-01",
            ]
        )
        == 0
    )
    lines = capsys.readouterr().out.splitlines()
    header = lines[0].split(",")
    row = dict(zip(header, map(float, lines[-1].split(","))))
    # WMM2010 at the simulator's site gives the simulator's own field (−9.83°) to 0.01°
    assert angle_difference(row["true_heading_deg"], row["heading_deg"] + DECLINATION) == pytest.approx(0, abs=0.01)


def test_accelerometer_calibration_is_applied(files, capsys):
    scaled = files / "scaled.csv"
    columns = read_delimited(files / "table.csv")
    table = {
        "t": columns.time,
        "mx": columns.magnetometer[:, 0],
        "my": columns.magnetometer[:, 1],
        "mz": columns.magnetometer[:, 2],
    }
    raw_accelerometer = columns.accelerometer * 9.80665 / 2 + np.array([0.1, -0.2, 0.3])  # counts-like
    table.update({"ax": raw_accelerometer[:, 0], "ay": raw_accelerometer[:, 1], "az": raw_accelerometer[:, 2]})
    table.update(columns.extra)
    write_delimited(scaled, table)
    Calibration(
        hard_iron_offset=[0.1, -0.2, 0.3], soft_iron_matrix=np.eye(3) * 2 / 9.80665, units="g", sensor="accelerometer"
    ).save(files / "acc.json")
    command = [
        "evaluate",
        str(scaled),
        "--calibration",
        str(files / "cal.json"),
        "--gravity",
        "1",
        "--declination",
        str(DECLINATION),
        "--json",
        "-o",
        str(files / "e.json"),
    ]
    assert main(command) == 2  # raw readings of about 4.9 "g": every sample rejected, nothing written
    assert not (files / "e.json").exists()
    err = capsys.readouterr().err
    assert "180 accelerometer magnitude" in err and "rumbo: error: no sample" in err
    assert main([*command, "--accelerometer-calibration", str(files / "acc.json")]) == 0
    document = json.loads((files / "e.json").read_text())
    assert document["angles"]["yaw"]["max_abs_deg"] < 1e-6 and document["angles"]["yaw"]["n_undefined"] == 0


def test_evaluate_recovers_noise_statistics(tmp_path, capsys):
    # 0.05 µT·9.2 counts of noise on a 23 µT field (0.2 %) and 1e-4 g tilt noise: heading noise
    # of order 0.2 % / cos(inclination) rad ≈ 0.15°; 1° bounds bias, spread and max of 1800 samples.
    write_log(tmp_path / "run.csv", "vehicle", 1800, noise=0.05 * 9.2, seed=5)
    SENSOR.true_calibration(1.0, earth_field=float(np.linalg.norm(FIELD))).save(tmp_path / "cal.json")
    assert (
        main(
            [
                "evaluate",
                str(tmp_path / "run.csv"),
                "--calibration",
                str(tmp_path / "cal.json"),
                "--declination",
                str(DECLINATION),
                "--json",
            ]
        )
        == 0
    )
    angles = json.loads(capsys.readouterr().out)["angles"]
    for angle in ("yaw", "pitch", "roll"):
        assert angles[angle]["n"] == 1800
        assert abs(angles[angle]["mean_deg"]) < 0.1 and 0 < angles[angle]["std_deg"] < 1.0


def test_evaluate_without_declination_shows_the_declination_as_bias(files, capsys):
    assert main(["evaluate", str(files / "table.csv"), "--calibration", str(files / "cal.json")]) == 0
    text = capsys.readouterr().out
    assert "headings are magnetic" in text and "stand on end" in text
    yaw_row = next(line for line in text.splitlines() if line.startswith("yaw")).split()
    assert float(yaw_row[2]) == pytest.approx(-DECLINATION, abs=0.01)
    assert (
        main(
            ["evaluate", str(files / "table.csv"), "--calibration", str(files / "cal.json"), "--remove-bias", "--json"]
        )
        == 0
    )
    yaw = json.loads(capsys.readouterr().out)["angles"]["yaw"]
    assert yaw["bias_removed"] and yaw["rms_deg"] < 1e-6 and yaw["mean_deg"] == pytest.approx(-DECLINATION, abs=0.01)


def test_degenerate_samples_warn_once_on_stderr(tmp_path, capsys):
    write_delimited(
        tmp_path / "bad.csv",
        {
            "mx": np.array([0.2, 0.2, 0.0]),
            "my": np.zeros(3),
            "mz": np.array([0.4, 0.4, 0.4]),
            "ax": np.array([0.0, 0.0, 0.0]),
            "ay": np.zeros(3),
            "az": np.array([-1.0, 0.0, -1.0]),
        },
    )
    Calibration(hard_iron_offset=[0, 0, 0], soft_iron_matrix=np.eye(3)).save(tmp_path / "identity.json")
    assert main(["heading", str(tmp_path / "bad.csv"), "--calibration", str(tmp_path / "identity.json")]) == 0
    captured = capsys.readouterr()
    assert captured.err.count("rumbo: warning:") == 1 and "2 of 3 samples" in captured.err
    rows = captured.out.splitlines()[1:]
    assert rows[0].split(",")[0] == "0" and rows[1].startswith("nan") and rows[2].startswith("nan")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--declination", "-9", "--location", "-34.9,-56.1", "--date", "2012-07-01"], "either --declination"),
        (["--location", "-34.9,-56.1"], "go together"),
        (["--reference", "heading=yaw_deg"], "--reference"),
        (["--reference", "yaw=nothing"], "none of the reference columns"),
    ],
)
def test_evaluate_errors_are_one_line(files, capsys, argv, message):
    assert main(["evaluate", str(files / "table.csv"), "--calibration", str(files / "cal.json"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rumbo: error:") and message in err and err.count("\n") == 1


def test_heading_needs_an_accelerometer_and_never_overwrites_input(tmp_path, files, capsys):
    write_delimited(tmp_path / "mag.csv", {"mx": np.ones(3), "my": np.ones(3), "mz": np.ones(3)})
    assert main(["heading", str(tmp_path / "mag.csv"), "--calibration", str(files / "cal.json")]) == 2
    assert "no accelerometer" in capsys.readouterr().err
    before = (files / "table.csv").read_bytes()
    assert (
        main(
            [
                "heading",
                str(files / "table.csv"),
                "--calibration",
                str(files / "cal.json"),
                "-o",
                str(files / "table.csv"),
            ]
        )
        == 2
    )
    assert (files / "table.csv").read_bytes() == before


def test_bearing_seed_points_json(capsys):
    pytest.importorskip("pyproj")
    assert main(["bearing", "--utm-zone", "21S", "--from", "576039,6135625", "--to", "572118,6136415", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["grid_bearing_deg"] == pytest.approx(360 - 78.6, abs=0.05)  # the seed's one decimal
    assert -0.6 < document["convergence_deg"] < -0.4
    assert document["true_bearing_deg"] == pytest.approx(
        document["grid_bearing_deg"] + document["convergence_deg"], abs=1e-3
    )
    assert main(["bearing", "--from-latlon", "-34.91898,-56.16754", "--to-latlon", "-34.91215,-56.21053"]) == 0
    assert "west of grid north" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--from", "1,2", "--to", "3,4"], "--utm-zone"),
        (["--utm-zone", "21H", "--from", "576039,6135625", "--to", "572118,6136415"], "UTM zone"),
        (["--utm-zone", "21S", "--from", "576039", "--to", "572118,6136415"], "--from"),
        (["--from", "1,2", "--from-latlon", "1,2"], "either"),
        ([], "either"),
    ],
)
def test_bearing_errors(capsys, argv, message):
    pytest.importorskip("pyproj")
    assert main(["bearing", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rumbo: error:") and message in err and err.count("\n") == 1


def test_bearing_on_another_grid_and_bad_combinations(capsys):
    assert main(["bearing", "--crs", "EPSG:5382", "--from", "576039,6135625", "--to", "572118,6136415", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["grid_bearing_deg"] == pytest.approx(360 - 78.6, abs=0.05)
    assert "SIRGAS-ROU98" in document["zone"]
    for argv in (
        ["--crs", "EPSG:5382", "--utm-zone", "21S", "--from", "1,2", "--to", "3,4"],
        ["--crs", "EPSG:5382", "--from-latlon", "-34.9,-56.1", "--to-latlon", "-34.8,-56.1"],
        ["--crs", "EPSG:4326", "--from", "1,2", "--to", "3,4"],
    ):
        assert main(["bearing", *argv]) == 2
        assert capsys.readouterr().err.count("\n") == 1
