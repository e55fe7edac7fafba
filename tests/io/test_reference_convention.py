"""Reference attitudes in any common convention, declared or found (issue 26)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.conventions import ReferenceConvention, flu_enu_to_frd_ned, reference_to_frd_ned
from rumbo.errors import DataWarning, InputError
from rumbo.io import read_log
from rumbo.io.reference import candidate_conventions, convention_scores

from support.reference_writer import encode, recording, write_reference_log


def angle_deg(a_wxyz, b_wxyz):
    a = Rotation.from_quat(np.asarray(a_wxyz)[:, [1, 2, 3, 0]])
    b = Rotation.from_quat(np.asarray(b_wxyz)[:, [1, 2, 3, 0]])
    return np.degrees((a.inv() * b).magnitude())


def read(path, **options):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        log = read_log(path, accelerometer_units="g", **options)
    return log, [str(w.message) for w in caught if issubclass(w.category, DataWarning)]


@pytest.mark.parametrize(
    ("text", "label"),
    [
        ("enu-flu-wxyz-body2world", "enu-flu-wxyz-body2world"),
        ("ENU-FLU", "enu-flu-wxyz-body2world"),
        ("nwu-frd-xyzw-world2body", "nwu-frd-xyzw-world2body"),
        ("ned", "ned-frd-wxyz-body2world"),
        ("ned-body-xyzw", "ned-frd-xyzw-body2world"),
    ],
)
def test_the_text_form_reads_back(text, label):
    assert ReferenceConvention.parse(text).label() == label


@pytest.mark.parametrize(
    "text", ["", "up-flu", "enu-xyz", "enu-flu-wxyzz", "enu-flu-wxyz-forward", "enu-flr", "a-b-c-d-e"]
)
def test_a_bad_convention_is_one_clear_line(text):
    with pytest.raises(InputError, match="WORLD-BODY-ORDER-DIRECTION"):
        ReferenceConvention.parse(text)


@pytest.mark.parametrize("convention", candidate_conventions("rfu"), ids=lambda c: c.label())
def test_every_candidate_converts_back_to_the_truth(convention):
    truth = Rotation.random(50, random_state=3)
    converted = reference_to_frd_ned(encode(truth, convention), convention)
    assert angle_deg(converted, truth.as_quat()[:, [3, 0, 1, 2]]).max() < 1e-9


def test_the_flu_enu_helper_is_one_of_them():
    q = Rotation.random(5, random_state=1).as_quat()[:, [3, 0, 1, 2]]
    assert np.allclose(flu_enu_to_frd_ned(q), reference_to_frd_ned(q, ReferenceConvention.parse("enu-flu")))


def test_a_vicon_reference_read_as_the_default_is_warned_of_with_the_option_to_give(tmp_path):
    rec = write_reference_log(tmp_path / "vicon.csv", "enu-flu-wxyz-body2world")
    log, warned = read(tmp_path / "vicon.csv")
    assert len(warned) == 1 and "give --reference-convention enu-flu-wxyz-body2world" in warned[0]
    assert "read as ned-frd-wxyz-body2world" in warned[0]
    log, warned = read(tmp_path / "vicon.csv", reference_convention="enu-flu")
    assert not warned
    truth = rec.attitude.as_quat()[:, [3, 0, 1, 2]]
    assert angle_deg(log.reference_attitude, truth).max() < 1e-6
    assert any("read as enu-flu-wxyz-body2world" in note for note in log.notes)


@pytest.mark.parametrize("written", ["ned-frd-xyzw-body2world", "enu-flu-xyzw-world2body", "ned-flu-wxyz-body2world"])
def test_auto_finds_the_convention_and_so_recovers_the_truth(tmp_path, written):
    rec = write_reference_log(tmp_path / "log.csv", written)
    log, warned = read(tmp_path / "log.csv", reference_convention="auto")
    assert not warned
    truth = rec.attitude.as_quat()[:, [3, 0, 1, 2]]
    assert angle_deg(log.reference_attitude, truth).max() < 1e-6  # ENU/NWU twins differ by 90°: an NED world is exact
    assert any("fits the accelerometer and gyroscope best" in note for note in log.notes)


def test_the_body_frame_turns_the_references_body_too(tmp_path):
    rec = write_reference_log(tmp_path / "flu.csv", "ned-flu-wxyz-body2world", body_frame="flu")
    log, warned = read(tmp_path / "flu.csv", body_frame="flu")
    assert not warned
    truth = rec.attitude.as_quat()[:, [3, 0, 1, 2]]
    assert angle_deg(log.reference_attitude, truth).max() < 1e-6
    # the same file with the body stated apart from --body-frame: the reference body is FLU whatever the vectors are
    log, warned = read(tmp_path / "flu.csv", body_frame="flu", reference_convention="ned-flu")
    assert not warned and angle_deg(log.reference_attitude, truth).max() < 1e-6


def test_a_right_reference_gives_no_warning_and_is_untouched(tmp_path):
    write_reference_log(tmp_path / "ned.csv", "ned-frd-wxyz-body2world")
    log, warned = read(tmp_path / "ned.csv")
    assert not warned and not any("reference attitude read as" in note for note in log.notes)


def test_the_dip_check_tells_a_world_turned_over(tmp_path):
    rec = recording(n=600)
    raw = encode(rec.attitude, ReferenceConvention.parse("ned-frd"))
    log = read_log(write_and_path(tmp_path, rec), accelerometer_units="g")
    field = rec.truth.apply(rec.magnetometer)
    dip = float(np.degrees(np.arctan2(rec.field_ned[2], np.hypot(*rec.field_ned[:2]))))
    right, wrong = convention_scores(
        log, [ReferenceConvention.parse("ned-frd"), ReferenceConvention.parse("enu-frd")], raw=raw, field=field,
        expected_dip_deg=dip,
    )  # fmt: skip
    assert abs(right.dip_error_deg) < 1.0 and abs(wrong.dip_error_deg) > 2 * 10.0


def write_and_path(tmp_path, rec):
    from rumbo.io import write_delimited
    from rumbo.sim import recording_columns

    write_delimited(tmp_path / "plain.csv", recording_columns(rec))
    return tmp_path / "plain.csv"


def test_the_option_is_refused_for_a_log_that_states_its_own(tmp_path, capsys):
    path = tmp_path / "log.h5"
    path.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    assert main(["fit", str(path), "--reference-convention", "enu-flu"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--reference-convention applies to text logs" in err[0]


def test_a_bad_convention_on_the_command_line_exits_2(tmp_path, capsys):
    write_reference_log(tmp_path / "ned.csv", "ned")
    assert main(["fit", str(tmp_path / "ned.csv"), "--reference-convention", "sideways"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "WORLD-BODY-ORDER-DIRECTION" in err[0] and "Traceback" not in err[0]
