"""The examples of docs/report.md run as written."""

from __future__ import annotations

import doctest
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

DOC = Path(__file__).resolve().parents[2] / "docs" / "report.md"


def test_report_documentation_examples_run():
    result = doctest.testfile(
        str(DOC), module_relative=False, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False
    )
    assert result.attempted >= 8
    assert result.failed == 0
