"""The radius fixed from the World Magnetic Model, on a vehicle sweep and on a whole sphere.

A magnetometer logging in µT (hard iron (12, -30, 8) µT, per-axis gains 1.04, 0.97,
0.991 with a 1° skew, 0.3 µT noise) in Montevideo's 23.06 µT field, 3000 samples, either

- **vehicle**: tilted at most ±30° from level, every heading (a car, a boat, a drone), or
- **sphere**: every orientation (a hand-turned board).

For each case and seed the script fits the free ellipsoid (algebraic, and geometrically
refined), the free sphere, and the sphere and ellipsoid with the radius fixed at the
sensor's true geometric-mean radius (the WMM magnitude times the gains' geometric mean,
which a real sensor's datasheet gain puts within its tolerance), and prints the RMS over
seeds of the hard-iron offset error against the simulator's truth, how many fits were
refused, and what ``--method auto`` chose with the magnitude known.

A second table fixes the radius at the WMM magnitude itself (23.06 µT) when the sensor's
gains are off by a given share, to show what a gain error costs.

Run: ``.venv/bin/python benchmarks/known_radius.py [--seeds N]`` (``--check``: 2 seeds; ``--write``: 20 seeds,
into BENCHMARKS.md).
"""

from __future__ import annotations

import collections
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo.errors import RumboError
from rumbo.fit import make_calibrator
from rumbo.fit.select import choose_method
from rumbo.sim import MONTEVIDEO_2012_FIELD_NED_UT, Magnetometer, simulate_recording

SAMPLES = 3000
FIELD_UT = float(np.linalg.norm(MONTEVIDEO_2012_FIELD_NED_UT))


def sensor(gain_error: float = 0.0) -> Magnetometer:
    """The simulated magnetometer; ``gain_error`` scales all three gains (0.02: 2 % high)."""
    return Magnetometer(
        hard_iron=[12.0, -30.0, 8.0],
        scale=np.array([1.04, 0.97, 0.991]) * (1.0 + gain_error),
        nonorthogonality_deg=[1.0, 0.0, 0.0],
        noise=0.3,
    )


def true_radius(magnetometer: Magnetometer) -> float:
    return FIELD_UT * abs(np.linalg.det(magnetometer.distortion)) ** (1.0 / 3.0)


def fits(radius: float) -> dict[str, tuple[str, dict]]:
    return {
        "free ellipsoid": ("ellipsoid", {}),
        "free Li–Griffiths": ("ellipsoid", {"estimator": "li-griffiths"}),
        "free Li–Griffiths, refined": ("ellipsoid", {"estimator": "li-griffiths", "refine": True}),
        "free sphere": ("sphere", {}),
        "sphere, radius fixed": ("sphere", {"known_radius": radius}),
        "ellipsoid, radius fixed": ("ellipsoid", {"known_radius": radius}),
    }


def offset_error(method: str, settings: dict, samples: np.ndarray, truth: np.ndarray) -> float | None:
    try:
        fit = make_calibrator(method, raw_units="uT", **settings).fit(samples)
    except RumboError:
        return None
    return float(np.linalg.norm(fit.calibration_.hard_iron_offset - truth))


def column(case: str, seeds: int, magnetometer: Magnetometer, radius: float) -> dict[str, str]:
    """One column of the table: each fit's RMS offset error (and refusals), and what auto chose."""
    errors: dict[str, list[float]] = collections.defaultdict(list)
    refused: collections.Counter = collections.Counter()
    chosen: collections.Counter = collections.Counter()
    for seed in range(seeds):
        recording = simulate_recording(magnetometer, n=SAMPLES, attitude=case, max_tilt_deg=30.0, seed=seed)
        truth = recording.truth.hard_iron_offset
        for name, (method, settings) in fits(radius).items():
            error = offset_error(method, settings, recording.magnetometer, truth)
            if error is None:
                refused[name] += 1
            else:
                errors[name].append(error)
        chosen[choose_method(recording.magnetometer, known_radius=radius).label] += 1
    cells = {}
    for name in fits(radius):
        values = errors[name]
        rms = f"{np.sqrt(np.mean(np.square(values))):.3f} µT" if values else "—"
        cells[name] = rms + (f", refused {refused[name]}/{seeds}" if refused[name] else "")
    cells["`--method auto` chose"] = ", ".join(f"{label} {count}/{seeds}" for label, count in chosen.most_common())
    return cells


def main() -> None:
    parser = _harness.parser(__doc__)
    parser.add_argument("--seeds", type=int, help="seeds (default 20; 2 with --check)")
    args = parser.parse_args()
    seeds = args.seeds or (2 if args.check else 20)
    with _harness.section(args, __file__, packages=("scipy",)):
        exact = sensor()
        columns = {
            "vehicle": column("vehicle", seeds, exact, true_radius(exact)),
            "sphere": column("sphere", seeds, exact, true_radius(exact)),
        }
        for gain_error in (0.01, 0.03):
            columns[f"vehicle, gains +{gain_error:.0%}"] = column("vehicle", seeds, sensor(gain_error), FIELD_UT)
        print(f"{SAMPLES} samples in µT, 0.3 µT noise, field {FIELD_UT:.2f} µT; RMS of the offset error over {seeds} "
              "seeds. The radius is fixed at the sensor's true geometric-mean radius, or (gains columns) at the WMM "
              "magnitude itself while the sensor's three gains are high by that share.\n")  # fmt: skip
        print("| fit | " + " | ".join(columns) + " |")
        print("| --- | " + " | ".join("---" for _ in columns) + " |")
        for name in next(iter(columns.values())):
            print(f"| {name} | " + " | ".join(cells[name] for cells in columns.values()) + " |")


if __name__ == "__main__":
    main()
