"""The slow tier names modules that exist (a renamed module would silently join make quick)."""

from __future__ import annotations

from pathlib import Path

from support.tiers import SLOW_MODULES


def test_every_slow_module_exists():
    tests = Path(__file__).resolve().parent
    assert sorted(name for name in SLOW_MODULES if not (tests / name).is_file()) == []
