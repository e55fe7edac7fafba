"""The benchmarks' contract (benchmarks/README.md), checked without running them.

- every ``benchmarks/*.py`` not starting with ``_`` builds its parser with ``_harness.parser`` (so it
  takes ``--check`` and ``--write``) and prints inside ``_harness.section`` (so ``--write`` has its
  header and its place), found by reading its source, not by running it;
- every marked section of BENCHMARKS.md names a script that exists, and every benchmark script has one;
- the numbers the README states about speed and accuracy are the ones in BENCHMARKS.md's sections
  (after ``make bench-write`` this test says which README sentences to re-quote).
"""

from __future__ import annotations

import ast
import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = ROOT / "benchmarks"
SCRIPTS = sorted(path for path in BENCHMARKS.glob("*.py") if not path.name.startswith("_"))


def harness():
    spec = importlib.util.spec_from_file_location("_harness", BENCHMARKS / "_harness.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("_harness", module)
    spec.loader.exec_module(module)
    return module


def calls_of(path: Path) -> set[str]:
    """``_harness.NAME`` attributes the script uses."""
    tree = ast.parse(path.read_text(), filename=str(path))
    return {
        node.attr
        for node in ast.walk(tree)
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "_harness"
    }


def test_there_are_benchmarks():
    assert len(SCRIPTS) >= 10


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda path: path.name)
def test_every_benchmark_takes_check_and_write_through_the_harness(script):
    used = calls_of(script)
    assert "parser" in used, f"{script.name}: build the parser with _harness.parser(__doc__) (--check, --write)"
    assert "section" in used, f"{script.name}: print the results inside _harness.section(args, __file__)"


def test_the_harness_parser_takes_check_and_write_but_not_both():
    parser = harness().parser("A benchmark.\n\nMore.")
    assert parser.parse_args(["--check"]).check and not parser.parse_args(["--check"]).write
    assert parser.parse_args(["--write"]).write
    with pytest.raises(SystemExit):
        parser.parse_args(["--check", "--write"])


def sections() -> dict[str, str]:
    return harness().sections((ROOT / "BENCHMARKS.md").read_text())


def test_every_section_names_a_script_that_exists():
    for name in sections():
        script = name.split("#", 1)[0]
        assert (ROOT / script).is_file(), f"BENCHMARKS.md section {name}: {script} does not exist"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda path: path.name)
def test_every_benchmark_has_its_section(script):
    name = script.relative_to(ROOT).as_posix()
    assert any(key.split("#", 1)[0] == name for key in sections()), (
        f"BENCHMARKS.md has no <!-- begin: {name} --> ... <!-- end: {name} --> for {script.name} --write"
    )


def test_writing_a_section_replaces_only_its_text(tmp_path):
    module = harness()
    path = tmp_path / "B.md"
    path.write_text(
        "top `<!-- begin: a.py -->`\n<!-- begin: a.py -->\nold\n<!-- end: a.py -->\nmiddle\n<!-- begin: b.py -->\nb\n<!-- end: b.py -->\n"
    )
    module.replace_section("a.py", "new\n", path)
    assert path.read_text() == (
        "top `<!-- begin: a.py -->`\n<!-- begin: a.py -->\nnew\n<!-- end: a.py -->\nmiddle\n<!-- begin: b.py -->\nb\n<!-- end: b.py -->\n"
    )
    with pytest.raises(ValueError):
        module.sections("<!-- begin: a.py -->\n<!-- begin: b.py -->\n")


def test_the_header_says_machine_load_date_and_versions():
    text = harness().header(("scipy",), load_at_start="1.0 / 1.0 / 1.0")
    for part in ("cores", "load average", "Python", "numpy", "scipy", "rumbo"):
        assert part in text
    assert re.search(r"\d{4}-\d\d-\d\d", text)


# ---- the README quotes BENCHMARKS.md ---------------------------------------------------------------

NUMBER = r"(\d+(?:\.\d+)?)"
ROW = r"\| 1e\+06 \|(?: \d+ \|)? "  # the fit table's 10⁶ rows (with or without the rounds column)

