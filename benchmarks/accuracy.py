"""The accuracy matrix (issue 13): estimators side by side on simulated logs with known truth.

    python benchmarks/accuracy.py                # the whole matrix, 20 seeds (about 5 minutes here)
    python benchmarks/accuracy.py --seeds 4      # a quick look
    python benchmarks/accuracy.py --target       # the vehicle target: ±30°, 1 %, 5000 samples, 100 seeds
    python benchmarks/accuracy.py --sqrt-n       # whole-sphere radial error from 10³ to 10⁶ samples
    python benchmarks/accuracy.py --write        # all three at full size into BENCHMARKS.md (about 5 minutes)
    python benchmarks/accuracy.py --check        # all three at the smallest size (1 seed), nothing written

Coverage (whole sphere; vehicle ±30°; rover ±10°; a missing 60° cap) × noise (0.3, 1, 3 % of
the field per axis) × N (300, 3 000, 30 000), five distortions (rumbo.sim.cases) in turn.
Metrics, per case: the offset error in % of the field; the radial error (RMS of |c| − 1 over
the whole sphere of noise-free true field directions); the in-envelope direction error (the
log's own noise-free samples calibrated, compared with their true body-frame directions after
the best rotation — an ellipsoid cannot see the rotation — RMS in degrees). A failed fit
counts as an infinite error. Estimators:

- rumbo (als): the default, adjusted least squares (rumbo.fit.als);
- rumbo li-griffiths: ``EllipsoidCalibrator(estimator="li-griffiths")`` (centred Li–Griffiths);
- textbook Li–Griffiths: on the raw samples, as most ports write it;
- centred unit-norm: the smallest eigenvector of the centred scatter (|p| = 1);
- geometric: Li–Griffiths refined on the radial residual (``--refine``);
- rumbo (als), radius known: the radius held at the true field's (``--fix-radius``);
- magcal 1.0.1 and circuitpython-mag-cal (PyPI), when installed (``make bench``).
"""

from __future__ import annotations

import itertools
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402
from suite import li_griffiths, peer_fits  # noqa: E402

from rumbo.errors import RumboError  # noqa: E402
from rumbo.fit import EllipsoidCalibrator  # noqa: E402
from rumbo.fit.moments import DesignMoments  # noqa: E402
from rumbo.sim.cases import COVERAGES, DISTORTIONS, Case, make_case, symmetric_root  # noqa: E402

NOISES = (0.3, 1.0, 3.0)
SIZES = (300, 3000, 30000)
#: Directions of the whole sphere, for the radial error (a Fibonacci lattice).
_I = np.arange(2000) + 0.5
_Z = 1.0 - 2.0 * _I / 2000
SPHERE = np.column_stack(
    [np.sqrt(1 - _Z**2) * np.cos(np.pi * (1 + 5**0.5) * _I), np.sqrt(1 - _Z**2) * np.sin(np.pi * (1 + 5**0.5) * _I), _Z]
)

Fit = Callable[[Case], tuple[np.ndarray, np.ndarray]]  # (centre, K with calibrated = K (x - centre))


def _calibrator(**settings) -> Fit:
    def fit(case: Case) -> tuple[np.ndarray, np.ndarray]:
        calibrator = EllipsoidCalibrator(**settings)
        if "known_radius" in settings:
            calibrator.known_radius = case.radius
        result = calibrator.fit(case.samples)
        return result.centre_, symmetric_root(result.shape_matrix_)

    return fit


def _unit_norm(case: Case) -> tuple[np.ndarray, np.ndarray]:
    moments = DesignMoments.from_samples(case.samples).centred()
    p = np.linalg.eigh(moments.scatter)[1][:, 0]
    a, b, c, f, g, h = p[:6]
    quadratic = np.array([[a, h, g], [h, b, f], [g, f, c]])
    centre = -np.linalg.solve(quadratic, p[6:9])
    shape = quadratic / (centre @ quadratic @ centre - p[9])
    if np.linalg.eigvalsh(shape)[0] <= 0:
        raise ValueError("not an ellipsoid")
    return moments.shift + moments.scale * centre, symmetric_root(shape / moments.scale**2)


def estimators() -> dict[str, Fit]:
    fits: dict[str, Fit] = {
        "rumbo (als)": _calibrator(),
        "rumbo li-griffiths": _calibrator(estimator="li-griffiths"),
        "textbook Li–Griffiths": lambda case: li_griffiths(case.samples),
        "centred unit-norm": _unit_norm,
        "geometric (--refine)": _calibrator(estimator="li-griffiths", refine=True),
        "rumbo (als), radius known": _calibrator(known_radius=1.0),
    }
    peers, _ = peer_fits()
    fits.update({name: (lambda case, peer=peer: peer(case.samples)) for name, peer in peers.items()})
    return fits


