"""Property-based fuzzing of the CSV reader and of ``rumbo fit`` on malformed and adversarial input.

Properties: the reader returns a SensorLog or raises FileFormatError, nothing else;
``rumbo fit`` exits 0, or exits 2 with exactly one ``rumbo: error:`` line and no output
file — never an internal error (exit 1), never a traceback, never a partial file.
Settings are deterministic (``derandomize``, no example database) so CI is reproducible;
the cases add up to 1.2·10⁴ (10 000 + 1000 reader inputs; 500 + 500 ``rumbo fit`` runs,
each of which reads, fits, checks and assesses: about 5 ms apiece); ``make fuzz``
(``RUMBO_FUZZ_CASES=10000``, :mod:`fuzz_support`) raises each of the four to 10⁴.
"""

from __future__ import annotations

import functools
import random
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rumbo.cli
from rumbo.errors import FileFormatError
from rumbo.io import SensorLog
from rumbo.io.formats.delimited import parse_delimited

from support.fuzz_support import FAST, cases, run_fit


@pytest.fixture(scope="module", autouse=True)
def parser_built_once():
    """Building the parser is half the cost of a small ``rumbo fit``; a parser can parse
    many command lines, so these fuzzers build it once (``main`` itself runs unchanged)."""
    original = rumbo.cli.build_parser
    rumbo.cli.build_parser = functools.lru_cache(maxsize=1)(original)
    yield
    rumbo.cli.build_parser = original


NUMBERS = [
    "0",
    "-0",
    "1",
    "-17",
    "3.25",
    ".5",
    "5.",
    "+3",
    "1e5",
    "-2.5E-3",
    "1e308",
    "-1e308",
    "1e-320",
    "1e400",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "Infinity",
    "4096",
    "-32768",
    "123456789012345678901234567890",
]
JUNK = ["", " ", "x", '"1"', "'2'", "--", "0x10", "1_0", "\u0661", "1..2", "e5", "+", "mx", "\u00a0", "1 2", "\x00"]
NAMES = ["mx", "my", "mz", "ax", "ay", "az", "t", "time", "MagX", "mag_x", "label", "", "MX", '"my"']
DELIMITERS = [",", "\t", ";", " ", ", ", "|"]
NEWLINES = ["\n", "\r\n", "\r"]
EXTRA_LINES = ["# comment", "", "   ", "\ufeffmx,my,mz", "\x00", ",,,", "mx,my,mz"]


def make_text(rng: random.Random, width: int, rows: int, junk: float, header: bool) -> str:
    """CSV-like text: optional header, rows of numbers and junk, odd widths, comments."""
    delimiter = rng.choice(DELIMITERS)
    lines = []
    if header:
        names = rng.sample(NAMES, k=min(width, len(NAMES))) if rng.random() < 0.8 else rng.choices(NAMES, k=width)
        lines.append(delimiter.join(names))
    for _ in range(rows):
        row_width = width if rng.random() < 0.9 else rng.randint(0, 9)
        cells = [rng.choice(JUNK) if rng.random() < junk else rng.choice(NUMBERS) for _ in range(row_width)]
        lines.append(delimiter.join(cells))
        if rng.random() < 0.05:
            lines.append(rng.choice(EXTRA_LINES))
    return rng.choice(NEWLINES).join(lines)


@st.composite
def text_batches(draw, size: int = 1) -> list[str]:
    """``size`` CSV-like texts of one drawn shape (width, rows, junk share, header).

    Hypothesis draws the shape and a seed; the cells come from a seeded generator.
    Hypothesis's own cost per example (~1.5 ms) dwarfs the reader's (~0.03 ms), so the
    reader fuzzer checks a batch of texts per example to reach 10⁴ cases in seconds.
    """
    rng = random.Random(draw(st.integers(0, 2**32 - 1)))
    shape = (
        draw(st.integers(1, 8)),
        draw(st.integers(0, 15)),
        draw(st.sampled_from([0.0, 0.02, 0.3])),
        draw(st.booleans()),
    )
    return [make_text(rng, *shape) for _ in range(size)]


def check_reader(text: str) -> None:
    try:
        log = parse_delimited(text)
    except FileFormatError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert isinstance(log, SensorLog)
    assert log.magnetometer.ndim == 2 and log.magnetometer.shape[1] == 3
    assert np.isfinite(log.magnetometer).all()


@settings(max_examples=cases(10_000) // 10, **FAST)
@given(text_batches(size=10))
def test_reader_on_csv_like_text(texts):
    for text in texts:  # 10 000 cases
        check_reader(text)


@settings(max_examples=cases(1000), **FAST)
@given(st.text(max_size=60))
def test_reader_on_arbitrary_text(text):
    check_reader(text)


OPTIONS = st.sampled_from(
    [
        [],
        ["--robust"],
        ["--method", "sphere"],
        ["--method", "diagonal", "--refine"],
        ["--reject", "magneto"],
        ["--robust", "cauchy", "--inclination", "60"],
    ]
)


@st.composite
def sample_arrays(draw) -> np.ndarray:
    """Magnetometer samples that are small, huge, repeated, planar, collinear or noisy spheres."""
    n = draw(st.integers(0, 40))
    kind = draw(st.sampled_from(["random", "sphere", "plane", "line", "constant", "extreme"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    scale = draw(st.sampled_from([1e-300, 1e-160, 1e-6, 1.0, 300.0, 1e99, 1e101, 1e150, 1e300]))
    if kind == "random":
        x = rng.normal(size=(n, 3))
    elif kind == "sphere":
        u = rng.normal(size=(n, 3))
        x = u / np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12) + rng.normal(0, 0.01, (n, 3)) + 2.0
    elif kind == "plane":
        x = np.column_stack([rng.normal(size=(n, 2)), np.zeros(n)])
    elif kind == "line":
        x = np.outer(rng.normal(size=n), [1.0, 2.0, 3.0])
    elif kind == "constant":
        x = np.ones((n, 3))
    else:
        x = rng.choice([0.0, 1.0, -1.0, 1e308, -1e308, 5e-324], size=(n, 3))
    with np.errstate(over="ignore"):  # 1e308 × 1e300 is meant to become inf in the file
        return x * scale


@settings(max_examples=cases(500), **FAST)
@given(sample_arrays(), OPTIONS)
def test_fit_on_adversarial_samples(samples, options):
    text = "mx,my,mz\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in samples)
    with tempfile.TemporaryDirectory() as folder:
        run_fit(Path(folder), text.encode(), options)


@settings(max_examples=cases(500), **FAST)
@given(st.one_of(text_batches().map(lambda texts: texts[0].encode()), st.binary(max_size=300)), OPTIONS)
def test_fit_on_malformed_files(content, options):
    with tempfile.TemporaryDirectory() as folder:
        run_fit(Path(folder), content, options)