#: (what, README pattern with one number, section, pattern with one number in it, turn the section's value
#: into the README's quantity). The README's number must equal the section's rounded to the README's digits.
QUOTES = [
    ("fit 10⁶ ÷ numpy's sum", rf"takes {NUMBER}× the time numpy needs to sum them", "benchmarks/suite.py#fit",
     ROW + r"numpy `x\.sum\(\)` \(memory floor\) \| [^|]+ \| " + NUMBER, lambda v: 1.0 / v),
    ("fit 10⁶ vs numpy Li–Griffiths", rf"{NUMBER}× faster than a plain numpy Li–Griffiths", "benchmarks/suite.py#fit",
     ROW + r"numpy Li–Griffiths \| [^|]+ \| " + NUMBER, None),
    ("fit 10⁶ vs magcal", rf"{NUMBER}× faster than the\s+fastest PyPI peer", "benchmarks/suite.py#fit",
     ROW + r"magcal 1\.0\.1 \| [^|]+ \| " + NUMBER, None),
    ("heading 10⁶ ÷ reading six columns", rf"takes\s+{NUMBER}× numpy's time to read its six input columns",
     "benchmarks/suite.py#heading", r"\| numpy reading the six input columns once \| [^|]+ \| " + NUMBER,
     lambda v: 1.0 / v),
    ("heading 10⁶ vs ahrs", rf"{NUMBER}× faster than `ahrs`", "benchmarks/suite.py#heading",
     r"\| ahrs `Tilt` \(vectorised\) \| [^|]+ \| " + NUMBER, None),
    ("rumbo fit CSV ÷ pyarrow", rf"10⁷-row CSV\s+in {NUMBER}× the time pyarrow", "benchmarks/suite.py#csv",
     r"\| `rumbo fit LOG --json --quiet` \| [^|]+ \| " + NUMBER, None),
    ("rumbo fit CSV peak memory", rf"pyarrow alone needs to parse it, in {NUMBER} MB", "benchmarks/suite.py#csv",
     r"\| `rumbo fit LOG --json --quiet` \| [^|]+ \| [^|]+ \| " + NUMBER, None),
    ("BROAD 32 robust ellipsoid", rf"steadies the heading by {NUMBER}°", "benchmarks/real_data.py",
     r"\| 32 \| --method ellipsoid --robust \| [^|]+ \| [^|]+ \| [^|]+ \| -" + NUMBER, None),
    ("BROAD 33 robust ellipsoid", rf"steadies the heading by [\d.]+° and {NUMBER}°", "benchmarks/real_data.py",
     r"\| 33 \| --method ellipsoid --robust \| [^|]+ \| [^|]+ \| [^|]+ \| -" + NUMBER, None),
    ("BROAD 07 sphere", rf"the sphere on 07 by {NUMBER}°", "benchmarks/real_data.py",
     r"\| 07 \| --method sphere \| [^|]+ \| [^|]+ \| [^|]+ \| -" + NUMBER, None),
    ("BROAD 31 sphere", rf"and on 31 by {NUMBER}°", "benchmarks/real_data.py",
     r"\| 31 \| --method sphere \| [^|]+ \| [^|]+ \| [^|]+ \| -" + NUMBER, None),
    ("fused heading 31 (VQF)", rf"{NUMBER}° beside a magnet in the room", "benchmarks/fused_heading.py",
     r"\| 31 \| BROAD's \(as recorded\) \| " + NUMBER, None),
    ("known radius: free ALS on the vehicle band", rf"cuts the offset\s+error from {NUMBER} µT",
     "benchmarks/known_radius.py", r"\| free ellipsoid \| " + NUMBER, None),
    ("known radius: fixed on the vehicle band", rf"µT with Li–Griffiths\) to {NUMBER} µT",
     "benchmarks/known_radius.py", r"\| ellipsoid, radius fixed \| " + NUMBER, None),
    ("known radius: fixed, gains 1 % high", rf"1 % high it is {NUMBER} µT", "benchmarks/known_radius.py",
     r"\| ellipsoid, radius fixed \| [^|]+ \| [^|]+ \| " + NUMBER, None),
    ("motors: level flight without, per sample", rf"per-sample heading error drops from {NUMBER}°",
     "benchmarks/motors_accuracy.py", r"\| without \| " + NUMBER, None),
    ("motors: level flight compensated, per sample", rf"per-sample heading error drops from [\d.]+° to {NUMBER}°",
     "benchmarks/motors_accuracy.py", r"\| compensated \| " + NUMBER, None),
    ("motors: compensated, true calibration", rf"the true calibration's {NUMBER}°", "benchmarks/motors_accuracy.py",
     r"\| compensated \| [^|]+ \| " + NUMBER, None),
    ("online calibrator state", rf"moments in {NUMBER} bytes", "benchmarks/c_cost.py",
     r"RumboOnlineCalibrator state \(sizeof, this build\): " + NUMBER, None),
]  # fmt: skip


@pytest.mark.parametrize("what, readme, section, pattern, turn", QUOTES, ids=[quote[0] for quote in QUOTES])
def test_the_readme_quotes_benchmarks_md(what, readme, section, pattern, turn):
    text = (ROOT / "README.md").read_text()
    quoted = re.findall(readme.replace(" ", r"\s+"), text)  # a sentence may wrap anywhere
    assert len(quoted) == 1, f"README.md: the sentence quoting {what} ({readme!r}) is not there once"
    found = re.findall(pattern, re.sub(r"(?<=\d),(?=\d{3})", "", sections()[section]))  # 1,234 -> 1234
    assert found, f"BENCHMARKS.md {section}: no row for {what} ({pattern!r})"
    value = float(found[0]) if turn is None else turn(float(found[0]))
    digits = len(quoted[0].split(".")[1]) if "." in quoted[0] else 0
    assert round(value, digits) == float(quoted[0]), (
        f"README.md states {quoted[0]} for {what}; BENCHMARKS.md {section} gives {value:.{digits + 2}f}: re-quote it"
    )


def test_the_c_library_docs_quote_the_measured_state_size():
    """The online calibrator's state is measured (``sizeof``, printed by benchmarks/c_cost.c into its section),
    and docs/c-library.md states the measured size wherever it gives the current one."""
    measured = re.search(
        r"RumboOnlineCalibrator state \(sizeof, this build\): (\d+) bytes", sections()["benchmarks/c_cost.py"]
    )
    assert measured, "BENCHMARKS.md benchmarks/c_cost.py: no measured state size"
    text = (ROOT / "docs" / "c-library.md").read_text()
    # the host's (SIMD) size; the straight-line path's, measured on each target, is in the memory map firmware.py writes
    stated = re.findall(r"(\d+) bytes(?: \([^)]*\))?, no heap|keeps the state under 512 bytes \((\d+)\)", text)
    assert len(stated) == 2
    assert {number for match in stated for number in match if number} == {measured.group(1)}
