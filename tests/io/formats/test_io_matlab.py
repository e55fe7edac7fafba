"""MATLAB .mat files (issue 26, item 3d): v5 and v7.3, matrices and named variables mapped
like CSV columns; files written by tests/support/matlab_writer.py."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import FileFormatError
from rumbo.io import detect_format, read_log

pytest.importorskip("h5py")
from support.matlab_writer import write_v5, write_v73  # noqa: E402

WRITERS = {"v5": write_v5, "v7.3": write_v73}


def _session(n=240, seed=5):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    mag = 40.0 * d / np.linalg.norm(d, axis=1, keepdims=True) + [6.0, -3.0, 2.0]  # µT, a turned board
    gyro = rng.normal(0.0, 0.4, (n, 3))
    acc = rng.normal(0.0, 0.1, (n, 3)) + [0.0, 0.0, -9.79]
    return 0.01 * np.arange(n), mag, gyro, acc


@pytest.mark.parametrize("version", WRITERS)
def test_one_n_by_4_matrix_per_sensor(tmp_path, version):
    """[t x y z]: the orientation of a v7.3 file (stored transposed) comes out as MATLAB's."""
    t, mag, gyro, acc = _session()
    path = tmp_path / "session.mat"
    WRITERS[version](path, {"mag": np.column_stack([t, mag]), "acc": np.column_stack([t, acc]), "note": "hand turn"})
    assert detect_format(path) == "matlab"
    log = read_log(path)
    np.testing.assert_allclose(log.magnetometer, mag, rtol=1e-12)
    np.testing.assert_allclose(log.time, t, atol=1e-12)
    np.testing.assert_allclose(log.accelerometer, acc / 9.80665, rtol=1e-12)  # |a| 9.79 at rest: m/s²
    assert log.metadata["format"] == f"matlab {version}"
    assert "acc.1" in log.extra  # the accelerometer's own time column


@pytest.mark.parametrize("version", WRITERS)
def test_a_gyroscope_file_of_its_own_needs_the_magnetometer(tmp_path, version):
    t, _, gyro, _ = _session()
    path = tmp_path / "gyro.mat"
    WRITERS[version](path, {"gyro": np.column_stack([t, gyro])})
    with pytest.raises(FileFormatError, match=r"no magnetometer columns mx, my, mz .*gyro\.1.*--columns mx="):
        read_log(path)


@pytest.mark.parametrize("version", WRITERS)
def test_named_vectors_and_a_sampling_rate(tmp_path, version):
    t, mag, gyro, _ = _session()
    variables = {"mx": mag[:, 0], "my": mag[:, 1], "mz": mag[:, 2], "fs": 100.0}
    variables.update({"gx": gyro[:, 0], "gy": gyro[:, 1], "gz": gyro[:, 2]})
    path = tmp_path / "vectors.mat"
    WRITERS[version](path, variables)
    log = read_log(path, units="uT")
    np.testing.assert_allclose(log.magnetometer, mag, rtol=1e-12)
    np.testing.assert_allclose(log.gyroscope, gyro, rtol=1e-12)
    np.testing.assert_allclose(log.time, t, atol=1e-12)
    assert log.magnetometer_units == "uT"
    assert any("sampling rate fs = 100 Hz" in note for note in log.notes)


@pytest.mark.parametrize("version", WRITERS)
@pytest.mark.parametrize("spec", ["data.{k}", "data(:,{k})", "data(:, {k})"])
def test_columns_maps_a_matrix_s_columns(tmp_path, version, spec):
    t, mag, gyro, _ = _session()
    path = tmp_path / "data.mat"
    WRITERS[version](path, {"data": np.column_stack([t, gyro, mag])})
    columns = {"t": spec.format(k=1), **{f"m{axis}": spec.format(k=5 + j) for j, axis in enumerate("xyz")}}
    columns.update({f"g{axis}": spec.format(k=2 + j) for j, axis in enumerate("xyz")})
    log = read_log(path, columns)
    np.testing.assert_allclose(log.magnetometer, mag, rtol=1e-12)
    np.testing.assert_allclose(log.gyroscope, gyro, rtol=1e-12)
    np.testing.assert_allclose(log.time, t, atol=1e-12)


