"""Compiling the C library for the tests that run it (skips when no C compiler is found)."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
C_DIR = ROOT / "c"
LIBRARY_SOURCES = sorted((C_DIR / "Rumbo").glob("*.c"))
# c/strict-warnings.txt: the one list of strict warnings (CMake and c/firmware/firmware.py read it too).
STRICT_WARNINGS = [
    "-std=c99",
    *(line.strip() for line in (C_DIR / "strict-warnings.txt").read_text().splitlines() if line.startswith("-")),
]
STRICT_FLAGS = [*STRICT_WARNINGS, "-O2"]


def compiler() -> str:
    """The C compiler to use, or skip the test."""
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    pytest.skip("no C compiler (cc, gcc or clang) on PATH")


def build(sources: list[pathlib.Path], output: pathlib.Path, *, include: list[pathlib.Path] = ()) -> pathlib.Path:
    """Compile ``sources`` with the library and the strict warnings into ``output``."""
    command = [
        compiler(),
        *STRICT_FLAGS,
        *(f"-I{path}" for path in include),
        "-I",
        str(C_DIR / "Rumbo"),
        "-o",
        str(output),
        *map(str, sources),
        *map(str, LIBRARY_SOURCES),
        "-lm",
    ]
    completed = subprocess.run(command, capture_output=True, text=True)
    assert completed.returncode == 0, f"compilation failed:\n{completed.stderr}"
    return output
