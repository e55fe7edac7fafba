"""The report on real recordings (../shared/data; skipped when absent)."""

from __future__ import annotations

import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("html5lib")

from rumbo.fit import EllipsoidCalibrator  # noqa: E402
from rumbo.io import read_log  # noqa: E402
from rumbo.pipeline import calibrate  # noqa: E402
from rumbo.report import SECTIONS, build_report  # noqa: E402

from support.report_helpers import outline, section_text, strict_parse  # noqa: E402


def test_report_on_a_real_hand_rotated_log(shared_data):
    log = read_log(shared_data("ck-explorer", "acc_mag_log.csv"))
    report = build_report(log, calibrate(log), command="rumbo report acc_mag_log.csv")
    strict_parse(report.html)
    assert outline(report.html).sections == [identifier for identifier, _ in SECTIONS]
    # The parameters shown are those of an independent fit with the same settings.
    expected = EllipsoidCalibrator().fit(log.magnetometer).calibration_
    assert report.calibration.allclose(expected)
    parameters = section_text(report.html, "parameters")
    assert all(f"{value:+.6g}" in parameters for value in expected.hard_iron_offset)
    assert report.quality.n_samples == len(log) == 12000
