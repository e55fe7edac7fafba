"""Calibration from motion side by side with its peers (issue 29), on simulation with known
truth and on BROAD's six trials (../shared/data/broad).

    python benchmarks/motion_calibration.py            # simulation and BROAD (a few minutes)
    python benchmarks/motion_calibration.py --sim      # simulation only
    python benchmarks/motion_calibration.py --check    # 600 samples, one trial's first 20 000: every path
    python benchmarks/motion_calibration.py --write    # both sections of BENCHMARKS.md

Peers: the identity (the readings as they are), the sphere and the ellipsoid (rumbo's
adjusted least squares), ``--method auto`` and ``--method motion``, and MAGYC (Rodríguez-
Martínez et al., PyPI ``magyc``, the ``bench-motion`` extra in a venv of its own, as it pins numpy<2:
``python -m venv .venv-magyc && .venv-magyc/bin/pip install -e '.[bench-motion]'``),
whose least-squares (MAGYC-LS) and non-linear (MAGYC-NLS, with the gyroscope's bias)
methods also use the gyroscope. MAGYC is given the samples as 3×N: its 1.0.0 reshapes an
N×3 input without transposing it and scrambles the calibrated field it returns, so its
field is computed here from its hard iron and soft iron (``S⁻¹ (m − h)``).

Simulation: the direction error of the calibrated field against the true field in the
IMU's frame (RMS angle, degrees) — what a heading needs; an ellipsoid leaves the field in
the magnetometer's frame, so a mounting shows as a large error. BROAD: the world-frame
heading spread under the optical reference (rumbo.assess.world_field); the oracle column
is issue 29's (K and b fitted with the optical reference). Without MAGYC installed its
columns are left out, and the section says so.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from rumbo.assess.world_field import world_field
from rumbo.errors import RumboError
from rumbo.io import SensorLog, read_log
from rumbo.mounting import orientation_matrix
from rumbo.pipeline import Settings, calibrate
from rumbo.sim import Gyroscope, Magnetometer, simulate_recording

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

ORACLE = {"02": 2.95, "05": 3.00, "07": 9.38, "31": 4.52, "32": 29.70, "33": 29.50}


def _magyc(kind: str):
    try:
        import magyc
    except ImportError:
        return None

    def fit(samples: np.ndarray, gyroscope: np.ndarray, times: np.ndarray) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = getattr(magyc, kind)(samples.T, gyroscope.T, times)
        hard, soft = np.asarray(out[0]).reshape(3), np.asarray(out[1])
        return (samples - hard) @ np.linalg.inv(soft).T

    return fit


def _rumbo(settings: Settings):
    def fit(samples: np.ndarray, gyroscope: np.ndarray, times: np.ndarray) -> np.ndarray:
        log = SensorLog(samples, gyroscope=gyroscope, time=times, magnetometer_units="uT", source="benchmark")
        return calibrate(log, settings).calibration.apply(samples)

    return fit


def methods() -> dict:
    table = {
        "identity (raw)": lambda m, g, t: m,
        "sphere": _rumbo(Settings(method="sphere")),
        "ellipsoid": _rumbo(Settings(method="ellipsoid")),
        "auto": _rumbo(Settings(method="auto")),
        "motion": _rumbo(Settings(method="motion")),
    }
    for label, kind in (("MAGYC-LS", "magyc_ls"), ("MAGYC-NLS", "magyc_nls")):
        fit = _magyc(kind)
        if fit is not None:
            table[label] = fit
    return table


def _cases(n: int = 6000) -> dict:
    soft = [[1.08, 0.05, -0.02], [0.05, 0.93, 0.04], [-0.02, 0.04, 1.0]]
    gyro = Gyroscope(bias=(0.01, -0.02, 0.005), noise=0.002)
    mounted = Rotation.from_matrix(orientation_matrix(10)).as_rotvec(degrees=True)
    cases = {}
    for label, attitude, misalignment in (
        ("tumble, hard and soft iron", "tumble", (0.0, 0.0, 0.0)),
        ("tumble, mounted ROLL_180_YAW_90", "tumble", tuple(mounted)),
        ("vehicle flight (tilts within 30°)", "flight", (0.0, 0.0, 0.0)),
    ):
        sensor = Magnetometer(hard_iron=(12.0, -30.0, 8.0), soft_iron=soft, misalignment_deg=misalignment, noise=0.3)
        cases[label] = simulate_recording(sensor, n=n, attitude=attitude, gyroscope=gyro, seed=3)
    return cases


def _direction_error(calibrated: np.ndarray, truth: np.ndarray) -> float:
    a = calibrated / np.linalg.norm(calibrated, axis=1, keepdims=True)
    b = truth / np.linalg.norm(truth, axis=1, keepdims=True)
    return float(np.degrees(np.sqrt(np.mean(np.arccos(np.clip(np.sum(a * b, axis=1), -1.0, 1.0)) ** 2))))


def simulation(table: dict, n: int = 6000) -> None:
    print("| simulated log | " + " | ".join(table) + " |")
    print("| --- |" + " ---: |" * len(table))
    for label, rec in _cases(n).items():
        truth = rec.truth.apply(rec.magnetometer)
        row = []
        for fit in table.values():
            try:
                row.append(f"{_direction_error(fit(rec.magnetometer, rec.gyroscope, rec.time), truth):.2f}")
            except (RumboError, np.linalg.LinAlgError, ValueError) as error:
                row.append(f"refused ({type(error).__name__})")
        print(f"| {label} | " + " | ".join(row) + " |")


def broad(table: dict, data: Path, check: bool = False) -> None:
    print("| trial | " + " | ".join(table) + " | oracle (issue 29) |")
    print("| --- |" + " ---: |" * (len(table) + 1))
    seconds = dict.fromkeys(table, 0.0)
    trials = sorted(data.glob("*.hdf5"))
    if not trials:
        sys.exit(f"no BROAD trials in {data}")
    for path in trials[:1] if check else trials:
        log = read_log(path)
        if check:
            log = log.rows(slice(0, 20_000))
        row = []
        for label, fit in table.items():
            start = time.perf_counter()
            try:
                field = fit(log.magnetometer, log.gyroscope, log.time)
                row.append(f"{world_field(field, log.reference_attitude).heading_spread_deg:.2f}")
            except (RumboError, np.linalg.LinAlgError, ValueError) as error:
                row.append(f"refused ({type(error).__name__})")
            seconds[label] += time.perf_counter() - start
        print(f"| {path.stem[:2]} | " + " | ".join(row) + f" | {ORACLE.get(path.stem[:2], float('nan')):.2f} |")
    print("\nseconds for the six trials: " + ", ".join(f"{k} {v:.1f}" for k, v in seconds.items()))


def main() -> None:
    options = _harness.parser(__doc__)
    options.add_argument("--sim", action="store_true", help="simulation only")
    args = options.parse_args()
    table = methods()
    missing = (
        ""
        if "MAGYC-LS" in table
        else "MAGYC is not installed here (the bench-motion extra): its columns are left out.\n\n"
    )
    data = None if args.sim else _harness.shared_data("broad")
    with _harness.section(args, __file__, part="simulation", packages=("scipy", "magyc")):
        print(missing, end="")
        simulation(table, 600 if args.check else 6000)
    if data is not None:
        with _harness.section(args, __file__, part="broad", packages=("scipy", "magyc")):
            print(missing, end="")
            broad(table, data, check=args.check)


if __name__ == "__main__":
    main()
