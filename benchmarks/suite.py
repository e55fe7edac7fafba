"""rumbo against its peers and the memory floor, side by side in one process.

1. Ellipsoid fit on 10³…10⁷ simulated samples: rumbo, rumbo's own numpy path (the
   unoptimised fit, no compiled kernel), the textbook numpy Li–Griffiths (the N×10 design
   matrix of the raw samples, ``DᵀD``, the 6×6 eigenproblem: what Magneto's Python ports
   do), PyPI ``magcal`` 1.0.1 (``ellipsoid_fit``) and ``circuitpython-mag-cal``
   (``Sensor.fit_ellipsoid``), and numpy summing the same N×3 array (the memory floor).
   Each method's accuracy on the same data: radial error (RMS of ``|c|/mean|c| - 1`` of
   noise-free readings of a held-out sphere of attitudes, calibrated), hard-iron offset
   error, and heading RMS on held-out vehicle attitudes (tilts up to 30°) against the
   heading the true calibration gives.
2. Tilt-compensated heading on 10⁶ samples: rumbo (compiled kernel and numpy path), numpy
   reading the six input columns once, ``ahrs``' vectorised ``Tilt`` and ``imufusion``'s
   per-sample ``compass``; their RMS against the true heading.
3. ``rumbo fit`` on a 10⁷-row CSV end to end (a subprocess) against pyarrow alone parsing
   the file (a subprocess too), with each one's peak resident memory (``os.wait4``).

Methods are timed round-robin (each round runs every method once, after one untimed warm-up
round), so load on the shared machine falls on all of them alike; every ratio is taken within a
round and reported as the median and range over the rounds (at least 5), times as the median.
Every peer gets the same array (the same simulated samples, float64, N×3, C order), in the same
process, on the same core count.

Run: ``make bench`` (installs ``.[bench]``), or ``python benchmarks/suite.py --help``; ``--check``
runs every section at 10³ samples / 10⁴ rows, 2 rounds; ``--write`` (optionally with ``--only``)
rewrites BENCHMARKS.md's sections ``benchmarks/suite.py#fit``, ``#heading`` and ``#csv``.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo import EllipsoidCalibrator  # noqa: E402
from rumbo import heading as heading_module  # noqa: E402
from rumbo.conventions import wrap_heading  # noqa: E402
from rumbo.fit import accumulate  # noqa: E402
from rumbo.orientation.heading import tilt_compensated  # noqa: E402
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording  # noqa: E402

SENSOR = Magnetometer(hard_iron=(33.0, -120.0, 5.0), scale=(1.0, 1.04, 0.885), gain=9.2, noise=2.0, quantise=True)
#: A peer slower than this (seconds per fit) is not run at the next, 10× larger, size.
PEER_BUDGET_S = 20.0

Fit = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]  # samples -> (centre, K): calibrated = K (x - centre)


# ---- the fits ------------------------------------------------------------------------------


def rumbo_fit(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    calibration = EllipsoidCalibrator().fit(x).calibration_
    return calibration.hard_iron_offset, calibration.soft_iron_matrix


@contextlib.contextmanager
def numpy_path():
    """rumbo without its compiled kernels (as installed without a C compiler)."""
    saved = accumulate._kernels, heading_module._kernels
    accumulate._kernels = heading_module._kernels = None
    try:
        yield
    finally:
        accumulate._kernels, heading_module._kernels = saved


def rumbo_numpy_fit(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with numpy_path():
        return rumbo_fit(x)


def li_griffiths(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Plain Li–Griffiths on the raw samples (no centring), as most ports write it."""
    d = np.column_stack(
        [x[:, 0] ** 2, x[:, 1] ** 2, x[:, 2] ** 2, 2 * x[:, 1] * x[:, 2], 2 * x[:, 0] * x[:, 2], 2 * x[:, 0] * x[:, 1],
         2 * x[:, 0], 2 * x[:, 1], 2 * x[:, 2], np.ones(len(x))]
    )  # fmt: skip
    s = d.T @ d
    s11, s12, s22 = s[:6, :6], s[:6, 6:], s[6:, 6:]
    c = np.array([[-1, 1, 1, 0, 0, 0], [1, -1, 1, 0, 0, 0], [1, 1, -1, 0, 0, 0], [0, 0, 0, -4, 0, 0], [0, 0, 0, 0, -4, 0], [0, 0, 0, 0, 0, -4]], float)  # fmt: skip
    e = np.linalg.inv(c) @ (s11 - s12 @ np.linalg.solve(s22, s12.T))
    w, v = np.linalg.eig(e)
    v1 = np.real(v[:, np.argmax(np.real(w))])
    v2 = -np.linalg.solve(s22, s12.T) @ v1
    a, b, cc, f, g, h = v1
    q = np.array([[a, h, g], [h, b, f], [g, f, cc]])
    centre = -np.linalg.solve(q, v2[:3])
    w, v = np.linalg.eigh(q / (centre @ q @ centre - v2[3]))  # (x - c)' Q (x - c) = c' Q c - d
    return centre, v @ np.diag(np.sqrt(np.abs(w))) @ v.T


