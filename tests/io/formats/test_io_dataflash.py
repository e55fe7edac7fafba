"""ArduPilot DataFlash reader: binary and text logs written by tests/support/dataflash_writer.py."""

from __future__ import annotations

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.errors import FileFormatError
from rumbo.io import read_log
from rumbo.io.formats import detect_format

pytest.importorskip("pymavlink")
from support.dataflash_writer import write_bin, write_text  # noqa: E402

OFS = np.array([-120.0, 85.0, 40.0])  # mGauss, logged in every MAG message
DIA, ODI, SCALE = (1.05, 0.96, 1.01), (0.02, -0.01, 0.015), 1.1


def _messages(rng, n=120, with_parameters=True):
    """The log ArduPilot would write for raw fields m: MAG = s·D·(m + OFS) (+ MOT = 0)."""
    raw = np.round(rng.normal(0.0, 250.0, size=(n, 3)))
    d = np.array([[DIA[0], ODI[0], ODI[1]], [ODI[0], DIA[1], ODI[2]], [ODI[1], ODI[2], DIA[2]]])
    logged = np.round(SCALE * (raw + OFS) @ d.T)  # MagX.. are int16 in the log
    messages = []
    if with_parameters:
        for axis, dia, odi in zip("XYZ", DIA, ODI):
            messages += [("PARM", [0, f"COMPASS_DIA_{axis}", dia]), ("PARM", [0, f"COMPASS_ODI_{axis}", odi])]
        messages.append(("PARM", [0, "COMPASS_SCALE", SCALE]))
    for i in range(n):
        t = 1_000_000 + 10_000 * i
        messages.append(("IMU", [t - 5_000, 0, 0.0, 0.0, 0.0, 0.1, 0.2, -9.80665, 0, 0, 25.0, 1, 1, 400, 400]))
        messages.append(("MAG", [t, 0, *(int(v) for v in logged[i]), *(int(v) for v in OFS), 0, 0, 0, 1, t]))
        messages.append(("MAG", [t, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, t]))
    exact = np.linalg.solve(SCALE * d, logged.T).T - OFS  # float64 inverse of float32 parameters
    return messages, raw, exact


@pytest.mark.parametrize("kind", ["bin", "log"])
def test_round_trip_undoes_the_correction(tmp_path, rng, kind):
    messages, raw, exact = _messages(rng)
    path = tmp_path / f"flight.{kind}"
    (write_bin if kind == "bin" else write_text)(path, messages)
    assert detect_format(path) == "dataflash"
    log = read_log(path)
    assert log.magnetometer_units == "mgauss" and len(log) == len(raw)
    # PARM values are float32 in the log (7 digits): the undone field matches the exact
    # inverse to ~1e-7 relative, and the raw field to within the int16 rounding of MAG
    # (±0.5 mGauss through (s·D)⁻¹, whose norm is below 1.1).
    np.testing.assert_allclose(log.magnetometer, exact, rtol=0, atol=1e-3)
    np.testing.assert_allclose(log.magnetometer, raw, rtol=0, atol=0.55 * np.sqrt(3) * 1.1)
    np.testing.assert_allclose(log.accelerometer[:, 2], -1.0, rtol=1e-6)
    np.testing.assert_allclose(log.time, np.arange(len(raw)) * 0.01, atol=1e-9)


def test_without_parameters_only_offsets_are_undone(tmp_path, rng):
    messages, raw, _ = _messages(rng, with_parameters=False)
    path = tmp_path / "flight.bin"
    write_bin(path, messages)
    log = read_log(path)
    assert "holds no COMPASS_DIA/ODI" in log.notes[0]
    logged = np.array([m[1][2:5] for m in messages if m[0] == "MAG" and m[1][1] == 0], dtype=float)
    np.testing.assert_array_equal(log.magnetometer, logged - OFS)


def test_truncated_and_wrong_instance(tmp_path, rng, capsys):
    messages, *_ = _messages(rng)
    path = tmp_path / "flight.bin"
    write_bin(path, messages, truncate_to=300)  # inside the FMT definitions
    assert main(["fit", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and "no MAG messages" in captured.err
    write_bin(path, messages)
    with pytest.raises(FileFormatError, match="compass instance 2"):
        read_log(path, instance=2)
