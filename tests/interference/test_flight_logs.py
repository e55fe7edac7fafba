"""Issue 19's "done when": ``rumbo fit LOG --compensate current`` on an ArduPilot DataFlash
log (MAG, BAT, a current of 0–40 A while the vehicle turns) and on a PX4 ULog recovers the
motors' field, and each autopilot's own correction with the exported parameters — written
here from its source — reproduces rumbo's calibrated field on the log's samples, with a
radial spread at the noise's (the true calibration's on the same samples) where the fit
without compensation leaves several times more."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.io import read_log
from rumbo.model import Calibration

from support.motor_flight import (
    CORRECTIONS,
    FIELD_PER_AMPERE_GAUSS,
    PER_GAUSS,
    parameters,
    radial_spread,
    true_calibration,
)

pytest.importorskip("pymavlink")
pytest.importorskip("pyulog")
from support.dataflash_writer import flight_messages, write_bin  # noqa: E402


@pytest.mark.parametrize("target", ["ardupilot", "px4"])
def test_the_autopilot_correction_with_the_exported_motor_terms_leaves_only_the_noise(
    tmp_path, acro_flight, acro_logs, target
):
    path, flight = acro_logs[target], acro_flight
    calibration_path, exported = tmp_path / "cal.json", tmp_path / "cal.params"
    assert main(["fit", str(path), "--compensate", "current", "-o", str(calibration_path)]) == 0
    document = json.loads(calibration_path.read_text())
    log = read_log(path)
    assert log.current.min() < 0.5 and log.current.max() > 39.0  # the 0-40 A
    per_gauss = PER_GAUSS[target]
    # The motors' field within 4 of its standard errors (the Monte Carlo test in
    # tests/fit/test_interference.py shows those errors are the estimate's real spread).
    fitted = np.array(document["interference"])
    std = np.array(document["quality"]["interference"]["per_unit_std"])
    np.testing.assert_array_less(np.abs(fitted - np.array(FIELD_PER_AMPERE_GAUSS) * per_gauss), 4 * std)
    assert document["interference_source"] == "current" and document["schema_version"] == 2

    assert main(["export", str(calibration_path), "--format", target, "-o", str(exported)]) == 0
    text = exported.read_text()
    p = parameters(text, "," if target == "ardupilot" else "\t")
    assert (p["COMPASS_MOTCT"] if target == "ardupilot" else p["CAL_MAG_COMP_TYP"]) == 2
    corrected = CORRECTIONS[target](text, log.magnetometer, log.current)
    calibration = Calibration.load(calibration_path).symmetric()
    # The targets hold the field in their unit at the raw ellipsoid's mean radius (see
    # rumbo.export._common.in_field_unit): rumbo's normalised output times cbrt(det K)⁻¹.
    expected = calibration.apply(log.magnetometer, log.current) / np.cbrt(np.linalg.det(calibration.soft_iron_matrix))
    np.testing.assert_allclose(corrected, expected, rtol=0, atol=1e-6 * np.abs(expected).max())

    noise_only = radial_spread(
        true_calibration(flight[1], per_gauss, log.magnetometer_units).apply(log.magnetometer, log.current)
    )
    assert 0.9 * noise_only < radial_spread(corrected) < 1.05 * noise_only

    plain_path, plain_exported = tmp_path / "plain.json", tmp_path / "plain.params"
    assert main(["fit", str(path), "-o", str(plain_path)]) == 0
    assert main(["export", str(plain_path), "--format", target, "-o", str(plain_exported)]) == 0
    assert "MOTCT" not in plain_exported.read_text() and "COMP_TYP" not in plain_exported.read_text()
    uncompensated = CORRECTIONS[target](plain_exported.read_text(), log.magnetometer, log.current)
    assert radial_spread(uncompensated) > 4 * noise_only


def test_the_fit_reports_the_interference_as_compassmot_does(acro_logs, capsys):
    assert main(["fit", str(acro_logs["ardupilot"]), "--compensate", "current"]) == 0
    out = capsys.readouterr().out
    # |K d| · 40 A / F: the true field is 39 % of the Earth's at 40 A, marginal by compassmot's grades.
    line = next(line for line in out.splitlines() if line.startswith("interference "))
    percent = float(line.split()[1].rstrip("%"))
    truth = np.linalg.norm(np.array(FIELD_PER_AMPERE_GAUSS) / np.array([1.06, 0.96, 1.0])) * 40.0 / 0.23 * 100
    assert abs(percent - truth) < 1.0
    assert "reaches 39% of the Earth's field at 40.0 A: marginal" in out
    assert "d (motors)" in out and "calibrated = K (raw - b - d s)" in out


def test_a_log_without_current_is_one_line(tmp_path, acro_flight, capsys):
    path = tmp_path / "no-current.bin"
    messages = [(name, values) for name, values in flight_messages(acro_flight[0]) if name != "BAT"]
    write_bin(path, messages)
    assert main(["fit", str(path), "--compensate", "current"]) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("rumbo: note: ")]
    assert len(errors) == 1 and errors[0].startswith("rumbo: error: ")
    assert "has no battery current" in errors[0] and "BAT.Curr" in errors[0]
