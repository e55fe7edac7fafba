"""rumbo.assess.comparison and ``rumbo compare``: closed-form cases and the bundled recording."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.assess.comparison import compare, relative_rotation
from rumbo.cli import main
from rumbo.data import demo_path
from rumbo.errors import InputError
from rumbo.model import Calibration
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording


def recording(attitude="sphere"):
    sensor = Magnetometer(hard_iron=(10.0, -4.0, 2.0), scale=(1.0, 1.1, 0.9), gain=9.0)
    n = None if isinstance(attitude, Rotation) else 600
    return simulate_recording(sensor, n=n, attitude=attitude, seed=3, accelerometer=Accelerometer())


def turned(calibration: Calibration, rotvec_deg) -> Calibration:
    turn = Rotation.from_rotvec(np.radians(rotvec_deg)).as_matrix()
    return Calibration(calibration.hard_iron_offset, turn @ calibration.soft_iron_matrix, calibration.field_strength)


def test_identical_calibrations_agree_exactly():
    rec = recording()
    result = compare(rec.truth, rec.truth, rec.magnetometer, rec.accelerometer)
    assert result.angle_deg == 0.0 and np.all(result.axis == 0)
    assert result.heading.max_abs_deg < 1e-9
    a, b = result.spheres
    assert a.radius == pytest.approx(1.0, abs=1e-9) and np.allclose(a.centre, 0.0, atol=1e-9)
    assert b.to_dict() == a.to_dict()


def test_a_turn_about_body_z_shifts_level_heading_by_the_turn():
    # Level, turning the calibrated field by +4 deg about body z (down) turns magnetic north
    # clockwise, so the heading with A is 4 deg less than with B; upside down, body z points
    # up and the heading is 4 deg more (closed form). Half the poses each way.
    yaw = np.linspace(0.0, 360.0, 40, endpoint=False)
    attitude = Rotation.from_euler("ZYX", [(y, 0.0, roll) for roll in (0.0, 180.0) for y in yaw], degrees=True)
    rec = recording(attitude=attitude)
    a = turned(rec.truth, [0.0, 0.0, 4.0])
    result = compare(a, rec.truth, rec.magnetometer, rec.accelerometer)
    assert result.angle_deg == pytest.approx(4.0, abs=1e-9)
    assert np.allclose(result.axis, [0, 0, 1], atol=1e-9)
    assert result.heading.rms_deg == pytest.approx(4.0, abs=1e-6)
    assert result.heading.max_abs_deg == pytest.approx(4.0, abs=1e-6)
    assert result.heading.mean_deg == pytest.approx(0.0, abs=1e-6)
    assert result.heading_basis == "accelerometer"


def test_scale_and_units_do_not_count_as_rotation():
    rec = recording()
    scaled = Calibration(rec.truth.hard_iron_offset, 23.0 * rec.truth.soft_iron_matrix, field_strength=23.0, units="uT")
    result = compare(scaled, rec.truth, rec.magnetometer)
    assert result.angle_deg == pytest.approx(0.0, abs=1e-6)
    assert result.spheres[0].radius == pytest.approx(1.0, abs=1e-9)
    assert result.heading_basis == "level"


def test_a_mirrored_calibration_is_refused():
    rec = recording()
    mirrored = Calibration(rec.truth.hard_iron_offset, np.diag([1.0, 1.0, -1.0]) @ rec.truth.soft_iron_matrix)
    with pytest.raises(InputError, match="reflection"):
        relative_rotation(mirrored, rec.truth)
    with pytest.raises(InputError, match="accelerometer has 5"):
        compare(rec.truth, rec.truth, rec.magnetometer, rec.accelerometer[:5])


def test_cli_compare_the_seed_way(tmp_path, capsys):
    sweep, table = str(demo_path("sweep")), str(demo_path("table"))
    symmetric, cholesky = tmp_path / "symmetric.json", tmp_path / "cholesky.json"
    assert main(["fit", sweep, "-o", str(symmetric), "--json"]) == 0
    assert main(["fit", sweep, "--matrix", "cholesky", "-o", str(cholesky), "--json"]) == 0
    capsys.readouterr()
    assert main(["compare", str(symmetric), str(cholesky), table]) == 0
    text = capsys.readouterr().out
    assert "sphere radius" in text and "rotation B to A" in text and "heading A - B" in text
    assert main(["compare", str(symmetric), str(cholesky), table, "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    expected = Calibration.load(cholesky).rotation_deg  # the Cholesky form's own turn of the frame
    assert document["rotation_angle_deg"] == pytest.approx(expected, abs=1e-6)
    assert len(document["sphere_fit"]) == 2


def test_cli_compare_errors(tmp_path, capsys):
    assert main(["compare", str(tmp_path / "missing.json"), str(tmp_path / "b.json"), str(demo_path("table"))]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rumbo: error:") and "does not exist" in err and err.count("\n") == 1
