"""One truth on every surface (issue 25): the same log and settings show the same numbers and
the same verdict in ``rumbo fit``'s text, ``rumbo fit --json``, the calibration JSON, the HTML
report's quality table and its coverage map, the live page (header, table, map) and its Save,
and ``rumbo batch``'s text and Parquet rows.

The corpus: the bundled sweep, a tumble written as CSV, PX4 ULog (two magnetometers) and
ArduPilot DataFlash, and disturbed and degenerate recordings — a vehicle that never tilts the
field through its underside (a cap missing), a magnet beside the sweep for a fifth of it, and
a sample-and-hold driver repeating 29 % of the samples — plus a file that cannot be read.
"""

from __future__ import annotations

import contextlib
import html.parser
import io
import json
import re
import shutil
import threading
import time

import numpy as np
import pytest

from rumbo.cli import main
from rumbo.data import demo_path
from rumbo.io import read_log, write_delimited
from rumbo.sim import SEED_MAGNETOMETER, Accelerometer, Magnetometer, simulate_recording
from rumbo.sim.faults import near_magnet, sample_and_hold, segment

from support.fleet_writer import FORMATS, WRITERS

pytest.importorskip("pyarrow")

#: Logs whose HTML report is built too (a report renders its figures: a few seconds each).
REPORTED = ("sweep.csv", "cap.csv", "magnet.csv", "repeats.csv")
#: Logs replayed through the live controller to their end.
REPLAYED = ("tumble.csv", "cap.csv", "repeats.csv")


def _csv(path, rec):
    columns = {"t": rec.time}
    columns.update({f"m{a}": rec.magnetometer[:, i] for i, a in enumerate("xyz")})
    columns.update({f"a{a}": rec.accelerometer[:, i] for i, a in enumerate("xyz")})
    write_delimited(path, columns)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("one-truth") / "logs"
    folder.mkdir()
    shutil.copy(demo_path("sweep"), folder / "sweep.csv")
    acc = Accelerometer(noise=0.004)
    sensor = SEED_MAGNETOMETER
    tumble = simulate_recording(sensor, n=1500, attitude="tumble", accelerometer=acc, rate_hz=50.0, seed=3)
    _csv(folder / "tumble.csv", tumble)
    cap = simulate_recording(sensor, n=1500, attitude="vehicle", accelerometer=acc, rate_hz=50.0, seed=4)
    _csv(folder / "cap.csv", cap)
    magnet = near_magnet(tumble, sensor, where=segment(len(tumble.time), 0.2), disturbance_ned=(8.0, 0.0, 0.0), seed=5)
    _csv(folder / "magnet.csv", magnet)
    _csv(folder / "repeats.csv", sample_and_hold(tumble, 0.29, seed=6))
    for kind, name in (("ulog", "flight.ulg"), ("dataflash", "flight.bin")):
        _, gain, noise, _ = FORMATS[kind]  # raw units per µT, noise in raw units
        magnetometer = Magnetometer(hard_iron=(20.0 * gain, -8.0 * gain, 5.0 * gain), gain=gain, noise=noise)
        recordings = [
            simulate_recording(magnetometer, n=600, attitude="tumble", accelerometer=acc, rate_hz=10.0, seed=seed)
            for seed in (8, 9)
        ]
        WRITERS[kind](folder / name, recordings, 1_000_000)
    (folder / "junk.csv").write_text("time,speed\n1,2\n")
    return folder


LOGS = ("sweep.csv", "tumble.csv", "cap.csv", "magnet.csv", "repeats.csv", "flight.ulg", "flight.bin")


def _run(capsys, *argv):
    status = main([str(a) for a in argv])
    captured = capsys.readouterr()
    assert status in (0, 1, 2), captured.err  # 0/1/2: a verdict (or an error row in batch)
    return captured.out


# ---- what each surface says, in one shape: samples, coverage %, verdict, warnings, missing directions ----


