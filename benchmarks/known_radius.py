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

Run: ``.venv/bin/python benchmarks/known_radius.py [--seeds N]``.
"""

from __future__ import annotations

import argparse
import collections

import numpy as np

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


def table(case: str, seeds: int, magnetometer: Magnetometer, radius: float, auto: bool) -> None:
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
        if auto:
            chosen[choose_method(recording.magnetometer, known_radius=radius).label] += 1
    print(f"\n{case}: radius fixed at {radius:.3f} uT (true geometric-mean radius {true_radius(magnetometer):.3f} uT)")
    print(f"  {'fit':26s} {'RMS offset error [uT]':>22s} {'refused':>8s}")
    for name in fits(radius):
        values = errors[name]
        rms = f"{np.sqrt(np.mean(np.square(values))):.3f}" if values else "-"
        print(f"  {name:26s} {rms:>22s} {refused[name]:>5d}/{seeds}")
    if auto:
        print("  --method auto chose: " + ", ".join(f"{label} ({count}/{seeds})" for label, count in chosen.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    print(f"{SAMPLES} samples in uT, 0.3 uT noise, field {FIELD_UT:.2f} uT; {args.seeds} seeds")
    exact = sensor()
    for case in ("vehicle", "sphere"):
        table(case, args.seeds, exact, true_radius(exact), auto=True)
    for gain_error in (0.01, 0.03):
        off = sensor(gain_error)
        print(f"\n--- gains {gain_error:.0%} high, radius fixed at the WMM magnitude itself ---", end="")
        for case in ("vehicle", "sphere"):
            table(case, args.seeds, off, FIELD_UT, auto=True)


if __name__ == "__main__":
    main()