@pytest.mark.parametrize("version", WRITERS)
def test_a_struct_s_fields_and_units_in_names(tmp_path, version):
    t, mag, gyro, _ = _session()
    path = tmp_path / "struct.mat"
    WRITERS[version](path, {"imu": {"mag_uT": mag, "gyro": gyro, "time": t}})
    log = read_log(path)
    np.testing.assert_allclose(log.magnetometer, mag, rtol=1e-12)
    np.testing.assert_allclose(log.gyroscope, gyro, rtol=1e-12)
    np.testing.assert_allclose(log.time, t, atol=1e-12)
    assert log.magnetometer_units == "uT"


def test_compressed_v7_integers_and_what_is_not_a_table(tmp_path):
    """MATLAB's save -v7 compresses each variable; counts are often int16; text, cells, complex
    numbers, 3-D arrays and struct arrays are left out."""
    import scipy.io

    t, mag, _, _ = _session()
    counts = np.round(mag * 10).astype(np.int16)
    path = tmp_path / "v7.mat"
    variables = {
        "mag": counts,
        "t": t,
        "label": "board 3",
        "cells": np.array([[1.0, "x"]], dtype=object),
        "z": np.ones(5) * 1j,
        "cube": np.ones((4, 3, 2)),
        "runs": np.array([{"a": 1.0}, {"a": 2.0}], dtype=object),
    }
    scipy.io.savemat(path, variables, do_compression=True)
    log = read_log(path)
    np.testing.assert_array_equal(log.magnetometer, counts.astype(float))
    np.testing.assert_allclose(log.time, t)
    assert log.magnetometer_units == "counts" and set(log.extra) == set()


def test_a_wide_matrix_and_another_rate(tmp_path):
    t, mag, gyro, _ = _session()
    path = tmp_path / "wide.mat"
    write_v5(path, {"mag": mag.T, "gyro": gyro[::2]})  # 3×N, and a gyroscope at half the rate
    log = read_log(path)
    np.testing.assert_allclose(log.magnetometer, mag, rtol=1e-12)
    assert log.gyroscope is None
    assert any("mag is 3x240: its rows read as columns" in note for note in log.notes)
    assert any("gyro.1 has 120 rows" in note and "left out" in note for note in log.notes)


def test_cli_fit_and_bad_files_are_one_line(tmp_path, capsys):
    t, mag, _, _ = _session()
    good = tmp_path / "good.mat"
    write_v73(good, {"mag": np.column_stack([t, mag])})
    out = tmp_path / "cal.json"
    assert main(["fit", str(good), "--units", "uT", "--quiet", "-o", str(out)]) == 0
    assert out.exists()
    capsys.readouterr()
    cases = {
        "text.mat": (write_v5, {"label": "only text"}, "no numeric vector or matrix"),
        "unknown.mat": (write_v5, {"data": np.column_stack([t, mag])}, "--columns mx="),
        "ragged.mat": (write_v5, {"mx": mag[:, 0], "my": mag[:-1, 1], "mz": mag[:, 2]}, "different lengths"),
        "bad_column.mat": (write_v5, {"mag": mag}, "no column named 'mag.7'"),
    }
    for name, (write, variables, message) in cases.items():
        path = tmp_path / name
        write(path, variables)
        argv = ["fit", str(path), "--quiet", "-o", str(tmp_path / f"{name}.json")]
        if name == "bad_column.mat":
            argv += ["--columns", "mx=mag.7,my=mag.2,mz=mag.3"]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("rumbo: error: ") and str(path) in err, err
        assert message in err, err
        assert not (tmp_path / f"{name}.json").exists()


