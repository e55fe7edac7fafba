"""Refusals that hold for every method (issue 25, item 3), and refusals that say what the data
show (items 5b, 5c): a calibration no sensor can have — K that mirrors the frame, an offset far
beyond the field, a fit from too few samples for its parameters — exits 2 and writes nothing,
whatever fitted it, and ``rumbo export`` refuses such a file too.

Every log here is made by the test: a PX4 ULog of 31 samples at 1 Hz (PX4's default logging
profile, as in the issue) and CSV logs with the attitude of each row.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.errors import DegenerateDataError, ImplausibleResultError, MirrorImageError
from rumbo.fit.checks import EQUATIONS_PER_PARAMETER, MAX_OFFSET_FIELDS, check_moved, check_plausible
from rumbo.io import write_delimited
from rumbo.model import Calibration

pytest.importorskip("pyulog")
from support.ulog_writer import INFO, SENSOR_MAG, VEHICLE_ATTITUDE, write_ulog  # noqa: E402

#: The Earth's field in gauss (north, east, down), and as --field in µT.
FIELD_GAUSS = np.array([0.17, -0.03, -0.15])
FIELD = ["--field", "17,-3,-15", "--field-units", "uT"]
OFFSET_GAUSS = np.array([0.05, -0.1, 0.02])
METHODS = ["sphere", "diagonal", "ellipsoid", "auto", "orientations"]


def attitudes(n: int, yaw_span: float, tilt: float, seed: int = 1) -> Rotation:
    """``n`` attitudes: yaw over ``yaw_span`` radians, pitch and roll with ``tilt`` radians of scatter."""
    rng = np.random.default_rng(seed)
    yaw = np.linspace(0.3, 0.3 + yaw_span, n) + rng.normal(0.0, 0.01, n)
    return Rotation.from_euler("ZYX", np.column_stack([yaw, rng.normal(0, tilt, n), rng.normal(0, tilt, n)]))


def readings(attitude: Rotation, seed: int = 1, noise: float = 0.003) -> np.ndarray:
    rng = np.random.default_rng(seed + 100)
    return attitude.inv().apply(FIELD_GAUSS) + OFFSET_GAUSS + rng.normal(0.0, noise, (len(attitude), 3))


def write_px4(path, attitude: Rotation, magnetometer: np.ndarray) -> None:
    """A ULog with sensor_mag (gauss) and vehicle_attitude, one sample a second."""
    n = len(attitude)
    t = (1_000_000 + np.arange(n) * 1_000_000).astype(np.uint64)
    mag = {"timestamp": t, "timestamp_sample": t, "device_id": np.full(n, 1, np.uint32)}
    mag.update({axis: magnetometer[:, k].astype(np.float32) for k, axis in enumerate("xyz")})
    mag.update(temperature=np.zeros(n, np.float32), error_count=np.zeros(n, np.uint32))
    q = attitude.as_quat()[:, [3, 0, 1, 2]]
    pose = {"timestamp": t, "timestamp_sample": t, "quat_reset_counter": np.zeros(n, np.uint8)}
    for k in range(4):
        pose[f"q[{k}]"] = q[:, k].astype(np.float32)
        pose[f"delta_q_reset[{k}]"] = np.zeros(n, np.float32)
    write_ulog(path, [("sensor_mag", 0, SENSOR_MAG, mag), ("vehicle_attitude", 0, VEHICLE_ATTITUDE, pose)], info=INFO)


def write_poses_csv(path, attitude: Rotation, magnetometer: np.ndarray, **extra) -> None:
    yaw, pitch, roll = np.degrees(attitude.as_euler("ZYX")).T
    columns = {"time": np.arange(len(attitude), dtype=float), "mx": magnetometer[:, 0], "my": magnetometer[:, 1]}
    columns.update(mz=magnetometer[:, 2], yaw_deg=yaw, pitch_deg=pitch, roll_deg=roll, **extra)
    write_delimited(path, columns)


def error_line(argv: list[str], capsys) -> str:
    """The one error line of a run that must exit 2."""
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()
    errors = [line for line in err if line.startswith("rumbo: error: ")]
    assert len(errors) == 1 and err[-1] == errors[0] and "Traceback" not in "\n".join(err), err
    return errors[0]


@pytest.fixture(scope="module")
def static_ulog(tmp_path_factory):
    """The issue's log: 31 samples at 1 Hz of a vehicle standing still."""
    path = tmp_path_factory.mktemp("static") / "static.ulg"
    attitude = attitudes(31, 0.0, 0.01)
    write_px4(path, attitude, readings(attitude))
    return path


