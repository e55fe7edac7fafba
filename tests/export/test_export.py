"""Exporters: each target's own correction formula, re-implemented here, must reproduce
``Calibration.apply`` (or its symmetric part, for targets that hold only a symmetric matrix)."""

from __future__ import annotations

import dataclasses
import json
import re
import struct

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.errors import InputError
from rumbo.export import EXPORTERS, export
from rumbo.model import Calibration
from rumbo.sim import Magnetometer, simulate_recording

from support.parameter_files import parameters

GAIN = 10.0  # raw counts per µT, so raw samples are in milligauss (1 µT = 10 mGauss)
# Text exports keep 10 significant digits: a relative error of 5e-10 per number, so
# outputs of ~250 mGauss agree to 1e-6 mGauss; 1e-5 leaves room for sums of terms.
ATOL_MGAUSS = 1e-5


def _sensor(**changes):
    settings = dict(
        hard_iron=(310.0, -145.0, 62.0),
        scale=(1.08, 0.93, 1.02),
        nonorthogonality_deg=(1.5, -0.8, 2.0),
        misalignment_deg=(2.0, -3.0, 6.0),
        gain=GAIN,
    )
    settings.update(changes)
    return Magnetometer(**settings)


@pytest.fixture
def recording():
    """Noise-free simulated raw samples in mGauss and the true calibration, output in mGauss."""
    sensor = _sensor()
    rec = simulate_recording(sensor, n=300, attitude="sphere", seed=5)
    strength = float(np.linalg.norm(rec.field_ned))
    truth = sensor.true_calibration(strength * 10.0, earth_field=strength, units="mgauss")
    return rec.magnetometer, dataclasses.replace(truth, raw_units="mgauss")


def test_ardupilot_formula(recording):
    raw, truth = recording
    p = parameters(export(truth, "ardupilot"), ",")
    ofs = np.array([p["COMPASS_OFS_X"], p["COMPASS_OFS_Y"], p["COMPASS_OFS_Z"]])
    d = np.array(
        [
            [p["COMPASS_DIA_X"], p["COMPASS_ODI_X"], p["COMPASS_ODI_Y"]],
            [p["COMPASS_ODI_X"], p["COMPASS_DIA_Y"], p["COMPASS_ODI_Z"]],
            [p["COMPASS_ODI_Y"], p["COMPASS_ODI_Z"], p["COMPASS_DIA_Z"]],
        ]
    )
    corrected = p["COMPASS_SCALE"] * (raw + ofs) @ d.T  # ArduPilot: C = s·D·(m + OFS), mGauss
    np.testing.assert_allclose(corrected, truth.symmetric().apply(raw), rtol=0, atol=ATOL_MGAUSS)


def test_ardupilot_second_compass_names(recording):
    _, truth = recording
    names = parameters(export(truth, "ardupilot", instance=2), ",")
    assert {"COMPASS_OFS2_X", "COMPASS_DIA2_Z", "COMPASS_ODI2_Y", "COMPASS_SCALE2"} <= set(names)


def test_px4_formula(recording):
    raw, truth = recording
    p = parameters(export(truth, "px4"), "\t")
    off = np.array([p["CAL_MAG0_XOFF"], p["CAL_MAG0_YOFF"], p["CAL_MAG0_ZOFF"]])
    s = np.array(
        [
            [p["CAL_MAG0_XSCALE"], p["CAL_MAG0_XODIAG"], p["CAL_MAG0_YODIAG"]],
            [p["CAL_MAG0_XODIAG"], p["CAL_MAG0_YSCALE"], p["CAL_MAG0_ZODIAG"]],
            [p["CAL_MAG0_YODIAG"], p["CAL_MAG0_ZODIAG"], p["CAL_MAG0_ZSCALE"]],
        ]
    )
    raw_gauss = raw / 1000.0  # 1 gauss = 1000 mGauss
    corrected = (raw_gauss - off) @ s.T  # PX4: C = S·(m − OFF), gauss
    np.testing.assert_allclose(corrected * 1000.0, truth.symmetric().apply(raw), rtol=0, atol=ATOL_MGAUSS)