def peer_fits() -> tuple[dict[str, Fit], dict[str, str]]:
    """The installed peers' fits, and why any is missing."""
    fits: dict[str, Fit] = {}
    missing: dict[str, str] = {}
    try:
        from magcal import MagnetometerCalibrator

        def magcal_fit(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            params = MagnetometerCalibrator().ellipsoid_fit(x)
            return params["center"], params["transform_matrix"]  # calibrated = T (x - centre)

        fits["magcal 1.0.1"] = magcal_fit
    except ImportError as error:
        missing["magcal"] = f"not installed ({error}); pip install '.[bench]'"
    try:
        from mag_cal.sensor import Sensor

        def mag_cal_fit(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            sensor = Sensor()
            sensor.fit_ellipsoid(x)  # also computes its uniformity score, as its API does
            return sensor.centre, sensor.transform.T  # calibrated = (x - centre) @ transform

        fits["circuitpython-mag-cal"] = mag_cal_fit
    except ImportError as error:
        missing["circuitpython-mag-cal"] = f"not installed ({error}); pip install '.[bench]'"
    return fits, missing


# ---- timing and accuracy -------------------------------------------------------------------


#: Rounds of every timing (ratios: median and range over them); --check sets 2.
ROUNDS = 5


def round_times(functions: dict[str, Callable[[], object]], rounds: int | None = None) -> dict[str, list[float]]:
    """Seconds of each function in each of the rounds, run round-robin after a warm-up round."""
    return _harness.interleaved(functions, ROUNDS if rounds is None else rounds)


def median(values: list[float]) -> float:
    return float(np.median(values))


def ratio(times: dict[str, list[float]], name: str, base: str, scale: float = 1.0, digits: int = 3) -> str:
    """Per-round ratio of ``name`` to ``base``: ``median (min–max)``."""
    values = np.array(_harness.ratios(times, name, base, scale))
    fmt = lambda v: f"{v:.{digits}g}"
    return f"{fmt(np.median(values))} ({fmt(values.min())}–{fmt(values.max())})"


class Truth:
    """Held-out noise-free readings of the simulated sensor, to score a calibration."""

    def __init__(self) -> None:
        clean = Magnetometer(hard_iron=SENSOR.hard_iron, scale=SENSOR.scale, gain=SENSOR.gain)
        sphere = simulate_recording(clean, n=20_000, seed=101)
        vehicle = simulate_recording(clean, n=20_000, attitude="vehicle", seed=102, accelerometer=Accelerometer())
        self.calibration = sphere.truth
        self.sphere_raw = sphere.magnetometer
        self.vehicle_raw, self.gravity = vehicle.magnetometer, vehicle.accelerometer
        self.heading = tilt_compensated(self.gravity, self.calibration.apply(self.vehicle_raw))

    def score(self, centre: np.ndarray, k: np.ndarray) -> tuple[float, float, float]:
        """Radial error [%], offset error [counts], heading RMS [deg]."""
        radius = np.linalg.norm((self.sphere_raw - centre) @ k.T, axis=1)
        radial = 100.0 * float(np.sqrt(np.mean((radius / radius.mean() - 1.0) ** 2)))
        offset = float(np.linalg.norm(centre - self.calibration.hard_iron_offset))
        heading = tilt_compensated(self.gravity, (self.vehicle_raw - centre) @ k.T)
        return radial, offset, rms_degrees(heading - self.heading)


def rms_degrees(difference: np.ndarray) -> float:
    wrapped = (np.asarray(difference) + 180.0) % 360.0 - 180.0
    return float(np.sqrt(np.nanmean(wrapped**2)))


def rounds_for(n: int) -> int:
    return max(ROUNDS, 20 if n <= 10**4 else 7 if n <= 10**5 else ROUNDS)


def milliseconds(seconds: float) -> str:
    return f"{1e3 * seconds:.3g} ms" if seconds < 10 else f"{seconds:.1f} s"


# ---- 1. the fit ----------------------------------------------------------------------------


def fit_section(sizes: list[int], truth: Truth) -> list[tuple[str, str, str]]:
    peers, missing = peer_fits()
    fits: dict[str, Fit] = {"rumbo": rumbo_fit, "rumbo numpy path": rumbo_numpy_fit, "numpy Li–Griffiths": li_griffiths}
    fits.update(peers)
    capped: dict[str, int] = {}
    print("Ellipsoid fit: median time; ÷ rumbo per round, median (min–max) over the rounds; accuracy on the same "
          "data. Every fit gets the same N×3 float64 array.\n")  # fmt: skip
    for name, reason in missing.items():
        print(f"- {name}: skipped, {reason}")
    print("| N | rounds | method | time | ÷ rumbo | radial error [%] | offset error [counts] | heading RMS [°] |")
    print("| ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: |")
    targets: list[tuple[str, str, str]] = []
    for n in sizes:
        x = simulate_recording(SENSOR, n=n, seed=1).magnetometer
        active = {name: fit for name, fit in fits.items() if name not in capped}
        calls = {name: (lambda fit=fit, x=x: fit(x)) for name, fit in active.items()}
        calls["numpy sum"] = lambda x=x: x.sum()
        rounds = rounds_for(n)
        times = round_times(calls, rounds)
        print(f"| {n:.0e} | {rounds} | numpy `x.sum()` (memory floor) | {milliseconds(median(times['numpy sum']))} | "
              f"{ratio(times, 'numpy sum', 'rumbo')} | | | |")  # fmt: skip
        results = {}
        for name, fit in active.items():
            results[name] = fit(x)
            radial, offset, heading = truth.score(*results[name])
            print(f"| {n:.0e} | {rounds} | {name} | {milliseconds(median(times[name]))} | {ratio(times, name, 'rumbo')} | "
                  f"{radial:.4f} | {offset:.4f} | {heading:.4f} |")  # fmt: skip
            if median(times[name]) > PEER_BUDGET_S and name not in ("rumbo", "rumbo numpy path"):
                capped[name] = n
        if n == max(sizes):
            fastest = min((name for name in peers if name in times), key=lambda name: median(times[name]), default=None)
            targets += [
                (f"fit {n:.0e}: rumbo ÷ numpy summing the array", ratio(times, "rumbo", "numpy sum"), "≤ 5 (stretch 2)"),
                (f"fit {n:.0e}: numpy Li–Griffiths ÷ rumbo", ratio(times, "numpy Li–Griffiths", "rumbo"), ""),
                (f"fit {n:.0e}: rumbo numpy path ÷ rumbo", ratio(times, "rumbo numpy path", "rumbo"), ""),
                (f"fit {n:.0e}: offset change vs the numpy path [counts]",
                 f"{float(np.abs(results['rumbo'][0] - results['rumbo numpy path'][0]).max()):.2g}", "equal accuracy"),
                (f"fit {n:.0e}: largest relative change of K vs the numpy path",
                 f"{float(np.abs(results['rumbo'][1] / results['rumbo numpy path'][1] - 1.0).max()):.2g}", "equal accuracy"),
            ]  # fmt: skip
            if fastest is not None:
                targets.append(
                    (f"fit {n:.0e}: fastest peer ({fastest}) ÷ rumbo", ratio(times, fastest, "rumbo"), "≥ 10")
                )
    for name, n in capped.items():
        print(f"\n{name}: took over {PEER_BUDGET_S:g} s at N = {n:.0e}, not run at larger N.")
    return targets


# ---- 2. heading ----------------------------------------------------------------------------


def heading_peers() -> tuple[dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]], dict[str, str]]:
    """Vectorised or per-sample heading of the installed peers, degrees, rumbo's conventions."""
    peers: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {}
    missing: dict[str, str] = {}
    try:
        from ahrs.filters import Tilt

        def ahrs_tilt(a: np.ndarray, m: np.ndarray) -> np.ndarray:
            # ahrs takes the accelerometer as +g when level (rumbo's reads -g)
            return wrap_heading(np.degrees(Tilt(acc=-a, mag=m, representation="angles").angles[:, 2]))

        peers["ahrs `Tilt` (vectorised)"] = ahrs_tilt
    except ImportError as error:
        missing["ahrs"] = f"not installed ({error})"
    try:
        import imufusion

        def fusion_compass(a: np.ndarray, m: np.ndarray) -> np.ndarray:
            ned = imufusion.CONVENTION_NED
            return wrap_heading([imufusion.compass(a[i], m[i], ned) for i in range(len(a))])

        peers["imufusion `compass` (per sample)"] = fusion_compass
    except ImportError as error:
        missing["imufusion"] = f"not installed ({error})"
    return peers, missing