def _uncertainty(heading, heading_95, percent, withheld):
    """The uncertainty as every surface words it: the heading error's bounds and the offset's std, or why not."""
    if withheld is not None:
        return f"not given: {withheld}"
    bounds = "unknown" if heading is None else f"{heading:.2f} {heading_95:.2f}"
    return f"{bounds}; {percent:.2g}%"


def _uncertainty_shown(heading, offset):
    """The same from the text of the "heading error" and "offset std" rows."""
    if offset.startswith("not given: "):
        return offset
    found = re.match(r"up to ([\d.]+) deg \(68 %\), ([\d.]+) deg \(95 %\)", heading)
    bounds = "unknown" if found is None else f"{found.group(1)} {found.group(2)}"
    percent = re.search(r"\(([\d.e+-]+)% of ", offset).group(1)
    return f"{bounds}; {percent}%"


def _from_document(quality):
    uncertainty = quality["uncertainty"]
    return {
        "samples": quality["n_samples"],
        "uncertainty": _uncertainty(
            uncertainty["heading_error_deg"],
            uncertainty["heading_error_95_deg"],
            uncertainty.get("offset_std_percent"),
            uncertainty["withheld"],
        ),
        "coverage": round(100 * quality["coverage_fraction"]),
        "verdict": quality["verdict"],
        "warnings": list(quality["warnings"]),
        "missing": list(quality.get("missing_directions", [])),
    }


def _from_text(out):
    lines = out.splitlines()

    def value(label):
        (line,) = [line for line in lines if re.match(rf"{label}\s", line)]
        return line[len(label) :].strip()

    missing = value("missing directions")
    return {
        "samples": int(value("samples").split()[0]),
        "uncertainty": _uncertainty_shown(value("heading error"), value("offset std")),
        "coverage": int(re.match(r"(\d+)%", value("coverage")).group(1)),
        "verdict": value("verdict"),
        "warnings": [re.split(r"\s{2,}", line, maxsplit=1)[1] for line in lines if line.startswith("warning ")],
        "missing": [] if missing == "none" else missing.split("; "),
    }