def _matlab_value(text, name):
    body = re.search(rf"^{name} = \[?([^\]\n;]*(?:;[^\]\n]*)*)\]?;$", text, re.MULTILINE).group(1)
    return np.array([[float(v) for v in row.split()] for row in body.split(";")])


def test_matlab_formula_keeps_the_full_matrix(recording):
    raw, truth = recording
    text = export(truth, "matlab")
    a, b = _matlab_value(text, "A"), _matlab_value(text, "b")
    corrected = (raw - b) @ a  # MATLAB magcal: C = (D − b)·A, samples as rows
    np.testing.assert_allclose(corrected, truth.apply(raw), rtol=0, atol=ATOL_MGAUSS)
    assert float(_matlab_value(text, "expmfs")[0, 0]) == pytest.approx(truth.field_strength, rel=1e-9)


def test_uquad_formula_keeps_the_full_matrix(recording):
    raw, truth = recording
    numbers = np.array(export(truth, "uquad").split(), dtype=float)  # uquad_mat_load skips all whitespace
    tk_inv, b = numbers[:9].reshape(3, 3), numbers[9:12]
    corrected = (raw - b) @ tk_inv.T  # uQuad: conv = TK_inv·(raw − b)
    # 15 significant digits: agreement to ~1e-12 of 250 mGauss.
    np.testing.assert_allclose(corrected, truth.apply(raw), rtol=0, atol=1e-9)


def _crc16_modbus(data):
    """CRC-16/MODBUS written from its definition: reflected poly 0x8005, init 0xFFFF."""
    crc = 0xFFFF
    for byte in data:
        for bit in range(8):
            mix = (crc ^ (byte >> bit)) & 1
            crc >>= 1
            if mix:
                crc ^= 0xA001
    return crc


def test_nxp_formula_and_motioncal_packet(recording):
    raw, truth = recording
    text = export(truth, "nxp")
    values = dict(line.split(" = ") for line in text.splitlines() if " = " in line and not line.startswith("#"))
    v = np.array(values["V"].split(), dtype=float)
    inv_w = np.array([values[f"invW[{i}]"].split() for i in range(3)], dtype=float)
    b = float(values["B"])
    assert np.linalg.det(inv_w) == pytest.approx(1.0, abs=1e-8)
    corrected = (raw / GAIN - v) @ inv_w.T  # NXP: Bc = invW·(Br − V), µT (raw mGauss / 10)
    # NXP's output has magnitude B where rumbo's has field_strength: equal once normalised.
    np.testing.assert_allclose(corrected / b, truth.symmetric().apply(raw) / truth.field_strength, rtol=0, atol=1e-8)
    packet = bytes.fromhex(text.rsplit(": ", 1)[1].strip())
    assert len(packet) == 68 and packet[:2] == bytes([117, 84])
    assert struct.unpack("<H", packet[66:])[0] == _crc16_modbus(packet[:66])
    floats = np.array(struct.unpack("<16f", packet[2:66]))
    packed_w = [inv_w[0, 0], inv_w[1, 1], inv_w[2, 2], inv_w[0, 1], inv_w[0, 2], inv_w[1, 2]]
    # float32 keeps 24 bits: relative 6e-8.
    np.testing.assert_allclose(floats, [0.0] * 6 + [*v, b, *packed_w], rtol=1e-7, atol=1e-7)


def test_json_round_trips(recording):
    _, truth = recording
    assert Calibration.from_json(export(truth, "json")).allclose(truth)


