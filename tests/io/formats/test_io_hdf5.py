"""HDF5 recordings in the BROAD layout: a tiny file the test writes, and the real BROAD trials."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.errors import FileFormatError
from rumbo.io import read_log
from rumbo.io.formats.hdf5 import ATTITUDE_SOURCE
from rumbo.io.log import REFERENCE_ATTITUDE_COLUMNS

h5py = pytest.importorskip("h5py")

FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])  # written out again here: x kept, y and z negated
ENU_TO_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _write_broad(path, rng, n=40):
    """A BROAD-like file of a z-up IMU in a known ENU field, at random attitudes."""
    attitude = Rotation.random(n, random_state=1)  # IMU (z-up) → ENU
    field_enu = np.array([0.0, 18.0, -45.0])  # north 18 µT, down 45 µT, in ENU
    gravity_up = np.array([0.0, 0.0, 9.81])  # specific force at rest points up
    with h5py.File(path, "w") as handle:
        handle["imu_mag"] = attitude.inv().apply(field_enu)
        handle["imu_acc"] = attitude.inv().apply(gravity_up)
        quat = attitude.as_quat()[:, [3, 0, 1, 2]]
        quat[3] = np.nan  # optical tracking dropped out
        handle["opt_quat"] = quat
        handle["movement"] = np.arange(n) % 2 == 0
        handle.attrs["sampling_rate"] = 285.714
    return attitude, field_enu


def test_round_trip_in_rumbo_frames(tmp_path, rng):
    path = tmp_path / "trial.hdf5"
    attitude, field_enu = _write_broad(path, rng)
    log = read_log(path)
    assert log.magnetometer_units == "uT" and log.accelerometer_units == "g"
    with h5py.File(path) as handle:
        np.testing.assert_allclose(log.magnetometer, handle["imu_mag"][()] @ FLU_TO_FRD.T, rtol=0, atol=1e-12)
    np.testing.assert_allclose(log.time, np.arange(40) / 285.714, rtol=1e-15)
    assert log.attitude_reference and log.attitude_source == ATTITUDE_SOURCE
    quat = log.attitude
    assert np.isnan(quat[3]).all() and np.isfinite(np.delete(quat, 3, axis=0)).all()
    good = np.delete(np.arange(40), 3)
    reference = Rotation.from_quat(quat[good][:, [1, 2, 3, 0]])
    # The converted reference maps FRD body vectors to NED: the field lands on NED north/down
    # and the accelerometer on (0, 0, -1) g, to float64 rounding.
    np.testing.assert_allclose(
        reference.apply(log.magnetometer[good]), np.tile(ENU_TO_NED @ field_enu, (39, 1)), atol=1e-9
    )
    np.testing.assert_allclose(
        reference.apply(log.accelerometer[good]), np.tile([0, 0, -9.81 / 9.80665], (39, 1)), atol=1e-12
    )
    np.testing.assert_array_equal(log.extra["movement"], np.arange(40) % 2 == 0)


def test_units_convert_on_request(tmp_path, rng):
    path = tmp_path / "trial.h5"
    _write_broad(path, rng)
    micro = read_log(path)
    gauss = read_log(path, units="gauss")  # 1 gauss = 100 µT
    np.testing.assert_allclose(gauss.magnetometer, micro.magnetometer / 100.0, rtol=1e-15)


def test_truncated_and_wrong_layout(tmp_path, rng, capsys):
    path = tmp_path / "trial.hdf5"
    _write_broad(path, rng)
    truncated = tmp_path / "cut.hdf5"
    truncated.write_bytes(path.read_bytes()[:1500])
    assert main(["fit", str(truncated)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a readable HDF5 file" in err
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as handle:
        handle["accel"] = np.zeros((3, 3))
    with pytest.raises(FileFormatError, match="no dataset imu_mag") as refused:
        read_log(other)
    assert "damaged" not in str(refused.value)  # another layout, not a damaged file
    with h5py.File(other, "w") as handle:
        handle["imu_mag"] = np.zeros((3, 2))
    with pytest.raises(FileFormatError, match=r"has shape \(3, 2\); expected \(N, 3\)$"):
        read_log(other)


def test_broad_reference_agrees_with_sensors(shared_data):
    log = read_log(shared_data("broad", "02_undisturbed_slow_rotation_B.hdf5"))
    quat = log.attitude
    rest = np.isfinite(quat).all(axis=1) & (log.extra["movement"] == 0)
    reference = Rotation.from_quat(quat[rest][:, [1, 2, 3, 0]])
    gravity = reference.apply(log.accelerometer[rest]).mean(axis=0)
    # At rest the accelerometer reads (0, 0, -1) g in NED; 0.02 g allows ~1° of reference
    # misalignment and the accelerometer's factory calibration.
    np.testing.assert_allclose(gravity, [0.0, 0.0, -1.0], atol=0.02)
    field = reference.apply(log.magnetometer[rest]).mean(axis=0)
    # The BROAD README: the reference is aligned to this IMU's magnetic north within ±1.5°.
    assert abs(np.degrees(np.arctan2(field[1], field[0]))) < 1.5
    # Berlin's inclination (WMM2020 at 52.5° N, 13.3° E: 68.3°); 2° covers the IMU's residual
    # calibration and the indoor lab's local disturbance.
    inclination = np.degrees(np.arctan2(field[2], np.hypot(field[0], field[1])))
    assert abs(inclination - 68.3) < 2.0


def test_reference_attitude_reaches_rumbo_apply(tmp_path, rng):
    path = tmp_path / "trial.hdf5"
    _write_broad(path, rng)
    cal = tmp_path / "cal.json"
    from rumbo.model import Calibration

    Calibration([0.0, 0.0, 0.0], np.eye(3), units="uT", raw_units="uT").save(cal)
    out = tmp_path / "out.csv"
    assert main(["apply", str(cal), str(path), "-o", str(out)]) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert set(REFERENCE_ATTITUDE_COLUMNS) <= set(header) and "movement" in header
    applied = read_log(out)
    np.testing.assert_allclose(applied.extra["reference_qw"], read_log(path).attitude[:, 0], rtol=1e-9)


def test_evaluate_compares_with_the_reference_orientation(tmp_path, rng, capsys):
    """A BROAD-layout recording with exact sensors: rumbo evaluate reads the reference
    attitude and finds zero error (the identity calibration is the truth here)."""
    path = tmp_path / "trial.hdf5"
    _write_broad(path, rng, n=60)
    cal = tmp_path / "identity.json"
    from rumbo.model import Calibration

    Calibration(np.zeros(3), np.eye(3), 48.5, "uT", "uT", "identity").save(cal)
    assert main(["evaluate", str(path), "--calibration", str(cal), "--json"]) == 0
    import json

    angles = json.loads(capsys.readouterr().out)["angles"]
    assert set(angles) == {"yaw", "pitch", "roll"}
    for stats in angles.values():
        assert stats["n"] >= 50 and stats["max_abs_deg"] < 1e-6  # the dropped-out row is skipped


def test_evaluate_reads_the_reference_columns_rumbo_apply_wrote(tmp_path, rng, capsys):
    """The reference attitude survives a round trip through 'rumbo apply' (as reference_qw..qz
    columns of its CSV): rumbo evaluate on that CSV finds the same zero error."""
    path = tmp_path / "trial.hdf5"
    _write_broad(path, rng, n=60)
    cal = tmp_path / "identity.json"
    from rumbo.model import Calibration

    Calibration(np.zeros(3), np.eye(3), 48.5, "uT", "uT", "identity").save(cal)
    applied = tmp_path / "applied.csv"
    assert main(["apply", str(cal), str(path), "-o", str(applied)]) == 0
    assert main(["evaluate", str(applied), "--calibration", str(cal), "--json"]) == 0
    import json

    angles = json.loads(capsys.readouterr().out)["angles"]
    assert all(stats["n"] >= 50 and stats["max_abs_deg"] < 1e-6 for stats in angles.values())


@pytest.mark.parametrize("rate", [1e-310, -100.0, 0.0])
def test_an_unusable_sampling_rate_leaves_the_log_without_times(tmp_path, rng, rate):
    # 1e-310 Hz (found by make fuzz) overflowed the times to inf with a numpy warning.
    path = tmp_path / "trial.hdf5"
    _write_broad(path, rng)
    with h5py.File(path, "r+") as handle:
        handle.attrs["sampling_rate"] = rate
    with np.errstate(all="raise"):
        log = read_log(path)
    assert log.time is None and any("not a usable rate" in note for note in log.notes)
