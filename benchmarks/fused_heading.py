"""Heading in motion on BROAD's six trials: fused (VQF, Fusion) and per-sample, with BROAD's own
magnetometer and with rumbo's calibrations of it.

For each trial in ``../shared/data/broad`` it fits rumbo's ``--method auto`` calibration (what
``rumbo fit TRIAL --method auto`` writes), a sphere and an ellipsoid, and for trials 32 and 33
(a magnet attached to the board from about 40 s to 95 s) also ``--method auto`` on the magnet part
alone. Each field — BROAD's as recorded (already factory-calibrated) and each calibration of
it — goes through ``vqf`` (offlineVQF), ``fusion`` (x-io's Fusion AHRS) and ``none`` (the
per-sample heading), and the estimate is measured against the optical reference with BROAD's
errors (:func:`rumbo.assess.orientation_errors.orientation_errors`: heading error
2·atan|z/w|, inclination 2·acos√(w² + z²) of q_est ⊗ q_ref⁻¹, RMS over every sample with a
reference, the constant heading offset of the trial removed). For 32 and 33 the heading RMS is
also split into the magnet part and the rest (the magnet part: where the 4 s running median of
| |m| − 43.9 µT | exceeds 3 µT).

A calibration rumbo refuses (ALS finds trial 32's whole recording a hyperboloid) is a row saying so.

Run: ``.venv/bin/python benchmarks/fused_heading.py`` (about five minutes on two cores; ``RUMBO_SHARED_DATA``
names the data folder when it is not ``../shared/data``; the script fails without it). ``--check``: trials 02
and 32, every 8th sample; ``--write``: every trial and sample, into BENCHMARKS.md.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
from scipy.ndimage import median_filter

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo.assess.orientation_errors import orientation_errors
from rumbo.errors import RumboError
from rumbo.io import read_log
from rumbo.model import Calibration
from rumbo.orientation.level_frame import DegenerateSampleWarning
from rumbo.pipeline import Settings, calibrate
from rumbo.pipeline.orient import log_estimate

TRIALS = (
    "02_undisturbed_slow_rotation_B",
    "05_undisturbed_slow_rotation_with_breaks_B",
    "07_undisturbed_fast_rotation_B",
    "31_disturbed_stationary_magnet_D",
    "32_disturbed_attached_magnet_1cm",
    "33_disturbed_attached_magnet_2cm",
)
ATTACHED = ("32_disturbed_attached_magnet_1cm", "33_disturbed_attached_magnet_2cm")
FILTERS = ("vqf", "fusion", "none")
UNDISTURBED_FIELD_UT = 43.9  # BROAD's |m| on the undisturbed trials (median)


def magnet_part(magnetometer: np.ndarray, rate_hz: float) -> np.ndarray:
    deviation = np.abs(np.linalg.norm(magnetometer, axis=1) - UNDISTURBED_FIELD_UT)
    return median_filter(deviation, size=int(4 * rate_hz)) > 3.0


def rms(heading_error_deg: np.ndarray, mask: np.ndarray) -> float:
    values = heading_error_deg[mask & np.isfinite(heading_error_deg)]
    return float(np.sqrt(np.mean(values**2)))


def _fit(log, method: str) -> Calibration | str:
    """The calibration, or why rumbo refused it."""
    try:
        return calibrate(log, Settings(method=method)).calibration
    except RumboError as refused:
        return f"refused: {str(refused).split(':')[0]}"


def _model(found: Calibration | str) -> str:
    return found.method.split("/")[0] if isinstance(found, Calibration) else "refused"


def calibrations(log, magnet: np.ndarray | None) -> dict[str, Calibration | str]:
    found: dict[str, Calibration | str] = {
        "BROAD's (as recorded)": Calibration(np.zeros(3), np.eye(3), raw_units="uT", units="uT")
    }
    for name, method in (("rumbo auto", "auto"), ("sphere", "sphere"), ("ellipsoid", "ellipsoid")):
        result = _fit(log, method)
        found[f"rumbo auto ({_model(result)})" if method == "auto" else name] = result
    if magnet is not None:
        result = _fit(log.rows(magnet), "auto")
        found[f"auto on the magnet part ({_model(result)})"] = result
    return found


def main() -> None:
    args = _harness.parser(__doc__).parse_args()
    broad = _harness.shared_data("broad")
    trials = (TRIALS[0], ATTACHED[0]) if args.check else TRIALS
    every = 8 if args.check else 1
    with _harness.section(args, __file__, packages=("vqf", "imufusion", "scipy")):
        print(f"Heading / inclination RMS (degrees) against BROAD's optical reference, sample step {every} (1: every sample), "
              "each row's constant heading offset removed; `none` is the per-sample (unfused) heading.\n")  # fmt: skip
        print("| trial | field | vqf | fusion | none |")
        print("| --- | --- | --- | --- | --- |")
        split_rows = []
        for trial in trials:
            log = read_log(broad / f"{trial}.hdf5")
            log = log.rows(slice(None, None, every)) if every > 1 else log
            reference = log.reference_attitude
            rate = 1.0 / float(np.median(np.diff(log.time)))
            magnet = magnet_part(log.magnetometer, rate) if trial in ATTACHED else None
            for label, calibration in calibrations(log, magnet).items():
                if isinstance(calibration, str):
                    print(f"| {trial[:2]} | {label} | {calibration} | | |", flush=True)
                    continue
                cells = []
                for method in FILTERS:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", DegenerateSampleWarning)
                        estimate = log_estimate(log, calibration.apply(log.magnetometer), method=method)
                    errors = orientation_errors(estimate.quaternion, reference)
                    cells.append(f"{errors.heading_rms_deg:.2f} / {errors.inclination_rms_deg:.2f}")
                    if magnet is not None:
                        heading = errors.heading_error_deg
                        split_rows.append((trial[:2], label, method, rms(heading, magnet), rms(heading, ~magnet)))
                print(f"| {trial[:2]} | {label} | " + " | ".join(cells) + " |", flush=True)
        print("\nHeading RMS on the attached-magnet trials by part (degrees; offset of the whole trial removed):\n")
        print("| trial | field | filter | magnet part | rest |")
        print("| --- | --- | --- | --- | --- |")
        for trial, label, method, inside, outside in split_rows:
            print(f"| {trial} | {label} | {method} | {inside:.2f} | {outside:.2f} |")


if __name__ == "__main__":
    main()
