"""The report is one valid, self-contained HTML page holding every section."""

from __future__ import annotations

import base64
import io

import numpy as np
import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("html5lib")

from rumbo.assess.reported_numbers import NUMBERS  # noqa: E402
from rumbo.errors import RumboError  # noqa: E402
from rumbo.export import EXPORTERS  # noqa: E402
from rumbo.pipeline import judge  # noqa: E402
from rumbo.report import (  # noqa: E402
    SECTIONS,
    build_report,
    sections,  # noqa: E402
)
from rumbo.report.html import CONTENT_SECURITY_POLICY, page  # noqa: E402
from rumbo.report.sections import exports_section  # noqa: E402

from support.report_helpers import as_log, outline, reference_report, section_text, seed_runs, strict_parse  # noqa: E402


@pytest.fixture(scope="module")
def report():
    return reference_report()


def test_page_is_valid_html5(report):
    document = strict_parse(report.html)  # raises on any parse error
    assert document.find("head/title").text == "rumbo calibration report"


def test_every_section_is_present_in_order(report):
    assert outline(report.html).sections == [identifier for identifier, _ in SECTIONS]
    assert {"verdict", "parameters", "quality", "plots", "reference", "exports", "command"} <= set(
        outline(report.html).ids
    )


def test_every_quality_number_has_its_meaning(report):
    quality = section_text(report.html, "quality")
    shown = [item for item in NUMBERS if item.applies(report.quality)]
    for item in shown:
        assert f"<td>{item.label}</td>" in quality
        assert item.text(report.quality, report.calibration.raw_units).replace("'", "&#x27;") in quality
    graded = [item for item in shown if item.verdict(report.quality)]
    assert quality.count('class="verdict ') == len(graded) > 0


def test_parameters_show_the_calibration(report):
    parameters = section_text(report.html, "parameters")
    for value in report.calibration.hard_iron_offset:
        assert f"{value:+.6g}" in parameters
    for value in report.calibration.soft_iron_matrix.ravel():
        assert f"{value:+.6g}" in parameters
    assert "calibrated = soft_iron_matrix @ (raw - hard_iron_offset)" in parameters


def test_verdict_says_what_to_do(report):
    verdict = section_text(report.html, "verdict")
    assert f'class="verdict {report.quality.verdict}"' in verdict
    assert "<li>" in verdict


def test_images_are_embedded_pngs_and_nothing_is_fetched(report):
    import matplotlib.image

    page = outline(report.html)
    assert len(page.images) == len(report.figures) >= 6  # 4 of the log, cross-application, per pose (+ heading)
    for source, item in zip(page.images, report.figures):
        prefix = "data:image/png;base64,"
        assert source.startswith(prefix)
        png = base64.b64decode(source[len(prefix) :], validate=True)
        assert png == item.png
        matplotlib.image.imread(io.BytesIO(png), format="png")
    assert all(link.startswith("#") for link in page.links)
    policies = [meta["content"] for meta in page.meta if meta.get("http-equiv") == "Content-Security-Policy"]
    assert policies == [CONTENT_SECURITY_POLICY]


def test_command_and_names_are_escaped(report):
    command = section_text(report.html, "command")
    assert "rumbo report sweep.csv --reference &#x27;table &lt;positions&gt;.csv&#x27;" in command
    assert "table <positions>" not in report.html


def test_reference_section_lists_every_pose(report):
    reference = section_text(report.html, "reference")
    assert reference.count("<tr><td>") >= 18
    assert 'id="figure-pose-field-error"' in reference
    assert 'id="figure-cross-application"' in reference


@pytest.fixture(scope="module")
def plain():
    """A report on a sweep with its true calibration given, no reference; progress recorded."""
    sweep, _ = seed_runs(sweep_samples=600)
    calls = []
    log = as_log(sweep, "sweep.csv")
    report = build_report(
        log,
        judge(log, sweep.truth),
        progress=lambda done, total, what: calls.append((done, total, what)),
    )
    return sweep, report, calls


def test_without_reference_the_section_says_how_to_get_one(plain):
    _, report, _ = plain
    assert "--reference REF.csv" in section_text(report.html, "reference")
    assert [item.name for item in report.figures] == [
        "raw-ellipsoid",
        "calibrated-sphere",
        "radius-error",
        "coverage-map",
    ]
    strict_parse(report.html)


def test_a_given_calibration_is_judged_not_refitted(plain):
    sweep, report, _ = plain
    assert report.calibration is sweep.truth
    # The true calibration on its own data: centred within the noise (2 counts of 212,
    # about 1 %, averaged over 600 samples: well under 0.01).
    assert np.linalg.norm(report.quality.sphere.centre) < 0.01


def test_a_given_calibration_gets_the_trust_findings_a_log_can_carry(plain):
    _, report, _ = plain
    quality = section_text(report.html, "quality")
    assert "missing directions" in quality and "offset std" not in quality  # no fit here: no fit covariance
    assert report.quality.trust is not None and report.quality.trust.uncertainty is None


def test_progress_is_reported_up_to_the_total(plain):
    _, _, calls = plain
    done = [call[0] for call in calls]
    assert done == sorted(done)
    assert calls[-1][0] == calls[-1][1] == 4 + 2  # four figures, the numbers and the page
    assert {"raw-ellipsoid", "coverage-map"} <= {call[2] for call in calls}


def test_exports_section_lists_every_exporter(monkeypatch, plain):
    # One exporter that works and one that refuses: the refusal is shown, in name order.
    def refuse(calibration):
        raise RumboError("this target needs the field in gauss; refit with --field-strength")

    exporters = {"plain": lambda calibration: f"b = {calibration.hard_iron_offset[0]:.3f} <ok>", "picky": refuse}
    monkeypatch.setattr(sections, "EXPORTERS", exporters)
    calibration = plain[1].calibration
    exports = exports_section(calibration)
    assert f"b = {calibration.hard_iron_offset[0]:.3f} &lt;ok&gt;" in exports
    assert "Not exported: this target needs the field in gauss" in exports
    assert exports.index('id="export-picky"') < exports.index('id="export-plain"')
    strict_parse(page("exports", [exports]))


def test_exports_section_with_the_real_registry(plain):
    exports = exports_section(plain[1].calibration)
    for name in EXPORTERS:
        assert f'id="export-{name}"' in exports
    assert exports.count("<h3 ") == len(EXPORTERS) > 5
