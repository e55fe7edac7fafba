"""Honest uncertainty for the identity (issue 25, item 4). Every log is made here."""

from __future__ import annotations

import json
import re

import pytest

from rumbo.cli import main
from rumbo.io import write_delimited
from rumbo.sim import Magnetometer, simulate_recording


@pytest.fixture(scope="module")
def factory_calibrated(tmp_path_factory):
    """A sensor with no offset or gain error (factory-calibrated), turned as a vehicle turns:
    --method auto keeps the identity."""
    recording = simulate_recording(Magnetometer(noise=0.3), n=300, attitude="flight", seed=2)
    path = tmp_path_factory.mktemp("identity") / "factory.csv"
    m = recording.magnetometer
    write_delimited(path, {"time": recording.time, "mx": m[:, 0], "my": m[:, 1], "mz": m[:, 2]})
    return path


def test_the_identity_that_auto_keeps_gets_no_heading_error_of_zero(factory_calibrated, tmp_path, capsys):
    argv = ["fit", str(factory_calibrated), "--units", "uT", "--method", "auto", "--inclination", "-40"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "identity/scale" in text
    heading = next(line for line in text.splitlines() if line.startswith("heading error"))
    assert "not estimated" in heading and "0.00 deg" not in heading
    assert main([*argv, "--json"]) == 0
    uncertainty = json.loads(capsys.readouterr().out)["quality"]["uncertainty"]
    assert uncertainty["heading_error_deg"] is None and uncertainty["heading_error_95_deg"] is None
    assert "not estimated" in uncertainty["withheld"]
    report = tmp_path / "report.html"
    assert main(["report", str(factory_calibrated), "--units", "uT", "--method", "auto", "-o", str(report)]) == 0
    row = re.search(r"heading error</td><td[^>]*>([^<]*)<", report.read_text())
    assert row is not None and "not estimated" in row.group(1) and "0.00 deg" not in row.group(1)
