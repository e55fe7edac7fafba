"""rumbo evaluate against a reference in another convention: the warning, the option, and the
constant world and body rotations estimated beside the raw comparison (issue 26)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rumbo.cli import main

from support.reference_writer import recording, write_reference_log


@pytest.fixture(scope="module")
def vicon(tmp_path_factory):
    folder = tmp_path_factory.mktemp("vicon")
    rec = write_reference_log(folder / "vicon.csv", "enu-flu-wxyz-body2world", rec=recording(n=1200))
    rec.truth.save(folder / "cal.json")
    return folder


def evaluate(folder, *extra):
    return ["evaluate", str(folder / "vicon.csv"), "--calibration", str(folder / "cal.json"), "--filter", "none",
            "--accelerometer-units", "g", *extra]  # fmt: skip


def test_the_default_reading_is_warned_of_and_the_alignment_recovers_the_convention(vicon, capsys):
    assert main([*evaluate(vicon), "--json"]) == 0
    captured = capsys.readouterr()
    assert "give --reference-convention enu-flu-wxyz-body2world" in captured.err
    document = json.loads(captured.out)["orientation_errors"]
    raw, aligned = document["errors"]["none"]["calibrated"], document["aligned_errors"]["none"]["calibrated"]
    assert raw["inclination_rms_deg"] > 45.0  # read as FRD → NED the reference is upside down half the time
    assert aligned["inclination_rms_deg"] < 1.0 and aligned["heading_rms_deg"] < 2.0
    alignment = document["alignment"]
    assert abs(alignment["body_angle_deg"] - 180.0) < 1.0  # FLU against FRD: a half turn about x
    assert abs(alignment["world_tilt_deg"] - 180.0) < 1.0  # ENU against NED: z up against z down
    assert alignment["identifiable"] and alignment["residual_rms_deg"] < 2.0


def test_the_stated_convention_needs_no_alignment(vicon, capsys):
    assert main([*evaluate(vicon, "--reference-convention", "enu-flu"), "--json"]) == 0
    captured = capsys.readouterr()
    assert "warning" not in captured.err
    document = json.loads(captured.out)["orientation_errors"]
    raw = document["errors"]["none"]["calibrated"]
    assert raw["inclination_rms_deg"] < 1.0 and raw["heading_rms_deg"] < 2.0
    assert document["alignment"]["body_angle_deg"] < 2.0 and document["alignment"]["world_tilt_deg"] < 2.0


def test_the_text_report_puts_the_aligned_errors_beside_the_raw(vicon, capsys):
    assert main(evaluate(vicon)) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any("aligned: heading" in line for line in lines)
    assert any(line.startswith("aligned: the reference turned") for line in lines)
    row = next(line for line in lines if line.startswith("none    calibrated"))
    numbers = [float(v) for v in row.split()[2:]]
    assert (
        numbers[4] > 45.0 and numbers[-2] < 2.0 and numbers[-1] < 1.0
    )  # raw inclination, aligned heading, inclination


def test_the_dip_against_the_world_magnetic_model_names_the_convention(vicon, capsys):
    # the simulator's field is Montevideo's in 2012, whose dip the WMM gives within a degree
    assert main([*evaluate(vicon, "--location", "-34.9,-56.16", "--date", "2012-07-01"), "--json"]) == 0
    err = capsys.readouterr().err
    dip = [line for line in err.splitlines() if "dip in the reference's world" in line]
    assert len(dip) == 1 and "give --reference-convention enu-flu-wxyz-body2world" in dip[0]
    assert main([*evaluate(vicon, "--location", "-34.9,-56.16", "--date", "2012-07-01", "--reference-convention",
                           "enu-flu"), "--json"]) == 0  # fmt: skip
    assert "warning" not in capsys.readouterr().err


def test_the_alignment_finds_a_mounting_turn_and_a_room(tmp_path):
    from scipy.spatial.transform import Rotation

    from rumbo.assess.reference_alignment import align_reference, aligned_reference

    truth = Rotation.from_quat(np.random.default_rng(2).normal(size=(400, 4)))
    room, mount = Rotation.from_euler("ZYX", [73.0, 2.0, -1.0], degrees=True), Rotation.from_rotvec([0.1, -0.2, 0.05])
    reference = (room.inv() * truth * mount.inv()).as_quat()[:, [3, 0, 1, 2]]
    reference[::50] = np.nan  # tracking lost
    estimate = truth.as_quat()[:, [3, 0, 1, 2]]
    a = align_reference(estimate, reference)
    assert a.n == 392 and a.residual_rms_deg < 1e-6
    back = aligned_reference(reference, a)
    known = np.isfinite(back).all(axis=1)
    assert np.allclose(np.abs(np.einsum("ij,ij->i", back[known], estimate[known])), 1.0)


def test_a_turn_about_one_axis_says_the_split_is_arbitrary():
    from scipy.spatial.transform import Rotation

    from rumbo.assess.reference_alignment import align_reference

    turns = Rotation.from_euler("z", np.linspace(0, 300, 200)[:, None], degrees=True)
    a = align_reference(turns.as_quat()[:, [3, 0, 1, 2]], turns.as_quat()[:, [3, 0, 1, 2]])
    assert not a.identifiable and a.residual_rms_deg < 1e-6