def test_symmetric_only_targets_report_the_discarded_rotation(recording):
    """A sensor whose only error is a turn about z: K is that rotation, P the identity."""
    sensor = _sensor(scale=(1, 1, 1), nonorthogonality_deg=(0, 0, 0), misalignment_deg=(0.0, 0.0, 4.0))
    level = Rotation.from_euler("z", np.linspace(0.0, 350.0, 36)[:, None], degrees=True)
    rec = simulate_recording(sensor, attitude=level, seed=2)
    truth = dataclasses.replace(
        sensor.true_calibration(250.0, earth_field=float(np.linalg.norm(rec.field_ned)), units="mgauss"),
        raw_units="mgauss",
    )
    text = export(truth, "ardupilot")
    assert "rotation of 4.00 deg was discarded; it shifts heading by +4.00 deg when level" in text
    # Check the claim on level samples: heading = atan2(−m_y, m_x) for a level FRD body.
    full, symmetric = truth.apply(rec.magnetometer), truth.symmetric().apply(rec.magnetometer)
    heading = lambda m: np.degrees(np.arctan2(-m[:, 1], m[:, 0]))  # noqa: E731
    shift = (heading(symmetric) - heading(full) + 180.0) % 360.0 - 180.0
    np.testing.assert_allclose(shift, 4.0, atol=1e-9)


def test_normalised_calibration_is_exported_at_the_raw_radius(recording):
    raw, truth = recording
    normalised = dataclasses.replace(
        truth.symmetric(),
        soft_iron_matrix=truth.symmetric().soft_iron_matrix / truth.field_strength,
        field_strength=1.0,
        units="normalised",
    )
    p = parameters(export(normalised, "ardupilot"), ",")
    ofs = np.array([p[f"COMPASS_OFS_{a}"] for a in "XYZ"])
    d = np.diag([p[f"COMPASS_DIA_{a}"] for a in "XYZ"])
    d[0, 1] = d[1, 0] = p["COMPASS_ODI_X"]
    d[0, 2] = d[2, 0] = p["COMPASS_ODI_Y"]
    d[1, 2] = d[2, 1] = p["COMPASS_ODI_Z"]
    radius = np.linalg.norm((raw + ofs) @ d.T, axis=1)
    # The raw ellipsoid's semi-axes are the singular values of P⁻¹ (field_strength 1):
    # the exported field has their geometric mean as radius.
    semi_axes = np.linalg.svd(np.linalg.inv(normalised.soft_iron_matrix), compute_uv=False)
    np.testing.assert_allclose(radius, np.cbrt(np.prod(semi_axes)), rtol=1e-8)


def test_counts_and_mirrors_are_refused():
    counts = Calibration([1.0, 2.0, 3.0], np.eye(3))
    with pytest.raises(InputError, match="counts of unknown size.*--units counts:SIZE"):
        export(counts, "px4")
    assert export(counts, "matlab")  # formats without a unit accept counts
    mirror = Calibration([0.0, 0.0, 0.0], np.diag([1.0, -1.0, 1.0]), raw_units="uT", units="uT")
    with pytest.raises(InputError, match="mirrors the sensor frame"):
        export(mirror, "nxp")


def test_cli_export(tmp_path, recording, capsys):
    _, truth = recording
    path = tmp_path / "cal.json"
    truth.save(path)
    out = tmp_path / "compass.parm"
    assert main(["export", str(path), "--format", "ardupilot", "-o", str(out)]) == 0
    assert "COMPASS_OFS_X" in out.read_text()
    err = capsys.readouterr().err
    assert err.startswith("rumbo: note: ArduPilot holds only a symmetric matrix")
    before = path.read_text()
    assert main(["export", str(path), "--format", "matlab", "-o", str(path)]) == 2
    assert path.read_text() == before and capsys.readouterr().err.count("\n") == 1
    assert main(["export", str(path), "--format", "matlab", "--instance", "2"]) == 2
    counts = tmp_path / "counts.json"
    Calibration([1.0, 2.0, 3.0], np.eye(3)).save(counts)
    assert main(["export", str(counts), "--format", "px4", "-o", str(tmp_path / "x.params")]) == 2
    assert not (tmp_path / "x.params").exists()
    assert set(EXPORTERS) >= {"json", "c-header", "ardupilot", "px4", "matlab", "nxp", "uquad"}
    assert json.loads(export(truth, "json"))["raw_units"] == "mgauss"