@pytest.mark.parametrize("method", METHODS)
def test_a_sensor_that_did_not_move_is_told_so_first_by_every_method(method, static_ulog, tmp_path, capsys):
    output = tmp_path / "cal.json"
    error = error_line(["fit", str(static_ulog), "--method", method, *FIELD, "-o", str(output)], capsys)
    assert "the sensor did not move" in error
    assert "hyperboloid" not in error and "unit" not in error
    assert not output.exists()


def test_a_static_accelerometer_is_told_so_too(tmp_path, capsys):
    rng = np.random.default_rng(3)
    path = tmp_path / "acc.csv"
    acc = np.array([0.1, -0.2, -9.8]) + rng.normal(0.0, 0.02, (200, 3))
    write_delimited(path, {"ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2]})
    error = error_line(["fit", str(path), "--sensor", "accelerometer", "-o", str(tmp_path / "a.json")], capsys)
    assert "did not move" in error and "accelerometer readings" in error


@pytest.mark.parametrize(
    ("seed", "yaw_span", "tilt", "cause"),
    [(2, 0.05, 0.02, "times the field's radius"), (3, 0.1, 0.005, "mirrors the sensor frame")],
)
def test_a_runaway_fit_to_known_orientations_is_refused_and_nothing_written(
    seed, yaw_span, tilt, cause, tmp_path, capsys
):
    # 31 poses at 1 Hz that turn by 3° to 6° with a little tilt (a vehicle on the ground): the
    # poses do not determine K and b, and the fit runs away (the offset of 10⁴ fields)
    # or mirrors the frame; both are refused, and the field given is named as a thing to check.
    attitude = attitudes(31, yaw_span, tilt, seed)
    path = tmp_path / "poses.ulg"
    write_px4(path, attitude, readings(attitude, seed))
    output = tmp_path / "cal.json"
    error = error_line(["fit", str(path), "--method", "orientations", *FIELD, "-o", str(output)], capsys)
    assert cause in error and "check the field" in error
    assert not output.exists()


def test_too_few_samples_for_the_parameters_is_refused(tmp_path, capsys):
    attitude = attitudes(31, 2.0, 0.3)
    path = tmp_path / "short.csv"
    write_poses_csv(path, attitude, readings(attitude))
    output = tmp_path / "cal.json"
    # The ellipsoid's 9 parameters need 5 × 9 = 45 samples; 31 give the sphere's 4 enough.
    error = error_line(["fit", str(path), "--method", "ellipsoid", "--units", "gauss", "-o", str(output)], capsys)
    assert "31 samples fitted 9 parameters" in error and "45 samples" in error
    assert not output.exists()
    assert main(["fit", str(path), "--method", "sphere", "--units", "gauss", "-o", str(output)]) == 0
    assert output.exists()


def test_too_few_samples_with_the_motors_field_is_refused(tmp_path, capsys):
    # The sphere's 4 parameters and the motors' field's 3 (per ampere) need 35 samples.
    n = 34
    attitude = attitudes(n, 6.0, 0.4)
    current = np.linspace(0.0, 20.0, n) * (np.arange(n) % 2)
    magnetometer = readings(attitude) + np.outer(current, [0.002, -0.001, 0.003])
    path = tmp_path / "motors.csv"
    write_poses_csv(path, attitude, magnetometer, current=current)
    output = tmp_path / "cal.json"
    argv = ["fit", str(path), "--method", "sphere", "--units", "gauss", "--compensate", "current", "-o", str(output)]
    assert "34 samples fitted 7 parameters" in error_line(argv, capsys)
    assert not output.exists()


def test_an_accelerometer_fit_from_too_few_samples_is_refused(tmp_path, capsys):
    rng = np.random.default_rng(4)
    directions = rng.normal(size=(40, 3))
    acc = 9.81 * directions / np.linalg.norm(directions, axis=1, keepdims=True) + rng.normal(0.0, 0.02, (40, 3))
    path = tmp_path / "acc.csv"
    write_delimited(path, {"ax": acc[:, 0], "ay": acc[:, 1], "az": acc[:, 2]})
    output = tmp_path / "acc.json"
    error = error_line(
        ["fit", str(path), "--sensor", "accelerometer", "--method", "ellipsoid", "-o", str(output)], capsys
    )
    assert "40 samples fitted 9 parameters" in error and not output.exists()


def test_export_refuses_a_calibration_file_no_sensor_can_have(tmp_path, capsys):
    rng = np.random.default_rng(5)
    directions = rng.normal(size=(500, 3))
    raw = 45.0 * directions / np.linalg.norm(directions, axis=1, keepdims=True) + [20.0, -5.0, 3.0]
    path = tmp_path / "sweep.csv"
    write_delimited(path, {"mx": raw[:, 0], "my": raw[:, 1], "mz": raw[:, 2]})
    good = tmp_path / "cal.json"
    assert main(["fit", str(path), "--units", "uT", "-q", "-o", str(good)]) == 0
    document = json.loads(good.read_text())
    cases = {
        "mirror.json": {"soft_iron_matrix": (np.diag([1.0, 1.0, -1.0]) @ document["soft_iron_matrix"]).tolist()},
        "offset.json": {"hard_iron_offset": [840.0 * 45, 4983.0 * 45, 5216.0 * 45]},
    }
    for name, change in cases.items():
        broken = tmp_path / name
        broken.write_text(json.dumps({**document, **change}))
        header = tmp_path / f"{name}.h"
        error = error_line(["export", str(broken), "--format", "c-header", "-o", str(header)], capsys)
        assert ("mirrors" in error) if name == "mirror.json" else ("times the field's radius" in error)
        assert not header.exists()
        # Every command that reads a calibration file refuses it the same way.
        corrected = tmp_path / f"{name}.csv"
        assert error_line(["apply", str(broken), str(path), "-o", str(corrected)], capsys) == error
        assert not corrected.exists()
    short = tmp_path / "short.json"
    short.write_text(json.dumps({**document, "quality": {**document["quality"], "n_samples": 20}}))
    error = error_line(["export", str(short), "--format", "px4"], capsys)
    assert "20 samples fitted 9 parameters" in error
    assert main(["export", str(good), "--format", "c-header", "-o", str(tmp_path / "good.h")]) == 0


def test_the_rules_are_stated_from_the_parameters_and_the_field():
    calibration = Calibration(np.zeros(3), np.eye(3) / 45.0, method="ellipsoid/als/symmetric")
    check_plausible(calibration, n_samples=EQUATIONS_PER_PARAMETER * 9, parameters=9)
    with pytest.raises(ImplausibleResultError, match="44 samples fitted 9 parameters"):
        check_plausible(calibration, n_samples=EQUATIONS_PER_PARAMETER * 9 - 1, parameters=9)
    # Known orientations give three equations a sample: 12 parameters need 20 samples.
    check_plausible(calibration, n_samples=20, parameters=12, equations_per_sample=3)
    with pytest.raises(ImplausibleResultError):
        check_plausible(calibration, n_samples=19, parameters=12, equations_per_sample=3)
    # An offset of up to MAX_OFFSET_FIELDS times the field is a sensor's; beyond it, a runaway.
    check_plausible(Calibration(np.array([MAX_OFFSET_FIELDS * 44.0, 0, 0]), np.eye(3) / 45.0))
    with pytest.raises(ImplausibleResultError, match="times the field's radius"):
        check_plausible(Calibration(np.array([MAX_OFFSET_FIELDS * 46.0, 0, 0]), np.eye(3) / 45.0))
    with pytest.raises(MirrorImageError, match="mirrors"):
        check_plausible(Calibration(np.zeros(3), np.diag([1.0, 1.0, -1.0])))


def test_a_sensor_that_moved_little_is_not_called_static():
    rng = np.random.default_rng(6)
    attitude = attitudes(200, np.radians(20.0), 0.0)
    check_moved(attitude.inv().apply(FIELD_GAUSS) + OFFSET_GAUSS + rng.normal(0.0, 0.002, (200, 3)))
    with pytest.raises(DegenerateDataError, match="did not move"):
        check_moved(np.tile(FIELD_GAUSS, (200, 1)) + rng.normal(0.0, 0.002, (200, 3)))


def test_a_gauss_log_of_the_earths_size_is_not_told_its_unit_is_wrong(tmp_path, capsys):
    # 31 samples over 6° of yaw: a sphere fit cannot find the field's size from them, but
    # readings of 0.3 G are the Earth's field in gauss, so the unit is not what to doubt.
    attitude = attitudes(31, 0.1, 0.005)
    path = tmp_path / "arc.ulg"
    write_px4(path, attitude, readings(attitude))
    error = error_line(["fit", str(path), "--method", "sphere", "-o", str(tmp_path / "cal.json")], capsys)
    assert "probably not gauss" not in error
    assert "the unit is right" in error and "0.302 gauss" in error
    # The same readings declared in µT are 0.29 µT: the unit is doubted.
    write_poses_csv(tmp_path / "arc.csv", attitude, readings(attitude))
    error = error_line(["fit", str(tmp_path / "arc.csv"), "--units", "uT", "--method", "sphere"], capsys)
    assert "probably not uT" in error


def _offset_z(span: float, tilt: float) -> np.ndarray:
    from rumbo.fit.known_orientations import OrientationCalibrator

    z = []
    for seed in range(300):
        attitude = attitudes(31, span, tilt, seed)
        fit = OrientationCalibrator(field_ned=FIELD_GAUSS, units="gauss", robust=False).fit(
            readings(attitude, seed), attitude
        )
        z.append((fit.calibration_.hard_iron_offset - OFFSET_GAUSS) / fit.offset_std_)
    return np.abs(np.array(z))


def test_the_offsets_standard_error_covers_its_error_where_the_poses_tilt():
    """Monte Carlo over 300 logs of 31 poses (noise 3 mG): turning all round and tilting 30°,
    the offset's error is within one first-order standard error about 68 % of the time and
    within two about 95 %; turning 57° and tilting 3°, it understates the error (the noise in
    the samples biases the fit), which is why it only decides whether the poses determine the
    offset and is not printed as an uncertainty."""
    tilted = _offset_z(6.0, 0.5)
    # 900 components: a binomial's 3σ band around 68.3 % and 95.4 % is about ±4.7 % and ±2.1 %
    assert 0.63 < np.mean(tilted < 1.0) < 0.74 and 0.93 < np.mean(tilted < 2.0) < 0.975
    level = _offset_z(1.0, 0.05)
    assert np.mean(level < 2.0) < 0.9


def test_poses_that_turn_without_tilting_leave_the_offset_undetermined(tmp_path, capsys):
    # 31 poses turning 30° with 1° of tilt: no runaway the other rules catch (the offset is a few
    # fields, the frame is not mirrored), but its standard error is most of the field.
    attitude = attitudes(31, 0.52, 0.02, 1)
    path = tmp_path / "turned.ulg"
    write_px4(path, attitude, readings(attitude, 1))
    output = tmp_path / "cal.json"
    error = error_line(["fit", str(path), "--method", "orientations", *FIELD, "-o", str(output)], capsys)
    assert "the poses do not determine the hard-iron offset" in error and "tilt" in error
    assert not output.exists()
