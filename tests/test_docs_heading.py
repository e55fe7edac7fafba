"""The examples of docs/heading.md run, as the docstrings' do."""

from __future__ import annotations

import doctest
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.mark.parametrize("page", ["heading.md", "conventions.md"])
def test_doc_page_examples_run(page):
    if page == "heading.md":
        pytest.importorskip("pyproj")
    result = doctest.testfile(
        str(DOCS / page), module_relative=False, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS
    )
    assert result.failed == 0


def test_conventions_page_states_the_numbers_the_code_uses():
    from rumbo.orientation.heading import MAX_ELEVATION_DEG
    from rumbo.orientation.level_frame import DEFAULT_GRAVITY_TOLERANCE, DEFAULT_MIN_FIELD_ANGLE_DEG

    text = (DOCS / "conventions.md").read_text()
    assert f"|pitch| > {MAX_ELEVATION_DEG:g}°" in text
    assert f"{DEFAULT_GRAVITY_TOLERANCE:.0%} from 1 g".replace("%", " %") in text
    assert f"within {DEFAULT_MIN_FIELD_ANGLE_DEG:g}° of gravity" in text
