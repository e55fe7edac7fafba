"""rumbo heading --filter, rumbo evaluate's orientation errors and rumbo report --reference-orientation, end to
end on a simulated recording written in BROAD's layout (z-up IMU frame, ENU reference, m/s²)."""

from __future__ import annotations

import dataclasses
import json
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rumbo.cli import main
from rumbo.sim import Accelerometer, Gyroscope, Magnetometer, simulate_recording

h5py = pytest.importorskip("h5py")
pytest.importorskip("vqf")
pytest.importorskip("imufusion")

RATE_HZ = 100.0
TO_FLU = np.array([1.0, -1.0, -1.0])  # FRD → FLU: a 180° turn about x
ENU_FROM_NED = Rotation.from_matrix([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


@pytest.fixture(scope="module")
def trial(tmp_path_factory):
    """A minute of hand tumbling with 8 µT of hard iron, as a BROAD file, with its true calibration."""
    run = simulate_recording(
        Magnetometer(hard_iron=(8.0, -5.0, 3.0), noise=0.1),
        n=6000,
        attitude="tumble",
        rate_hz=RATE_HZ,
        accelerometer=Accelerometer(noise=0.003),
        gyroscope=Gyroscope(bias=np.radians([0.2, -0.1, 0.3]), noise=0.001),
        seed=11,
    )
    folder = tmp_path_factory.mktemp("fused")
    path = folder / "trial.hdf5"
    rates = np.vstack([run.gyroscope[:1], run.gyroscope[:-1]])  # the rate over the step ending at each sample
    flu = Rotation.from_matrix(np.diag(TO_FLU))
    reference = (ENU_FROM_NED * run.attitude * flu).as_quat()[:, [3, 0, 1, 2]]  # FLU body → ENU
    reference[100:150] = np.nan  # tracking lost
    with h5py.File(path, "w") as handle:
        handle["imu_acc"] = run.accelerometer * TO_FLU * 9.80665
        handle["imu_gyr"] = rates * TO_FLU
        handle["imu_mag"] = run.magnetometer * TO_FLU
        handle["opt_quat"] = reference
        handle.attrs["sampling_rate"] = RATE_HZ
    calibration = folder / "cal.json"
    dataclasses.replace(run.truth, raw_units="uT").save(calibration)
    declination = float(np.degrees(np.arctan2(run.field_ned[1], run.field_ned[0])))
    return path, calibration, run, declination


def table(path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


def heading_error(measured, truth_yaw):
    return (measured - truth_yaw + 180.0) % 360.0 - 180.0


def test_heading_fuses_the_gyroscope_by_default(trial, tmp_path):
    path, calibration, run, declination = trial
    out = tmp_path / "fused.csv"
    argv = ["heading", str(path), "--calibration", str(calibration), "--declination", str(declination)]
    assert main([*argv, "-o", str(out)]) == 0
    columns = table(out)
    assert len(columns["t"]) == len(run.magnetometer)
    assert {"rest_detected", "magnetic_disturbance", "gyroscope_bias_z_dps", "true_heading_deg"} <= set(columns)
    yaw = run.attitude.as_euler("ZYX", degrees=True)[:, 0]
    defined = np.isfinite(columns["true_heading_deg"])
    # noise 0.1 µT on a 17.7 µT horizontal field, 9 s time constant: hundredths of a degree; its bias estimate
    # (at most 0.1 °/s here) times 9 s bounds the rest
    assert np.sqrt(np.mean(heading_error(columns["true_heading_deg"][defined], yaw[defined]) ** 2)) < 1.0
    none = tmp_path / "none.csv"
    assert main([*argv, "--filter", "none", "-o", str(none)]) == 0
    assert not {"rest_detected", "magnetic_disturbance"} & set(table(none))


def test_fusion_and_causal_vqf_run_and_a_wrong_combination_is_one_line(trial, tmp_path, capsys):
    path, calibration, run, _ = trial
    for extra in (["--filter", "fusion"], ["--filter", "vqf", "--causal"]):
        out = tmp_path / f"{'-'.join(extra).strip('-')}.csv"
        assert main(["heading", str(path), "--calibration", str(calibration), *extra, "-o", str(out)]) == 0
        assert np.isfinite(table(out)["quaternion_w"]).all()
    capsys.readouterr()
    assert main(["heading", str(path), "--calibration", str(calibration), "--filter", "fusion", "--causal"]) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("rumbo: error:")]
    assert len(errors) == 1 and "--causal applies to --filter vqf" in errors[0]


def test_a_missing_filter_is_named_in_one_line(trial, monkeypatch, capsys):
    path, calibration, _, _ = trial
    monkeypatch.setitem(sys.modules, "vqf", None)
    assert main(["heading", str(path), "--calibration", str(calibration), "-o", "-"]) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("rumbo: error:")]
    assert len(errors) == 1 and "pip install 'rumbo[fusion]'" in errors[0] and "vqf" in errors[0]


def test_evaluate_gives_broads_errors_for_the_filter_and_none_raw_and_calibrated(trial, capsys):
    path, calibration, run, _ = trial
    assert main(["evaluate", str(path), "--calibration", str(calibration), "--json"]) == 0
    errors = json.loads(capsys.readouterr().out)["orientation_errors"]
    assert errors["filter"] == "vqf" and set(errors["errors"]) == {"vqf", "none"}
    fused, per_sample = errors["errors"]["vqf"], errors["errors"]["none"]
    assert fused["calibrated"]["n"] == len(run.magnetometer) - 50  # the samples without a reference are left out
    assert fused["calibrated"]["heading_rms_deg"] < 1.0 and fused["calibrated"]["inclination_rms_deg"] < 1.0
    # 8 µT of hard iron on a 17.7 µT horizontal field: the raw per-sample heading is tens of degrees off; fused,
    # the error turns with the tumbling board and mostly averages out (and VQF sets aside the field whose size
    # and dip it judges disturbed), but the calibration still helps
    assert per_sample["raw"]["heading_rms_deg"] > 10
    assert fused["raw"]["heading_rms_deg"] > 1.5 * fused["calibrated"]["heading_rms_deg"]
    # the simulated motion has no linear acceleration: at rest or not, the per-sample heading is right too
    assert per_sample["calibrated"]["heading_rms_deg"] < 1.0
    assert main(["evaluate", str(path), "--calibration", str(calibration), "--filter", "fusion"]) == 0
    text = capsys.readouterr().out
    assert "BROAD's errors" in text and text.count("fusion  ") == 2 and text.count("none    ") == 2


def test_report_plots_the_heading_error_in_motion(trial, tmp_path):
    pytest.importorskip("matplotlib")
    path, calibration, _, _ = trial
    out = tmp_path / "report.html"
    argv = ["report", str(path), "--calibration", str(calibration), "--reference-orientation", "-q", "-o", str(out)]
    assert main(argv) == 0
    page = out.read_text()
    assert 'id="figure-heading-error-over-time"' in page and "Heading in motion" in page
