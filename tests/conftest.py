"""Shared fixtures: a seeded random generator and access to ../shared/data (skipped when absent, failed
instead under ``RUMBO_REQUIRE_SHARED_DATA=1``, which .ci/run sets when the folder is there); and the slow
tier: the modules ``make quick`` leaves to ``make test``."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from support.tiers import SLOW_MODULES

ROOT = Path(__file__).resolve().parents[1]


def shared_data_dir() -> Path:
    """``../shared/data`` beside the repository (or $RUMBO_SHARED_DATA)."""
    override = os.environ.get("RUMBO_SHARED_DATA")
    return Path(override) if override else ROOT.parent / "shared" / "data"


@pytest.fixture
def rng() -> np.random.Generator:
    """A generator with a fixed seed, so every test is reproducible."""
    return np.random.default_rng(20121)


def shared_data_required() -> bool:
    """Whether a missing or unreadable file of ../shared/data fails the test (CI with the folder there)."""
    return os.environ.get("RUMBO_REQUIRE_SHARED_DATA") == "1"


@pytest.fixture
def shared_data():
    """Return a function giving the path of a file under ../shared/data, or skip the test (fail it under
    RUMBO_REQUIRE_SHARED_DATA=1: the folder is there, so a missing or unreadable file is an error)."""

    def locate(*parts: str) -> Path:
        path = shared_data_dir().joinpath(*parts)
        readable = path.exists() and os.access(path, os.R_OK)
        if not readable:
            reason = f"shared recording {'/'.join(parts)} not found or unreadable at {path}"
            if shared_data_required():
                pytest.fail(f"{reason} (RUMBO_REQUIRE_SHARED_DATA=1: the data folder is required here)")
            pytest.skip(f"{reason} (only present in the development setup)")
        return path

    return locate


def pytest_collection_modifyitems(config, items):
    tests = Path(__file__).resolve().parent
    for item in items:
        path = Path(str(item.fspath)).resolve()
        if path.is_relative_to(tests) and path.relative_to(tests).as_posix() in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)
