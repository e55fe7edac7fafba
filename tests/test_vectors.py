"""The shared test vectors: regenerating them must not change them, and they cover the
degenerate cases. tests/test_implementations.py checks numpy, the kernel and the C library
against them (and the C tests check the same files through the generated header)."""

from __future__ import annotations

import importlib.util
import pathlib

from support.vector_support import APPLY, COVERAGE, HEADING, HEADING_REASONS, ONLINE, TRIAD

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _load_tool():
    spec = importlib.util.spec_from_file_location("make_vectors", ROOT / "tools" / "make_vectors.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_regenerating_changes_nothing(tmp_path):
    tool = _load_tool()
    written = tool.write_vectors(tmp_path)
    assert {p.relative_to(tmp_path).as_posix() for p in written} == {
        *(f"vectors/{name}" for name in tool.VECTOR_FILES),
        tool.HEADER_PATH,
    }
    for path in written:
        committed = ROOT / path.relative_to(tmp_path)
        assert path.read_bytes() == committed.read_bytes(), f"{committed} is stale: run `make vectors` and commit"


def test_every_file_states_its_tolerance():
    for document in (APPLY, HEADING, TRIAD, COVERAGE, ONLINE):
        assert document["schema"] == 1
        assert document["tolerance"]["why"]
        assert document["cases"]


def test_vectors_cover_the_degenerate_cases():
    heading_results = {case["result"] for case in HEADING["cases"]}
    assert heading_results == {"Ok", *HEADING_REASONS}
    names = " ".join(case["name"] for case in HEADING["cases"])
    for topic in ("pitch 90", "pitch -90", "parallel to gravity", "NaN", "zero", "0/360 wrap"):
        assert topic in names
    assert {case["result"] for case in ONLINE["cases"]} >= {
        "Ok",
        "NotEnoughSamples",
        "SamplesOnAPoint",
        "SamplesOnALine",
        "SamplesOnAPlane",
    }
