"""Compiling the C library for the tests that run it (skips when no C compiler is found)."""

from __future__ import annotations

import ctypes
import os
import pathlib
import re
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


def build(
    sources: list[pathlib.Path], output: pathlib.Path, *, include: list[pathlib.Path] = (), flags: list[str] = ()
) -> pathlib.Path:
    """Compile ``sources`` with the library and the strict warnings (and ``flags``) into ``output``."""
    command = [
        compiler(),
        *STRICT_FLAGS,
        *flags,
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


class Vector(ctypes.Structure):
    """RumboVector (a union of float[3] and x, y, z: the same three floats)."""

    _fields_ = [("x", ctypes.c_float), ("y", ctypes.c_float), ("z", ctypes.c_float)]


class Calibration(ctypes.Structure):
    """RumboCalibration."""

    _fields_ = [("hard_iron_offset", ctypes.c_float * 3), ("soft_iron_matrix", (ctypes.c_float * 3) * 3)]


# RumboResult, in the order of c/Rumbo/RumboResult.h (the vectors name them without the prefix).
RESULTS = re.findall(
    r"RumboResult(\w+)[ ,=]", (C_DIR / "Rumbo" / "RumboResult.h").read_text().split("} RumboResult;")[0]
)
FRAME_NED = 0  # RumboFrameNed
_SIZES = (
    '#include "Rumbo.h"\nunsigned long RumboTestOnlineCalibratorSize(void) { return sizeof(RumboOnlineCalibrator); }\n'
)


def shared_library(directory: pathlib.Path) -> ctypes.CDLL:
    """The library as a shared object (strict warnings, -O2) for ctypes, with the prototypes the tests call
    and RumboTestOnlineCalibratorSize, sizeof(RumboOnlineCalibrator)."""
    sizes = directory / "RumboTestSizes.c"
    sizes.write_text(_SIZES)
    library = ctypes.CDLL(str(build([sizes], directory / "libRumbo.so", flags=["-shared", "-fPIC"])))
    pointer = ctypes.POINTER
    prototypes = {
        "RumboCalibrationApply": [pointer(Calibration), Vector, pointer(Vector)],
        "RumboHeadingTiltCompensated": [Vector, Vector, ctypes.c_int, pointer(ctypes.c_float)],
        "RumboHeadingTrue": [ctypes.c_float, ctypes.c_float, pointer(ctypes.c_float)],
        "RumboAttitudeTriad": [Vector, Vector, ctypes.c_int, pointer(ctypes.c_float * 4)],
        "RumboCoverageCell": [Vector],
        "RumboOnlineCalibratorInitialise": [ctypes.c_void_p, Vector],
        "RumboOnlineCalibratorAddSample": [ctypes.c_void_p, Vector],
        "RumboOnlineCalibratorSolve": [ctypes.c_void_p, ctypes.c_float, pointer(Calibration)],
        "RumboOnlineCalibratorSolveLiGriffiths": [ctypes.c_void_p, ctypes.c_float, pointer(Calibration)],
        "RumboOnlineCalibratorSampleCount": [ctypes.c_void_p],
        "RumboOnlineCalibratorCoverageFraction": [ctypes.c_void_p],
        "RumboTestOnlineCalibratorSize": [],
    }
    for name, arguments in prototypes.items():
        function = getattr(library, name)
        function.argtypes = arguments
        function.restype = ctypes.c_int
    library.RumboOnlineCalibratorSampleCount.restype = ctypes.c_uint32
    library.RumboOnlineCalibratorCoverageFraction.restype = ctypes.c_float
    library.RumboTestOnlineCalibratorSize.restype = ctypes.c_ulong
    return library