class _Page(html.parser.HTMLParser):
    """The report's sections: the rows of their tables and their list items, as text."""

    def __init__(self):
        super().__init__()
        self.section, self.rows, self.items, self.text = None, {}, {}, {}
        self._row, self._cell, self._item = None, None, None

    def handle_starttag(self, tag, attrs):
        if tag == "section":
            self.section = dict(attrs).get("id")
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = ""
        elif tag == "li":
            self._item = ""

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append(self._cell.strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.rows.setdefault(self.section, []).append(self._row)
            self._row = None
        elif tag == "li" and self._item is not None:
            self.items.setdefault(self.section, []).append(self._item.strip())
            self._item = None

    def handle_data(self, data):
        self.text[self.section] = self.text.get(self.section, "") + data
        if self._cell is not None:
            self._cell += data
        if self._item is not None:
            self._item += data


def _from_report(page):
    table = {row[0]: row[1] for row in page.rows["quality"] if len(row) >= 2}
    missing = table["missing directions"]
    verdict = re.search(r"the worst of them and of the warnings: (\w+)\.", " ".join(page.text["quality"].split()))
    return {
        "samples": int(table["samples"].split()[0]),
        "uncertainty": _uncertainty_shown(table["heading error"], table["offset std"]),
        "coverage": int(re.match(r"(\d+)%", table["coverage"]).group(1)),
        "verdict": verdict.group(1),
        "missing": [] if missing == "none" else missing.split("; "),
        "to do": page.items.get("verdict", []),
    }


@pytest.fixture(scope="module")
def fitted(corpus, tmp_path_factory):
    """For each log: ``rumbo fit``'s text, its ``--json`` and the ``-o`` calibration JSON."""
    out_folder = tmp_path_factory.mktemp("fits")
    results = {}
    for name in LOGS:
        calibration = out_folder / f"{name}.json"
        text, document = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(text):
            main(["fit", str(corpus / name), "-o", str(calibration), "-q"])
        with contextlib.redirect_stdout(document):
            main(["fit", str(corpus / name), "--json", "-q"])
        results[name] = (text.getvalue(), json.loads(document.getvalue()), json.loads(calibration.read_text()))
    return results


@pytest.mark.parametrize("name", LOGS)
def test_fit_text_json_and_calibration_file_say_the_same(fitted, name):
    text, document, saved = fitted[name]
    shown = _from_text(text)
    assert shown == _from_document(document["quality"]) == _from_document(saved["quality"])
    assert document == {**saved, "source": document["source"]}


def test_the_corpus_covers_what_it_should(fitted):
    """The disturbed and degenerate cases are what they claim to be (else the test shows little)."""
    said = {name: _from_document(fitted[name][1]["quality"]) for name in LOGS}
    assert said["tumble.csv"]["verdict"] == "good" and said["tumble.csv"]["missing"] == []
    assert said["cap.csv"]["missing"] and said["cap.csv"]["coverage"] < 65
    assert any("repeat the previous one" in w for w in said["repeats.csv"]["warnings"])
    assert said["magnet.csv"]["verdict"] != "good"
    for shown in said.values():  # the missing directions are counted on the coverage's cells
        assert shown["missing"] or shown["coverage"] >= 40, shown


@pytest.mark.parametrize("name", REPORTED)
def test_the_report_says_what_fit_says(corpus, fitted, tmp_path, name):
    page_path = tmp_path / "report.html"
    main(["report", str(corpus / name), "-o", str(page_path), "-q"])
    page = _Page()
    page.feed(page_path.read_text())
    shown = _from_report(page)
    expected = _from_document(fitted[name][1]["quality"])
    keys = ("samples", "uncertainty", "coverage", "verdict", "missing")
    assert {key: shown[key] for key in keys} == {key: expected[key] for key in keys}
    for warning in expected["warnings"]:
        assert warning[0].upper() + warning[1:] in shown["to do"]


def test_the_report_map_counts_the_table_s_coverage(corpus):
    """The coverage map's title is the quality table's coverage (it shades Quality.coverage_counts)."""
    from rumbo.pipeline import calibrate
    from rumbo.pipeline.settings import Settings
    from rumbo.report.figures import figure_plan

    log = read_log(corpus / "magnet.csv")
    result = calibrate(log, Settings(robust="biweight"))
    plan = figure_plan(log.magnetometer, result.calibration, None, None, coverage_counts=result.quality.coverage_counts)
    (draw,) = [draw for name, _, draw in plan if name == "coverage-map"]
    ax = draw()
    assert ax.get_title() == f"Coverage: {result.quality.coverage_fraction:.0%} of 100 equal-area cells"


# ---- batch ------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def batched(corpus, tmp_path_factory):
    import pyarrow.parquet as pq

    output = tmp_path_factory.mktemp("batch") / "fleet.parquet"
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        main(["batch", str(corpus), "-o", str(output), "--workers", "0", "-q"])
    return text.getvalue(), pq.read_table(output).to_pylist()


@pytest.mark.parametrize("name", LOGS)
def test_batch_rows_say_what_fit_says(fitted, batched, name):
    _, rows = batched
    (row,) = [row for row in rows if row["name"] == name and row["instance"] in (None, 0)]
    expected = _from_document(fitted[name][1]["quality"])
    assert row["error"] is None
    assert {
        "samples": row["n_samples"],
        "uncertainty": _uncertainty(
            row["uncertainty_heading_error_deg"],
            row["uncertainty_heading_error_95_deg"],
            row["uncertainty_offset_std_percent"],
            row["uncertainty_withheld"],
        ),
        "coverage": round(100 * row["coverage_fraction"]),
        "verdict": row["verdict"],
        "warnings": list(row["warnings"]),
        "missing": list(row["missing_directions"] or []),
    } == expected


def test_batch_text_counts_what_its_parquet_holds(batched):
    text, rows = batched
    errors = [row for row in rows if row["error"]]
    logs = {row["path"] for row in rows}
    run = re.search(r"(\d+) logs: (\d+) processed \((\d+) rows, (\d+) of them with an error\)", text)
    assert run is not None, text
    assert tuple(map(int, run.groups())) == (len(logs), len(logs), len(rows), len(errors))
    assert f"written           {len(rows)} rows in the output" in text
    assert f"failed ({len(errors)} rows of the output):" in text
    table = {
        line.split()[0]: line.split()[1:] for line in text.splitlines() if re.match(r"^\w[\w-]*\s+\d+\s+\d+", line)
    }
    verdicts = [row["verdict"] if not row["error"] else "failed" for row in rows]
    assert table["all"] == [str(len(rows)), *(str(verdicts.count(v)) for v in ("good", "marginal", "poor", "failed"))]


# ---- live -------------------------------------------------------------------------------------


def _replayed(path, folder, keep_rows):
    """``rumbo live --replay`` to the end of the log, without the web: the controller's last fit and its Save."""
    from rumbo.live.controller import Controller
    from rumbo.live.session import Session
    from rumbo.live.sources import ReplaySource
    from rumbo.pipeline import Settings

    log = read_log(path)
    source = ReplaySource(log, speed=1e6)
    session = Session(folder, units=source.units, keep_rows=keep_rows)
    controller = Controller(session, source, Settings(), refit_s=0.05).start()
    try:
        deadline = time.monotonic() + 30.0
        while not (source.state == "ended" and controller.fit.get("count") == len(log)):
            assert time.monotonic() < deadline, (source.state, controller.fit.get("count"), controller.fit.get("error"))
            time.sleep(0.02)
        saved = controller.save()
        return controller.fit, saved, controller.log[-1], session.csv_path
    finally:
        controller.close()
        assert not [t for t in threading.enumerate() if t.name.startswith("rumbo-live") and t.is_alive()]


@pytest.mark.parametrize("name", REPLAYED)
@pytest.mark.parametrize("keep_rows", [2000, 400], ids=["whole", "thinned"])
def test_the_live_page_says_what_its_save_and_fit_say(corpus, tmp_path, capsys, name, keep_rows):
    fit, saved, note, csv = _replayed(corpus / name, tmp_path / "live", keep_rows)
    # the header, the table and the map: one coverage, one verdict, one set of warnings
    table = {row["label"]: row["text"] for row in fit["numbers"]}
    assert int(re.match(r"(\d+)%", table["coverage"]).group(1)) == round(100 * fit["coverage"]["fraction"])
    assert np.count_nonzero(fit["coverage"]["counts"]) / len(fit["coverage"]["counts"]) == fit["coverage"]["fraction"]
    header = {
        "uncertainty": _uncertainty_shown(table["heading error"], table["offset std"]),
        "coverage": round(100 * fit["coverage"]["fraction"]),
        "verdict": fit["verdict"],
        "warnings": fit["warnings"],
        "missing": [m["words"] for m in fit["missing"]],
    }
    assert header["missing"] == (
        [] if table["missing directions"] == "none" else table["missing directions"].split("; ")
    )
    # Save: what rumbo fit says of the session's CSV, and what the page said
    document = saved["document"]["quality"]
    assert saved["rows"] == fit["count"] == document["n_samples"]
    assert note.endswith(f"({saved['rows']} samples, {saved['verdict']})")
    assert _from_document(document) == _from_document(json.loads(_run(capsys, "fit", csv, "--json", "-q"))["quality"])
    said = _from_document(document)
    if keep_rows < fit["count"]:
        # Thinned, the live numbers other than the coverage and the repeats read every k-th sample (its
        # samples row says so); the weighing of simpler models too, so its advice may differ from Save's.
        assert "all counted by the coverage and the repeats; the other numbers read every" in table["samples"]
        for shown in (said, header):
            shown["warnings"] = [w for w in shown["warnings"] if not w.startswith("for this data a ")]
            del shown["uncertainty"]
    for key in header:
        assert said[key] == header[key], key
