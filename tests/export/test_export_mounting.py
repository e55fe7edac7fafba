"""A calibration from motion carries the magnetometer's mounting: ArduPilot's and PX4's
files set the orientation (COMPASS_ORIENT / CAL_MAGn_ROT), and their firmware's own
correction, read back from the written parameters, gives the calibration's field."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.export import format_ardupilot, format_px4
from rumbo.model import Calibration
from rumbo.mounting import orientation_matrix

SHAPE = np.array([[1.05, 0.02, -0.01], [0.02, 0.97, 0.03], [-0.01, 0.03, 1.0]])
OFFSET = np.array([120.0, -40.0, 15.0])


def _motion(number: int, fine_deg: float) -> Calibration:
    fine = Rotation.from_euler("xyz", [fine_deg, -0.5 * fine_deg, 0.3 * fine_deg], degrees=True).as_matrix()
    matrix = orientation_matrix(number) @ fine @ SHAPE
    return Calibration(
        OFFSET, matrix, field_strength=500.0, units="mgauss", raw_units="mgauss", method="motion/kinematic-ml"
    )


def _ardupilot(text: str) -> dict[str, float]:
    rows = [line.split(",") for line in text.splitlines() if line and not line.startswith("#")]
    return {name: float(value) for name, value in rows}


def _ardupilot_field(params: dict[str, float], raw: np.ndarray) -> np.ndarray:
    if params["COMPASS_ORIENT"] == 101:
        turn = Rotation.from_euler(
            "ZYX", [params["CUST_ROT1_YAW"], params["CUST_ROT1_PITCH"], params["CUST_ROT1_ROLL"]], degrees=True
        ).as_matrix()
    else:
        turn = orientation_matrix(int(params["COMPASS_ORIENT"]))
    d = np.diag([params[f"COMPASS_DIA_{a}"] for a in "XYZ"])
    d[0, 1] = d[1, 0] = params["COMPASS_ODI_X"]
    d[0, 2] = d[2, 0] = params["COMPASS_ODI_Y"]
    d[1, 2] = d[2, 1] = params["COMPASS_ODI_Z"]
    offsets = np.array([params[f"COMPASS_OFS_{a}"] for a in "XYZ"])
    return (raw @ turn.T + offsets) @ d.T  # rotate into the board frame, then correct (AP_Compass_Backend)


@pytest.mark.parametrize("number,fine_deg,custom", [(10, 0.0, False), (25, 0.2, False), (37, 2.0, True)])
def test_ardupilot_applies_the_mounting(number, fine_deg, custom):
    calibration = _motion(number, fine_deg)
    params = _ardupilot(format_ardupilot(calibration))
    assert params["COMPASS_ORIENT"] == (101 if custom else number)
    raw = np.random.default_rng(0).normal(size=(50, 3)) * 300.0
    expected = calibration.apply(raw)
    error = np.degrees(
        np.arccos(np.clip(np.sum(_unit(_ardupilot_field(params, raw)) * _unit(expected), axis=1), -1, 1))
    )
    assert error.max() < (1e-3 if custom else 1e-5 if fine_deg == 0 else 1.5 * fine_deg)  # angles to 0.001°


def test_px4_sets_the_rotation_and_corrects_in_the_sensor_frame():
    calibration = _motion(10, 0.0)
    text = format_px4(calibration)
    rows = {line.split("\t")[2]: float(line.split("\t")[3]) for line in text.splitlines() if not line.startswith("#")}
    assert rows["CAL_MAG0_ROT"] == 10
    s = np.diag([rows[f"CAL_MAG0_{a}SCALE"] for a in "XYZ"])
    s[0, 1] = s[1, 0] = rows["CAL_MAG0_XODIAG"]
    s[0, 2] = s[2, 0] = rows["CAL_MAG0_YODIAG"]
    s[1, 2] = s[2, 1] = rows["CAL_MAG0_ZODIAG"]
    offsets = np.array([rows[f"CAL_MAG0_{a}OFF"] for a in "XYZ"])
    raw = np.random.default_rng(1).normal(size=(50, 3)) * 0.3
    field = (raw / 1000.0 * 1000.0 - offsets * 1000.0) @ s.T @ orientation_matrix(10).T  # gauss → mgauss
    np.testing.assert_allclose(_unit(field), _unit(calibration.apply(raw)), atol=1e-6)


def test_other_calibrations_get_no_orientation():
    plain = Calibration(OFFSET, SHAPE, units="mgauss", raw_units="mgauss", method="ellipsoid/als/symmetric")
    assert "COMPASS_ORIENT" not in format_ardupilot(plain)
    assert "CAL_MAG0_ROT\t" not in format_px4(plain)


def _unit(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)
