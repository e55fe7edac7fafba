"""Accuracy of the C library's float online calibrator: adjusted least squares against Li–Griffiths.

Builds ``c/examples/OnlineCalibration.c`` with the library (gcc, -O2, the strict warnings;
the buffered path of SIMD hosts) and feeds it simulated samples, as a firmware would, one
at a time. A magnetometer in µT (hard iron (12, −30, 7.5), gains 1.1/0.95/1.02, skews 2°,
−1°, 1.5°) in Montevideo's 23.06 µT field, white noise of a given share of the field, at
attitudes uniform over the sphere, tilted at most ±30° from level with every heading (a
vehicle) or ±10° (a rover).

Two tables:

1. **Offset error against the truth**, RMS over seeds in shares of the field, of the C
   calibrator's ``Solve`` (adjusted least squares) and ``SolveLiGriffiths``, beside
   Python's float64 fits of the same float32 samples (``EllipsoidCalibrator``, both
   estimators).
2. **The float limit**: the largest difference between the C ``Solve`` and Python's
   float64 ALS fit of the same samples, in units of the offset's own standard error (the
   first-order covariance of ``rumbo.fit.als.parameter_covariance``), the scale on which
   a numerical error starts to matter; and the same for the noise estimate is not
   available from C (Solve returns the calibration only).

Run: ``.venv/bin/python benchmarks/c_accuracy.py [--seeds N] [--quick]`` (``--check``: one seed, 3 000
samples, 1 % noise; ``--write``: the full run into BENCHMARKS.md).
"""

from __future__ import annotations

import json
import pathlib
import shutil
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo.errors import RumboError
from rumbo.fit import EllipsoidCalibrator
from rumbo.fit.als import fit_als, parameter_covariance
from rumbo.fit.moments import DesignMoments
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, Magnetometer, simulate_recording

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIELD_UT = float(np.linalg.norm(MONTEVIDEO_2012_FIELD_NED_UT))
HARD_IRON = np.array([12.0, -30.0, 7.5])
COVERAGES = {"sphere": ("sphere", 180.0), "vehicle ±30°": ("vehicle", 30.0), "rover ±10°": ("vehicle", 10.0)}
# The strict warnings of c/strict-warnings.txt (one flag a line), as the library is built everywhere.
FLAGS = [
    "-std=c99",
    "-O2",
    *(line.strip() for line in (ROOT / "c" / "strict-warnings.txt").read_text().splitlines() if line.startswith("-")),
]


def _compiler() -> str:
    found = subprocess.run(["gcc", "--version"], capture_output=True, text=True, check=False).stdout.splitlines()
    return f"Compiler: {found[0] if found else 'gcc'}, {' '.join(FLAGS[:2])} and c/strict-warnings.txt."


def build(directory: pathlib.Path) -> pathlib.Path:
    program = directory / "OnlineCalibration"
    library = sorted((ROOT / "c" / "Rumbo").glob("*.c"))
    command = ["gcc", *FLAGS, "-o", str(program), str(ROOT / "c" / "examples" / "OnlineCalibration.c")]
    subprocess.run([*command, *map(str, library), "-lm"], check=True, capture_output=True, text=True)
    return program


def samples(coverage: str, noise_share: float, n: int, seed: int) -> np.ndarray:
    attitude, tilt = COVERAGES[coverage]
    sensor = Magnetometer(
        hard_iron=HARD_IRON,
        scale=[1.1, 0.95, 1.02],
        nonorthogonality_deg=[2.0, -1.0, 1.5],
        noise=noise_share * FIELD_UT,
    )
    recording = simulate_recording(sensor, n=n, attitude=attitude, max_tilt_deg=tilt, seed=seed)
    return recording.magnetometer.astype(np.float32).astype(np.float64)  # what the firmware reads


def c_offset(program: pathlib.Path, x: np.ndarray, estimator: str) -> np.ndarray | None:
    text = "\n".join(f"{a!r} {b!r} {c!r}" for a, b, c in x.tolist())
    arguments = [str(program), "1"] + (["li-griffiths"] if estimator == "li-griffiths" else [])
    completed = subprocess.run(arguments, input=text, capture_output=True, text=True)
    if completed.returncode != 0:
        return None
    return np.array(json.loads(completed.stdout)["hard_iron_offset"])


def python_offset(x: np.ndarray, estimator: str) -> np.ndarray | None:
    try:
        return EllipsoidCalibrator(estimator=estimator).fit(x).calibration_.hard_iron_offset
    except RumboError:
        return None


def rms(errors: list[float]) -> str:
    return f"{np.sqrt(np.mean(np.square(errors))):.2e}" if errors else "—"


def main(argv: list[str] | None = None) -> int:
    parser = _harness.parser(__doc__)
    parser.add_argument("--seeds", type=int, default=5, help="seeds per cell (default 5)")
    parser.add_argument("--quick", action="store_true", help="at most 30 000 samples")
    args = parser.parse_args(argv)
    if shutil.which("gcc") is None:
        print("c_accuracy: gcc is needed", file=sys.stderr)
        return 2
    sizes = (3_000,) if args.check else (3_000, 30_000) if args.quick else (3_000, 30_000, 300_000)
    noises = (0.01,) if args.check else (0.003, 0.01, 0.03)
    if args.check:
        args.seeds = 1
    with _harness.section(args, __file__, note=_compiler()), tempfile.TemporaryDirectory() as name:
        program = build(pathlib.Path(name))
        accuracy = []
        limits = []
        for coverage in COVERAGES:
            for noise in noises:
                for n in sizes:
                    errors = {key: [] for key in ("c-als", "c-lg", "py-als", "py-lg")}
                    refused = {key: 0 for key in errors}
                    worst = 0.0
                    for seed in range(args.seeds):
                        x = samples(coverage, noise, n, 1000 * seed + n % 997)
                        offsets = {
                            "c-als": c_offset(program, x, "als"),
                            "c-lg": c_offset(program, x, "li-griffiths"),
                            "py-als": python_offset(x, "als"),
                            "py-lg": python_offset(x, "li-griffiths"),
                        }
                        for key, offset in offsets.items():
                            if offset is None:
                                refused[key] += 1
                            else:
                                errors[key].append(float(np.linalg.norm(offset - HARD_IRON)) / FIELD_UT)
                        if offsets["c-als"] is not None and offsets["py-als"] is not None:
                            _, covariance = parameter_covariance(fit_als(DesignMoments.from_samples(x)))
                            std = np.sqrt(np.diag(covariance)[:3])
                            worst = max(worst, float(np.max(np.abs(offsets["c-als"] - offsets["py-als"]) / std)))
                    cells = [
                        rms(errors[key]) + (f" ({refused[key]} refused)" if refused[key] else "") for key in errors
                    ]
                    accuracy.append(f"| {coverage} | {100 * noise:g} | {n:,} | " + " | ".join(cells) + " |")
                    limits.append(f"| {coverage} | {100 * noise:g} | {n:,} | {worst:.2g} |")
                    print(accuracy[-1], limits[-1], sep="   ", file=sys.stderr, flush=True)
    print(f"Offset error against the truth, RMS over {args.seeds} seeds, share of the field\n")
    print(
        "| coverage | noise [% of field] | N | C Solve (ALS) | C SolveLiGriffiths | Python ALS | Python Li–Griffiths |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    print("\n".join(accuracy))
    print("\nC Solve against Python's float64 ALS on the same samples: largest |Δb| / (offset standard error)\n")
    print("| coverage | noise [% of field] | N | max over seeds |\n| --- | ---: | ---: | ---: |")
    print("\n".join(limits))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