@pytest.mark.parametrize("version", WRITERS)
def test_damaged_files(tmp_path, version):
    t, mag, _, _ = _session()
    path = tmp_path / "cut.mat"
    WRITERS[version](path, {"mag": np.column_stack([t, mag])})
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(FileFormatError, match="cut.mat"):
        read_log(path)
    path.write_bytes(data[:600])
    with pytest.raises(FileFormatError, match="cut.mat"):
        read_log(path)


def test_matlab_style_columns_on_the_command_line(tmp_path, capsys):
    t, mag, _, _ = _session()
    path = tmp_path / "data.mat"
    write_v5(path, {"data": np.column_stack([t, mag])})
    out = tmp_path / "cal.json"
    columns = "t=data(:,1),mx=data(:,2),my=data(:, 3),mz=data.4"
    assert main(["fit", str(path), "--columns", columns, "--units", "uT", "--quiet", "-o", str(out)]) == 0, (
        capsys.readouterr().err
    )
    assert '"raw_units": "uT"' in out.read_text()


def test_hdf5_without_matlab_s_userblock_named_mat(tmp_path):
    """h5py's own files, saved as .mat for MATLAB's h5read: read as v7.3 (column-major as well)."""
    import h5py

    t, mag, _, _ = _session()
    path = tmp_path / "h5py.mat"
    with h5py.File(path, "w") as handle:
        handle["mag"] = np.column_stack([t, mag]).T
    assert detect_format(path) == "matlab"
    np.testing.assert_allclose(read_log(path).magnetometer, mag)


def test_a_magnetometer_and_a_gyroscope_in_files_of_their_own_are_merged_on_time(tmp_path, capsys):
    """The seed's board as its users log it: an N×4 [t x y z] matrix per sensor in v7.3 files,
    the magnetometer at 25 Hz and the gyroscope at 100 Hz, each on its own clock (96.8 s apart)."""
    from rumbo.cli import main
    from rumbo.sim import Accelerometer, Gyroscope, Magnetometer, simulate_recording

    rec = simulate_recording(Magnetometer(hard_iron=[30, -12, 4], noise=0.2), n=6000, attitude="tumble",
                             rate_hz=100.0, gyroscope=Gyroscope(), accelerometer=Accelerometer(), seed=3)  # fmt: skip
    every = np.arange(0, 6000, 4)
    write_v73(tmp_path / "mag.mat", {"mag": np.column_stack([rec.time[every] + 100.0, rec.magnetometer[every]])})
    write_v73(tmp_path / "gyro.mat", {"gyro": np.column_stack([rec.time + 3.2, rec.gyroscope])})
    assert main(["inspect", str(tmp_path / "mag.mat"), "--units", "uT", "--with", str(tmp_path / "gyro.mat")]) == 0
    out = capsys.readouterr().out
    assert "gyroscope" in out and "offset +96.80" in out
    assert "the MATLAB v7.3 variables' names" in out


def test_a_long_double_beyond_float64_is_left_out_not_a_numpy_warning(tmp_path):
    """Found by atheris on a damaged v7.3 file: a long-double variable past float64's range
    overflowed in numpy's cast (a RuntimeWarning on the user's terminal); it is inf, and the
    signal is left out with a note."""
    import h5py

    t, mag, _, _ = _session()
    path = tmp_path / "damaged.mat"
    write_v73(path, {"mag": np.column_stack([t, mag])})
    with h5py.File(path, "a") as handle:  # a float128 dataset, as the damaged file held
        huge = np.full((4, len(t)), np.longdouble("1e400"), dtype=np.longdouble)
        huge[0] = t
        handle.create_dataset("acc", data=huge).attrs["MATLAB_class"] = np.bytes_("double")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        log = read_log(path)
    np.testing.assert_allclose(log.magnetometer, mag)
    assert log.accelerometer is None or not np.isfinite(log.accelerometer).any()
