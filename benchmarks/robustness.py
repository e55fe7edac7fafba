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

It also fits BROAD's trials 02, 32 and 33 in ``../shared/data/broad`` (required; a real
magnet on the board for about a third of the recording; the sensor is factory-calibrated,
so the undisturbed trials' offsets of under 1 µT are the reference) with the plain and
robust ellipsoid and sphere, and with ``--method auto``; a fit rumbo refuses (ALS finds trial 32 a
hyperboloid) is shown as refused, with the reason.

Run: ``.venv/bin/python benchmarks/robustness.py [--seeds N]`` (``--check``: 2 seeds, every 64th BROAD
sample; ``--write``: 20 seeds, every 4th sample, into BENCHMARKS.md).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo.errors import RumboError  # noqa: E402
from rumbo.fit import EllipsoidCalibrator, make_calibrator  # noqa: E402
from rumbo.fit.select import choose_method  # noqa: E402
from rumbo.sim import SEED_MAGNETOMETER, simulate_recording  # noqa: E402
from rumbo.sim.faults import near_magnet, segment  # noqa: E402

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


def simulated(seeds: int) -> None:
    print(f"{SAMPLES} samples of SEED_MAGNETOMETER (212 counts field, 2 counts noise), {FRACTION:.0%} of them with the "
          f"field {DISTORTION:.0%} stronger; RMS of the hard-iron offset error over {seeds} seeds (× the clean fit's), "
          "share of samples rejected, time per fit.\n")  # fmt: skip
    columns = {}
    for case in ("scattered", "segment"):
        errors: dict[str, list[float]] = {"clean": []}
        rejected: dict[str, list[float]] = {}
        seconds: dict[str, float] = {}
        for seed in range(seeds):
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
        cells = {}
        for name, value in rms.items():
            cell = f"{value:.3f} counts ({value / rms['clean']:.2f}×)"
            if name in rejected:
                cell += f", {np.mean(rejected[name]):.1%} rejected, {1e3 * seconds[name] / seeds:.1f} ms"
            cells[name] = cell
        columns[case] = cells
    print("| fit | scattered through a full sweep | one segment of a tumbled log |\n| --- | --- | --- |")
    for name in columns["scattered"]:
        label = "clean log, plain fit" if name == "clean" else f"disturbed, {name}"
        print(f"| {label} | {columns['scattered'][name]} | {columns['segment'][name]} |")


def main() -> None:
    parser = _harness.parser(__doc__)
    parser.add_argument("--seeds", type=int, help="seeds (default 20; 2 with --check)")
    args = parser.parse_args()
    data = _harness.shared_data("broad")
    with _harness.section(args, __file__, packages=("scipy",)):
        simulated(args.seeds or (2 if args.check else 20))
        broad(data, 64 if args.check else 4)


TRIALS = ("02_undisturbed_slow_rotation_B", "32_disturbed_attached_magnet_1cm", "33_disturbed_attached_magnet_2cm")


def _offset(method: str, robust: str | None, samples: np.ndarray) -> str:
    try:
        fit = make_calibrator(method, robust=robust, raw_units="uT").fit(samples)
    except RumboError as refused:
        return f"refused ({type(refused).__name__})"
    return f"{np.linalg.norm(fit.calibration_.hard_iron_offset):.2f}"


def broad(folder: Path, every: int) -> None:
    import h5py

    print(f"\nBROAD (real logs, factory-calibrated sensor; |offset| in µT, every {every}th sample; the undisturbed "
          "trial 02 gives the reference):\n")  # fmt: skip
    print("| trial | ellipsoid | robust ellipsoid | sphere | robust sphere | auto + robust |")
    print("| --- | --- | --- | --- | --- | --- |")
    for trial in TRIALS:
        with h5py.File(folder / f"{trial}.hdf5", "r") as f:
            samples = f["imu_mag"][::every]
        row = [
            _offset(method, robust, samples)
            for method, robust in (
                ("ellipsoid", None),
                ("ellipsoid", "biweight"),
                ("sphere", None),
                ("sphere", "biweight"),
            )
        ]
        choice = choose_method(samples, robust="biweight")
        row.append(f"{_offset(choice.method, 'biweight', samples)} ({choice.method})")
        print(f"| {trial} | " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
