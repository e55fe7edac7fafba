"""Cost of the C library: instructions per sample (valgrind callgrind) and code size.

Builds ``benchmarks/c_cost.c`` with the library, runs it under callgrind once per
measured function (``--toggle-collect``: only instructions executed inside that function
and its callees are counted, libm's atan2f included) and divides by the number of calls.
Instruction counts do not depend on the machine's load, unlike times. Code size is the
``.text`` of each module's object file. Run: ``make c-bench`` (needs gcc and valgrind).
"""

from __future__ import annotations

import argparse
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
LIBRARY = ROOT / "c" / "Rumbo"
SAMPLES = 100_000

# (function, calls per run, label)
MEASURED = [
    ("RumboCalibrationApply", SAMPLES, "RumboCalibrationApply"),
    ("RumboHeadingTiltCompensated", SAMPLES, "RumboHeadingTiltCompensated (with libm atan2f)"),
    ("BenchApplyHeading", SAMPLES, "apply + heading, with the caller's loop"),
    ("RumboAttitudeTriad", SAMPLES, "RumboAttitudeTriad"),
    ("RumboOnlineCalibratorAddSample", SAMPLES, "RumboOnlineCalibratorAddSample (moments + coverage)"),
    (
        "RumboCoverageAddBatch",
        SAMPLES,
        "  of which the coverage cells (buffered path: RumboCoverageAddBatch, once per 12 samples)",
    ),
    ("RumboCoverageAdd", SAMPLES, "  of which the coverage cells (straight-line path: RumboCoverageAdd)"),
    ("BenchAddSample", SAMPLES, "AddSample, with the caller's loop"),
    ("RumboOnlineCalibratorSolve", 1, "RumboOnlineCalibratorSolve (once, 10^5 samples)"),
]


def _run(command: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(command, check=True, capture_output=True, text=True, **kwargs)


def instructions(program: pathlib.Path, function: str, directory: pathlib.Path) -> int:
    output = directory / f"callgrind.{function}"
    _run(
        [
            "valgrind",
            "--tool=callgrind",
            f"--toggle-collect={function}",
            f"--callgrind-out-file={output}",
            str(program),
            str(SAMPLES),
        ]
    )
    match = re.search(r"^totals:\s+(\d+)", output.read_text(), re.MULTILINE)
    return int(match.group(1))


def code_sizes(flags: list[str], directory: pathlib.Path) -> dict[str, tuple[int, int]]:
    """(.text, .rodata) bytes of each module."""
    sizes = {}
    for source in sorted(LIBRARY.glob("*.c")):
        obj = directory / (source.stem + ".o")
        _run(["gcc", "-std=c99", *flags, "-c", str(source), "-o", str(obj)])
        text = _run(["size", "-A", str(obj)]).stdout
        sizes[source.stem] = tuple(
            sum(int(m.group(1)) for m in re.finditer(rf"^\.{section}\S*\s+(\d+)", text, re.MULTILINE))
            for section in ("text", "rodata")
        )
    return sizes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flags", default="-O2", help="compiler flags of the measured build (default -O2)")
    args = parser.parse_args(argv)
    for tool in ("gcc", "valgrind", "size"):
        if shutil.which(tool) is None:
            print(f"c_cost: {tool} is needed", file=sys.stderr)
            return 2
    flags = args.flags.split()
    compiler = _run(["gcc", "--version"]).stdout.splitlines()[0]
    with tempfile.TemporaryDirectory() as name:
        directory = pathlib.Path(name)
        program = directory / "c_cost"
        _run(
            [
                "gcc",
                "-std=c99",
                *flags,
                "-fno-inline-functions-called-once",
                "-o",
                str(program),
                str(ROOT / "benchmarks" / "c_cost.c"),
                *map(str, sorted(LIBRARY.glob("*.c"))),
                "-lm",
            ]
        )
        print(f"C library cost, {compiler}, {' '.join(flags)}, x86-64, valgrind callgrind (instructions)\n")
        print("| function | instructions per call |\n| --- | ---: |")
        for function, calls, label in MEASURED:
            count = instructions(program, function, directory)
            if count > 0:  # one of the two coverage paths is not compiled in
                print(f"| {label} | {count / calls:,.0f} |")
        print("\n| module | .text bytes (-O2) | .text bytes (-Os) | .rodata bytes |\n| --- | ---: | ---: | ---: |")
        o2, os_ = code_sizes(["-O2"], directory), code_sizes(["-Os"], directory)
        for module in o2:
            print(f"| {module} | {o2[module][0]:,} | {os_[module][0]:,} | {os_[module][1]:,} |")
        total = [sum(sizes[module][i] for module in sizes) for sizes, i in ((o2, 0), (os_, 0), (os_, 1))]
        print(f"| total | {total[0]:,} | {total[1]:,} | {total[2]:,} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