def metrics(case: Case, centre: np.ndarray, matrix: np.ndarray) -> tuple[float, float, float]:
    """(offset error % of the field, whole-sphere radial error, in-envelope direction error °)."""
    offset = 100.0 * float(np.linalg.norm(centre - case.offset)) / case.radius
    scale = case.radius * np.linalg.det(matrix) ** (1.0 / 3.0)  # peers normalise differently
    raw = SPHERE @ np.linalg.inv(symmetric_root(case.shape)).T + case.offset
    radial = float(np.sqrt(np.mean((np.linalg.norm((raw - centre) @ matrix.T, axis=1) / scale - 1.0) ** 2)))
    d = (case.clean - centre) @ matrix.T
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    u, _, vt = np.linalg.svd(case.directions.T @ d)
    rotation = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt
    turned = d @ rotation.T
    cross = np.linalg.norm(np.cross(turned, case.directions), axis=1)
    angle = np.arctan2(cross, np.einsum("ij,ij->i", turned, case.directions))
    return offset, radial, float(np.degrees(np.sqrt(np.mean(angle**2))))


def run(cells, seeds: int, fits: dict[str, Fit]) -> dict:
    """``{(coverage, noise, n): {estimator: array (seeds, 3)}}``."""
    names = list(DISTORTIONS)
    results = {}
    for coverage, noise, n in cells:
        table = {name: np.full((seeds, 3), np.inf) for name in fits}
        for seed in range(seeds):
            case = make_case(names[seed % len(names)], coverage, noise, n, seed=seed)
            for name, fit in fits.items():
                try:
                    with np.errstate(all="ignore"):
                        table[name][seed] = metrics(case, *fit(case))
                except (RumboError, ValueError, np.linalg.LinAlgError, ArithmeticError):
                    pass
        results[coverage, noise, n] = table
        print(f"  {coverage}, {noise:g} %, N = {n}: done", file=sys.stderr, flush=True)
    return results


def _median(values: np.ndarray) -> str:
    value = float(np.median(values))
    return "fails" if not np.isfinite(value) else f"{value:.3g}"


def matrix_tables(results: dict, fits: dict[str, Fit]) -> None:
    print("| coverage | noise | N | " + " | ".join(fits) + " |")
    print("| --- | ---: | ---: | " + " | ".join("---:" for _ in fits) + " |")
    for (coverage, noise, n), table in results.items():
        cells = [f"{_median(table[name][:, 0])} / {_median(table[name][:, 2])}" for name in fits]
        print(f"| {coverage} | {noise:g} % | {n} | " + " | ".join(cells) + " |")
    print("\nEach cell: median offset error (% of the field) / median in-envelope direction error (°).")


def target(seeds: int, fits: dict[str, Fit]) -> None:
    results = run([("vehicle ±30°", 1.0, 5000)], seeds, fits)[("vehicle ±30°", 1.0, 5000)]
    print("| estimator | median offset % | 90th pct offset % | median direction ° | median radial | failures |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name, values in results.items():
        failures = int(np.count_nonzero(~np.isfinite(values[:, 0])))
        print(
            f"| {name} | {_median(values[:, 0])} | {np.quantile(values[:, 0], 0.9):.3g} | {_median(values[:, 2])} "
            f"| {_median(values[:, 1])} | {failures} |"
        )


def sqrt_n(seeds: int, sizes: tuple[int, ...] = (1000, 10_000, 100_000, 1_000_000)) -> None:
    fits = {"rumbo (als)": _calibrator(), "rumbo li-griffiths": _calibrator(estimator="li-griffiths")}
    print("| N | " + " | ".join(f"{name} median radial" for name in fits) + " | als × √(N / 1000) |")
    print("| ---: | " + " | ".join("---:" for _ in fits) + " | ---: |")
    for n in sizes:
        table = run([("whole sphere", 1.0, n)], seeds, fits)[("whole sphere", 1.0, n)]
        als = float(np.median(table["rumbo (als)"][:, 1]))
        cells = " | ".join(f"{np.median(table[name][:, 1]):.2e}" for name in fits)
        print(f"| {n:.0e} | {cells} | {als * np.sqrt(n / 1000):.2e} |")


def main(argv: list[str] | None = None) -> None:
    parser = _harness.parser(__doc__)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--target", action="store_true", help="the vehicle target (100 seeds unless --seeds)")
    parser.add_argument("--sqrt-n", action="store_true", help="whole-sphere radial error from 1e3 to 1e6 samples")
    args = parser.parse_args(argv)
    fits = estimators()
    if args.check:  # one cell per coverage and noise at the smallest N, one seed; every estimator
        with _harness.section(args, __file__):
            matrix_tables(run(list(itertools.product(COVERAGES, NOISES, SIZES[:1])), 1, fits), fits)
            target(1, fits)
            sqrt_n(1, sizes=(1000, 10_000))
        return
    if args.write or not (args.target or args.sqrt_n):
        with _harness.section(args, __file__, packages=("scipy", "magcal", "circuitpython-mag-cal")):
            print(f"**The matrix**, {args.seeds} seeds × 5 distortions per cell "
                  "(median offset error % / median direction error °):\n")  # fmt: skip
            matrix_tables(run(list(itertools.product(COVERAGES, NOISES, SIZES)), args.seeds, fits), fits)
            if args.write:
                print("\n**The vehicle target** (every heading, tilt ≤ 30°, 1 % noise, N = 5000; 100 seeds):\n")
                target(100, fits)
                print("\n**1/√N on the whole sphere** (1 % noise, 5 seeds, radial error over the whole sphere):\n")
                sqrt_n(5)
    elif args.target:
        target(args.seeds if args.seeds != 20 else 100, fits)
    else:
        sqrt_n(args.seeds if args.seeds != 20 else 5)


if __name__ == "__main__":
    main()
