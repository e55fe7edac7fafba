"""Robust fitting on a log with 10 % of its samples taken near a magnet.

The acceptance case of issue 9: the Earth's field is distorted by 30 % (a stray field of
0.3 |B| along it, as near a magnet or a steel beam) in 10 % of the samples, either

- **scattered**: a random 10 % of a log that covers the whole sphere of orientations, or
- **one segment**: a contiguous 10 % of a hand-tumbled log, so the disturbed samples
  also share a narrow range of orientations (the harder case).

For each case and seed the script fits the clean log, the disturbed log with the plain
fit, with Magneto's 2σ rejection, and with each robust loss, and prints the RMS over
seeds of the hard-iron offset error against the simulator's truth, in counts and as a
ratio to the clean fit's.

When ``../shared/data/broad`` is present it also fits BROAD's trials 32 and 33 (a real
magnet on the board for about a third of the recording; the sensor is factory-calibrated,
so the undisturbed trials' offsets of under 1 µT are the reference) with the plain and
robust ellipsoid and sphere, and with ``--method auto``.

Run: ``.venv/bin/python benchmarks/robustness.py [--seeds N]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from rumbo.fit import EllipsoidCalibrator, make_calibrator
from rumbo.fit.select import choose_method
from rumbo.sim import SEED_MAGNETOMETER, simulate_recording
from rumbo.sim.faults import near_magnet, segment

SAMPLES = 3000
FRACTION = 0.10
DISTORTION = 0.30

FITS = {
    "plain": {},
    "magneto 2-sigma": {"outlier_rejection": "magneto"},
    "robust biweight": {"robust": "biweight"},
    "robust huber": {"robust": "huber"},
    "robust cauchy": {"robust": "cauchy"},
}


def scenario(case: str, seed: int):
    """(clean recording, disturbed recording) for ``case`` "scattered" or "segment"."""
    attitude = "sphere" if case == "scattered" else "tumble"
    clean = simulate_recording(SEED_MAGNETOMETER, n=SAMPLES, attitude=attitude, seed=seed)
    if case == "scattered":
        where = np.random.default_rng(seed + 1000).choice(SAMPLES, int(FRACTION * SAMPLES), replace=False)
    else:
        where = segment(SAMPLES, FRACTION, start=np.random.default_rng(seed + 1000).uniform(0.0, 0.9))
    disturbed = near_magnet(
        clean, SEED_MAGNETOMETER, where=where, disturbance_ned=DISTORTION * clean.field_ned, seed=seed
    )
    return clean, disturbed


def offset_error(settings: dict, samples: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    fit = EllipsoidCalibrator(**settings).fit(samples)
    return float(np.linalg.norm(fit.calibration_.hard_iron_offset - truth)), fit.rejected_fraction_


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    print(
        f"{SAMPLES} samples of SEED_MAGNETOMETER (212 counts field, 2 counts noise); "
        f"{FRACTION:.0%} of them with the field {DISTORTION:.0%} stronger; {args.seeds} seeds"
    )
    for case in ("scattered", "segment"):
        errors: dict[str, list[float]] = {"clean": []}
        rejected: dict[str, list[float]] = {}
        seconds: dict[str, float] = {}
        for seed in range(args.seeds):
            clean, disturbed = scenario(case, seed)
            truth = clean.truth.hard_iron_offset
            errors["clean"].append(offset_error({}, clean.magnetometer, truth)[0])
            for name, settings in FITS.items():
                start = time.perf_counter()
                error, share = offset_error(settings, disturbed.magnetometer, truth)
                seconds[name] = seconds.get(name, 0.0) + time.perf_counter() - start
                errors.setdefault(name, []).append(error)
                rejected.setdefault(name, []).append(share)
        rms = {name: float(np.sqrt(np.mean(np.square(values)))) for name, values in errors.items()}
        print(f"\ncase: {case}")
        print(f"{'fit':18} {'offset error RMS':>17} {'x clean':>8} {'rejected':>9} {'time/fit':>9}")
        for name, value in rms.items():
            share = f"{np.mean(rejected[name]):.1%}" if name in rejected else ""
            cost = f"{1e3 * seconds[name] / args.seeds:.1f} ms" if name in seconds else ""
            print(f"{name:18} {value:14.3f} ct {value / rms['clean']:8.2f} {share:>9} {cost:>9}")


BROAD = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "broad"
TRIALS = ("02_undisturbed_slow_rotation_B", "32_disturbed_attached_magnet_1cm", "33_disturbed_attached_magnet_2cm")


def broad() -> None:
    try:
        import h5py
    except ImportError:
        print("\nBROAD: h5py not installed (pip install h5py); skipped")
        return
    if not BROAD.is_dir():
        print(f"\nBROAD: {BROAD} not found; skipped")
        return
    print("\nBROAD (real logs, µT): |offset| of each fit; the undisturbed trial 02 gives the reference")
    print(f"{'trial':34} {'ellipsoid':>10} {'robust ell.':>12} {'sphere':>8} {'robust sph.':>12} {'auto+robust':>12}")
    for trial in TRIALS:
        with h5py.File(BROAD / f"{trial}.hdf5", "r") as f:
            samples = f["imu_mag"][::4]
        row = []
        for method, robust in (
            ("ellipsoid", None),
            ("ellipsoid", "biweight"),
            ("sphere", None),
            ("sphere", "biweight"),
        ):
            fit = make_calibrator(method, robust=robust, raw_units="uT").fit(samples)
            row.append(f"{np.linalg.norm(fit.calibration_.hard_iron_offset):.2f}")
        choice = choose_method(samples, robust="biweight")
        fit = make_calibrator(choice.method, robust="biweight", raw_units="uT").fit(samples)
        row.append(f"{np.linalg.norm(fit.calibration_.hard_iron_offset):.2f} ({choice.method})")
        print(f"{trial:34} {row[0]:>10} {row[1]:>12} {row[2]:>8} {row[3]:>12} {row[4]:>12}")


if __name__ == "__main__":
    main()
    broad()
