"""docs/performance.md states the numbers the streaming code uses."""

from __future__ import annotations

from pathlib import Path

from rumbo.io.stream import BLOCK_BYTES, KEEP_ROWS
from rumbo.pipeline import STREAM_BYTES

PAGE = Path(__file__).resolve().parents[1] / "docs" / "performance.md"


def test_performance_page_states_the_streaming_numbers():
    text = " ".join(PAGE.read_text().split())
    assert f"totalling {STREAM_BYTES >> 20} MB or more" in text
    assert f"parses {BLOCK_BYTES >> 20} MiB blocks" in text
    assert f"at most {KEEP_ROWS:,} rows".replace(",", " ") in text
    assert f"({KEEP_ROWS:,} rows × 7 columns".replace(",", " ") in text
