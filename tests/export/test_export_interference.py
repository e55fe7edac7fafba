"""Exports of a calibration with the motors' field: ArduPilot's and PX4's own corrections
(written here from AP_Compass_Backend::correct_field and calibration::Magnetometer::Correct
with VehicleMagnetometer's power signal) reproduce rumbo's symmetric calibration; targets
without a term for it refuse it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rumbo.errors import InputError
from rumbo.export import EXPORTERS, export
from rumbo.model import Calibration
from rumbo.sim import Magnetometer, Motors, simulate_recording

from support.motor_flight import parameters, symmetric_matrix

ATOL_MGAUSS = 1e-5  # 10 significant digits of ~500 mGauss (see test_export.py)
PER_AMPERE_MGAUSS = np.array([2.0, -1.0, 3.0])


@pytest.fixture(params=["current", "throttle"])
def recording(request):
    """Noise-free raw samples in mGauss, the source of each, and the true calibration (output mGauss)."""
    sensor = Magnetometer(
        hard_iron=(310.0, -145.0, 62.0), scale=(1.08, 0.93, 1.02), nonorthogonality_deg=(1.5, -0.8, 2.0), gain=10.0
    )
    rec = simulate_recording(
        sensor, n=400, attitude="sphere", motors=Motors(field_per_ampere=PER_AMPERE_MGAUSS), seed=6
    )
    source = request.param
    values = rec.current if source == "current" else rec.throttle
    per_unit = PER_AMPERE_MGAUSS if source == "current" else None
    raw = rec.magnetometer
    if source == "throttle":  # a field proportional to the throttle instead: 80 mGauss at full throttle
        per_unit = PER_AMPERE_MGAUSS * 40.0
        raw = raw - rec.current[:, None] * PER_AMPERE_MGAUSS + rec.throttle[:, None] * per_unit
    strength = float(np.linalg.norm(rec.field_ned))
    truth = sensor.true_calibration(strength * 10.0, earth_field=strength, units="mgauss")
    truth = dataclasses.replace(truth, raw_units="mgauss", interference=per_unit, interference_source=source)
    return raw, values, truth


def test_ardupilot_adds_the_motor_offset_after_the_matrix(recording):
    raw, values, truth = recording
    p = parameters(export(truth, "ardupilot"), ",")
    assert p["COMPASS_MOTCT"] == {"current": 2, "throttle": 1}[truth.interference_source]
    ofs = np.array([p[f"COMPASS_OFS_{a}"] for a in "XYZ"])
    d = symmetric_matrix([p[f"COMPASS_DIA_{a}"] for a in "XYZ"], [p[f"COMPASS_ODI_{a}"] for a in "XYZ"])
    mot = np.array([p[f"COMPASS_MOT_{a}"] for a in "XYZ"])
    # correct_field: mag += offsets; mag = mat * mag; motor_offset = mot * (current or throttle); mag += motor_offset
    corrected = p["COMPASS_SCALE"] * (raw + ofs) @ d.T + values[:, None] * mot
    np.testing.assert_allclose(corrected, truth.symmetric().apply(raw, values), rtol=0, atol=ATOL_MGAUSS)
    # Without the motor term ArduPilot's output is off by the motors' field, so the term matters here.
    assert np.abs(corrected - values[:, None] * mot - truth.symmetric().apply(raw, values)).max() > 10.0


def test_px4_adds_the_compensation_to_the_raw_reading(recording):
    raw, values, truth = recording
    p = parameters(export(truth, "px4"), "\t")
    kind = p["CAL_MAG_COMP_TYP"]
    assert kind == {"current": 2, "throttle": 1}[truth.interference_source]
    off = np.array([p[f"CAL_MAG0_{a}OFF"] for a in "XYZ"])
    s = symmetric_matrix([p[f"CAL_MAG0_{a}SCALE"] for a in "XYZ"], [p[f"CAL_MAG0_{a}ODIAG"] for a in "XYZ"])
    comp = np.array([p[f"CAL_MAG0_{a}COMP"] for a in "XYZ"])
    power = values * 0.001 if kind == 2 else values  # VehicleMagnetometer: current_a * 0.001 (kA), or throttle
    corrected = ((raw / 1000.0 + power[:, None] * comp) - off) @ s.T  # Correct(), gauss
    np.testing.assert_allclose(corrected * 1000.0, truth.symmetric().apply(raw, values), rtol=0, atol=ATOL_MGAUSS)


def test_ardupilot_names_the_second_compass_and_shares_motct(recording):
    _, _, truth = recording
    names = parameters(export(truth, "ardupilot", instance=2), ",")
    assert {"COMPASS_MOT2_X", "COMPASS_MOT2_Y", "COMPASS_MOT2_Z", "COMPASS_MOTCT"} <= set(names)
    assert "COMPASS_MOT_X" not in names


def test_a_calibration_without_the_term_leaves_the_motor_parameters_alone(recording):
    _, _, truth = recording
    plain = truth.without_interference()
    assert "MOTCT" not in export(plain, "ardupilot") and "COMP" not in export(plain, "px4")
    assert "set COMPASS_MOT* after this calibration" in export(plain, "ardupilot")


@pytest.mark.parametrize("name", sorted(set(EXPORTERS) - {"json", "ardupilot", "px4"}))
def test_targets_without_a_motor_term_refuse_it(recording, name):
    _, _, truth = recording
    with pytest.raises(InputError, match="has no term for the motors' field .* export it to ardupilot, px4 or json"):
        export(truth, name)
    assert export(truth.without_interference(), name)


def test_json_keeps_the_term(recording):
    _, _, truth = recording
    assert Calibration.from_json(export(truth, "json")).allclose(truth)
