"""Cost of the C library: instructions per sample (valgrind callgrind) and code size.

Builds ``benchmarks/c_cost.c`` with the library, runs it under callgrind once per
measured function (``--toggle-collect``: only instructions executed inside that function
and its callees are counted, libm's atan2f included) and divides by the number of calls.
Instruction counts do not depend on the machine's load, unlike times. Code size is the
``.text`` of each module's object file; the online calibrator's state is ``sizeof`` as the
program prints it. Run: ``make c-bench`` (needs gcc and valgrind); ``--check`` runs 1 000 samples
and writes nothing, ``--write`` puts the tables in BENCHMARKS.md.
"""

from __future__ import annotations

import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _harness  # noqa: E402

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


def instructions(program: pathlib.Path, function: str, directory: pathlib.Path, samples: int) -> int:
    output = directory / f"callgrind.{function}"
    _run(
        [
            "valgrind",
            "--tool=callgrind",
            f"--toggle-collect={function}",
            f"--callgrind-out-file={output}",
            str(program),
            str(samples),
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
    parser = _harness.parser(__doc__)
    parser.add_argument("--flags", default="-O2", help="compiler flags of the measured build (default -O2)")
    args = parser.parse_args(argv)
    for tool in ("gcc", "valgrind", "size"):
        if shutil.which(tool) is None:
            print(f"c_cost: {tool} is needed", file=sys.stderr)
            return 2
    flags = args.flags.split()
    samples = 1000 if args.check else SAMPLES
    compiler = _run(["gcc", "--version"]).stdout.splitlines()[0]
    with _harness.section(args, __file__), tempfile.TemporaryDirectory() as name:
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
        print(f"{compiler}, {' '.join(flags)}, x86-64, valgrind callgrind instruction counts (libm included), "
              f"{samples:,} samples:\n")  # fmt: skip
        print("| function | instructions per call |\n| --- | ---: |")
        for function, calls, label in MEASURED:
            count = instructions(program, function, directory, samples)
            if count > 0:  # one of the two coverage paths is not compiled in
                per_call = count / (samples if calls == SAMPLES else calls)
                print(f"| {label.replace('10^5', f'{samples:,}')} | {per_call:,.0f} |")
        state = re.search(r"^state (\d+) bytes", _run([str(program), str(samples)]).stdout, re.MULTILINE)
        print(f"\nRumboOnlineCalibrator state (sizeof, this build): {int(state.group(1)):,} bytes")
        print("\n| module | .text bytes (-O2) | .text bytes (-Os) | .rodata bytes |\n| --- | ---: | ---: | ---: |")
        o2, os_ = code_sizes(["-O2"], directory), code_sizes(["-Os"], directory)
        for module in o2:
            print(f"| {module} | {o2[module][0]:,} | {os_[module][0]:,} | {os_[module][1]:,} |")
        total = [sum(sizes[module][i] for module in sizes) for sizes, i in ((o2, 0), (os_, 0), (os_, 1))]
        print(f"| total | {total[0]:,} | {total[1]:,} | {total[2]:,} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