#: Per-sample peers are timed on this many samples and scaled to N (linear in N).
PER_SAMPLE_N = 100_000


def heading_section(n: int) -> dict[str, float]:
    rec = simulate_recording(SENSOR, n=n, attitude="vehicle", seed=7, accelerometer=Accelerometer(noise=0.01))
    a, m = rec.accelerometer, rec.truth.apply(rec.magnetometer)
    true = wrap_heading(
        rec.attitude.as_euler("ZYX", degrees=True)[:, 0] - np.degrees(np.arctan2(*rec.field_ned[[1, 0]]))
    )

    def rumbo_numpy_heading() -> np.ndarray:
        with numpy_path():
            return tilt_compensated(a, m)

    methods = {"rumbo `tilt_compensated`": lambda: tilt_compensated(a, m), "rumbo numpy path": rumbo_numpy_heading}
    peers, missing = heading_peers()
    scale = {}
    for name, peer in peers.items():
        short = "per sample" in name and n > PER_SAMPLE_N
        count = PER_SAMPLE_N if short else n
        methods[name] = lambda peer=peer, count=count: peer(a[:count], m[:count])
        scale[name] = n / count
    rounds = rounds_for(n)
    times = round_times({**methods, "floor": lambda: (a.sum(), m.sum())}, rounds)
    print(f"Tilt-compensated heading, N = {n:.0e} (vehicle attitudes, tilts up to 30°), {rounds} rounds; every method "
          "gets the same float64 arrays.\n")  # fmt: skip
    for name, reason in missing.items():
        print(f"- {name}: skipped, {reason}")
    print("| method | time | ÷ rumbo | RMS vs true heading [°] | RMS vs rumbo [°] |")
    print("| --- | ---: | ---: | ---: | ---: |")
    base = "rumbo `tilt_compensated`"
    print(f"| numpy reading the six input columns once | {milliseconds(median(times['floor']))} | "
          f"{ratio(times, 'floor', base)} | | |")  # fmt: skip
    reference = tilt_compensated(a, m)
    for name, method in methods.items():
        got = method()
        factor = scale.get(name, 1.0)
        note = f" (×{factor:g} from {PER_SAMPLE_N:.0e})" if factor > 1 else ""
        rows = len(got)
        print(f"| {name} | {milliseconds(median(times[name]) * factor)}{note} | {ratio(times, name, base, factor)} | "
              f"{rms_degrees(got - true[:rows]):.4f} | {rms_degrees(got - reference[:rows]):.2e} |")  # fmt: skip
    return [
        (f"heading {n:.0e}: rumbo ÷ reading the six columns", ratio(times, base, "floor"), "≤ 3"),
        (f"heading {n:.0e}: rumbo numpy path ÷ rumbo", ratio(times, "rumbo numpy path", base), ""),
    ]


