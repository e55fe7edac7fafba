"""The shared test vectors (vectors/*.json, written by tools/make_vectors.py) for the tests that read them."""

from __future__ import annotations

import json
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
VECTORS = ROOT / "vectors"

# Python's reason for each degenerate C status (the DegenerateDataError message names it).
HEADING_REASONS = {
    "NonFiniteInput": "zero or non-finite",
    "ZeroVector": "zero or non-finite",
    "FieldParallelToGravity": "of gravity",
    "HeadingUndefined": "of vertical",
}


def document(name: str) -> dict:
    return json.loads((VECTORS / name).read_text(encoding="utf-8"))


def array(values) -> np.ndarray:
    """JSON inputs back to floats ("nan", "inf" strings included)."""
    return np.array(values, dtype=object).astype(float)


def ids(document: dict) -> list[str]:
    return [f"{i}-{case.get('name', 'case')}" for i, case in enumerate(document["cases"])]


APPLY = document("apply.json")
HEADING = document("heading.json")
TRIAD = document("triad.json")
COVERAGE = document("coverage.json")
ONLINE = document("online.json")