# ---- 3. rumbo fit on a CSV -----------------------------------------------------------------


def write_csv(path: Path, rows: int) -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv

    rec = simulate_recording(SENSOR, n=rows, seed=3)
    x = rec.magnetometer.astype(np.int64)  # the sensor's integer counts, as a logger writes them
    table = pa.table({"t": np.round(rec.time, 2), "mx": x[:, 0], "my": x[:, 1], "mz": x[:, 2]})
    pacsv.write_csv(table, path)


#: Runs argv[1:] and prints its wall time [s] and peak RSS [kB]. A small launcher: a child
#: forked from this (large) process would inherit its resident-memory high-water mark.
_LAUNCHER = (
    "import resource, subprocess, sys, time; start = time.perf_counter(); "
    "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
    "print(time.perf_counter() - start, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
)


def run_measured(command: list[str]) -> tuple[float, float]:
    """Wall time [s] and peak resident memory [MB] of a subprocess."""
    out = subprocess.run([sys.executable, "-c", _LAUNCHER, *command], check=True, capture_output=True, text=True).stdout
    elapsed, peak_kb = out.split()
    return float(elapsed), float(peak_kb) / 1024.0  # ru_maxrss is in kB on Linux


def csv_section(rows: int, rounds: int | None = None) -> list[tuple[str, str, str]]:
    import pyarrow.csv as pacsv

    from rumbo.fit.accumulate import MomentAccumulator
    from rumbo.io.stream import BACKEND, stream_csv

    rounds = ROUNDS if rounds is None else rounds
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "log.csv"
        write_csv(path, rows)
        size = path.stat().st_size
        commands = {
            "`rumbo fit LOG --json --quiet`": [sys.executable, "-m", "rumbo.cli", "fit", str(path), "--json", "--quiet"],
            "pyarrow `read_csv` alone": [sys.executable, "-c", "import sys, pyarrow.csv; pyarrow.csv.read_csv(sys.argv[1])", str(path)],
            "python `import rumbo.cli` (start-up)": [sys.executable, "-c", "import rumbo.cli"],
        }  # fmt: skip
        for command in commands.values():  # warm-up round: the page cache, the interpreter's bytecode
            run_measured(command)
        measured = {name: [] for name in commands}
        for _ in range(rounds):
            for name, command in commands.items():
                measured[name].append(run_measured(command))
        inside = round_times(
            {
                "stream": lambda: stream_csv([str(path)], summary=MomentAccumulator),
                "arrow": lambda: pacsv.read_csv(path),
            },
            rounds,
        )
    times = {name: [elapsed for elapsed, _ in values] for name, values in measured.items()}
    arrow = "pyarrow `read_csv` alone"
    print(f"`rumbo fit` on a CSV of {rows:.0e} rows (t, mx, my, mz; {size / 2**20:.0f} MiB; streamed with the "
          f"{BACKEND} reader), each command in its own subprocess, {rounds} rounds round-robin after a warm-up "
          "round; peak resident memory from `getrusage(RUSAGE_CHILDREN)` of a small launcher.\n")  # fmt: skip
    print("| command | time (median) | ÷ pyarrow per round | peak RSS [MB], largest |")
    print("| --- | ---: | ---: | ---: |")
    for name, values in measured.items():
        print(f"| {name} | {milliseconds(median(times[name]))} | {ratio(times, name, arrow)} | "
              f"{max(peak for _, peak in values):.0f} |")  # fmt: skip
    print(f"\nIn one process, without start-up: `rumbo.io.stream.stream_csv` (moments of every row and the thinned "
          f"copy) {milliseconds(median(inside['stream']))}, pyarrow `read_csv` {milliseconds(median(inside['arrow']))}: "
          f"{ratio(inside, 'stream', 'arrow')}×.")  # fmt: skip
    rumbo = "`rumbo fit LOG --json --quiet`"
    return [
        (f"rumbo fit CSV {rows:.0e} rows: rumbo ÷ pyarrow", ratio(times, rumbo, arrow), "≤ 1.3"),
        (f"rumbo fit CSV {rows:.0e} rows: peak RSS [MB]", f"{max(peak for _, peak in measured[rumbo]):.0f}", "< 300"),
        ("CSV in one process: stream_csv ÷ pyarrow read_csv", ratio(inside, "stream", "arrow"), ""),
    ]


# ---- the run -------------------------------------------------------------------------------


def targets_table(targets: list[tuple[str, str, str]]) -> None:
    print("\n| measure | median (min–max) | target |\n| --- | ---: | --- |")
    for label, value, goal in targets:
        print(f"| {label} | {value} | {goal} |")


def main(argv: list[str] | None = None) -> None:
    global ROUNDS
    parser = _harness.parser(__doc__)
    parser.add_argument("--max-n", type=float, default=1e7, help="largest fit size (default 1e7)")
    parser.add_argument("--heading-n", type=float, default=1e6, help="heading samples (default 1e6)")
    parser.add_argument("--csv-rows", type=float, default=1e7, help="rows of the CSV for rumbo fit (default 1e7)")
    parser.add_argument("--only", choices=("fit", "heading", "csv"), nargs="+", help="run these sections only")
    args = parser.parse_args(argv)
    if args.check:
        args.max_n, args.heading_n, args.csv_rows, ROUNDS = 1e3, 1e4, 1e4, 2
    run = [part for part in ("fit", "heading", "csv") if part in (args.only or ("fit", "heading", "csv"))]
    packages = ("scipy", "pyarrow", "magcal", "circuitpython-mag-cal", "ahrs", "imufusion")
    note = f"rumbo's compiled kernel: {accumulate.KERNEL}."
    sizes = [10**k for k in range(3, 8) if 10**k <= args.max_n]
    for part in run:
        with _harness.section(args, __file__, part=part, packages=packages, note=note):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # peers' complex-eigenvalue casts; rumbo's notes
                if part == "fit":
                    targets = fit_section(sizes, Truth())
                elif part == "heading":
                    targets = heading_section(int(args.heading_n))
                else:
                    targets = csv_section(int(args.csv_rows))
            targets_table(targets)


if __name__ == "__main__":
    main()
