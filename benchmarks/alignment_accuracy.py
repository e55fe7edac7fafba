"""Heading accuracy of alignment: ellipsoid alone, ellipsoid + gravity, known poses.

The acceptance run of issue 3. A simulated HMC5883-like magnetometer (hard iron, scale
and non-orthogonality errors, soft iron, 5° misalignment to the body, 1 % noise) at
Montevideo in 2012 (WMM2010), with an accelerometer (1 % noise):

- a whole-sphere sweep and a vehicle sweep (tilt within ±30°), 2000 static samples each,
  fitted with the ellipsoid alone and then aligned to gravity (``--align gravity``);
- 24 known poses (6 yaws × level, upside down, on its side, nose down), 25 samples
  each, whose stated angles are off by 0.3° RMS per angle (``--method orientations``).

Every calibration is scored on the same noise-free held-out static poses at three
tilts (0°, 15°, 30°; 36 headings, 4 tilt directions), with
:func:`rumbo.orientation.heading.tilt_compensated`. Run: ``.venv/bin/python benchmarks/alignment_accuracy.py``.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo.assess.angle_errors import angle_errors
from rumbo.earth.geomag import field
from rumbo.fit import EllipsoidCalibrator
from rumbo.fit.alignment import align_to_gravity
from rumbo.fit.known_orientations import OrientationCalibrator
from rumbo.orientation.heading import tilt_compensated
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording

SITE = field(-34.90, -56.16, 0.0, "2012-07-01")
FIELD_UT = SITE.vector("uT")
GAIN = 9.2  # counts per µT
TILTS_DEG = (0.0, 15.0, 30.0)


def sensor(misalignment_deg: float = 5.0, noise_fraction: float = 0.01) -> Magnetometer:
    axis = np.array([0.35, -0.55, 0.76])
    return Magnetometer(
        hard_iron=(33.0, -120.0, 5.0),
        scale=(1.0, 1.06, 0.91),
        nonorthogonality_deg=(0.8, -0.5, 1.1),
        misalignment_deg=tuple(misalignment_deg * axis / np.linalg.norm(axis)),
        soft_iron=((1.0, 0.02, -0.01), (0.02, 0.98, 0.015), (-0.01, 0.015, 1.03)),
        gain=GAIN,
        noise=noise_fraction * GAIN * SITE.total_nT / 1000.0,
    )


def test_poses() -> Rotation:
    """Static poses: 36 headings at tilt 0, and at 15° and 30° in 4 tilt directions."""
    yaw = np.arange(0.0, 360.0, 10.0)
    angles = [(y, 0.0, 0.0) for y in yaw]
    for tilt in TILTS_DEG[1:]:
        for pitch, roll in ((tilt, 0.0), (-tilt, 0.0), (0.0, tilt), (0.0, -tilt)):
            angles += [(y, pitch, roll) for y in yaw]
    return Rotation.from_euler("ZYX", np.array(angles), degrees=True)


def heading_errors(calibration, magnetometer: Magnetometer, poses: Rotation) -> np.ndarray:
    """Tilt-compensated heading error (degrees) of ``calibration`` on noise-free poses."""
    exact = Magnetometer(**{**magnetometer.__dict__, "noise": 0.0})
    rng = np.random.default_rng(0)
    raw = exact.read(poses.inv().apply(FIELD_UT), rng)
    accelerometer = Accelerometer().read(poses, rng)
    heading = tilt_compensated(accelerometer, calibration.apply(raw), SITE.declination_deg)
    yaw = poses.as_euler("ZYX", degrees=True)[:, 0]
    return angle_errors(yaw, heading)


def rms_by_tilt(errors: np.ndarray) -> list[float]:
    level = 36
    groups = [errors[:level]] + [errors[level + 144 * i : level + 144 * (i + 1)] for i in range(2)]
    return [float(np.sqrt(np.mean(group**2))) for group in groups]


def table_poses(rng: np.random.Generator, per_pose: int, stated_sigma_deg: float) -> tuple[Rotation, np.ndarray]:
    """24 known poses (true attitudes, repeated per sample) and their stated angles.

    The stated pose is the true one turned by a random rotation with ``stated_sigma_deg``
    RMS about each axis (so poses on end stay valid ZYX angles)."""
    faces = ((0.0, 0.0), (0.0, 180.0), (0.0, 90.0), (-90.0, 0.0))  # (pitch, roll)
    true = Rotation.from_euler(
        "ZYX", [(yaw, pitch, roll) for pitch, roll in faces for yaw in np.arange(-150.0, 180.0, 60.0)], degrees=True
    )
    error = Rotation.from_rotvec(np.radians(rng.normal(0.0, stated_sigma_deg, (len(true), 3))))
    with warnings.catch_warnings():  # on end, scipy sets roll to 0 and says so
        warnings.simplefilter("ignore", UserWarning)
        stated = (true * error).as_euler("ZYX", degrees=True)
    index = np.repeat(np.arange(len(true)), per_pose)
    return true[index], stated[index]


def run(seed: int) -> dict[str, list[float]]:
    magnetometer = sensor()
    accelerometer = Accelerometer(noise=0.01)
    poses = test_poses()
    results: dict[str, list[float]] = {}
    for name, attitude in (("sphere", "sphere"), ("vehicle ±30°", "vehicle")):
        sweep = simulate_recording(
            magnetometer, n=2000, attitude=attitude, field_ned=FIELD_UT, accelerometer=accelerometer,
            seed=seed, max_tilt_deg=30.0,
        )  # fmt: skip
        fitted = EllipsoidCalibrator().fit(sweep.magnetometer).calibration_
        results[f"{name}: ellipsoid alone"] = rms_by_tilt(heading_errors(fitted, magnetometer, poses))
        dip = SITE.inclination_deg
        rotated = align_to_gravity(fitted, sweep.magnetometer, sweep.accelerometer, inclination_deg=dip, refine=False)
        results[f"{name}: + gravity rotation only"] = rms_by_tilt(
            heading_errors(rotated.calibration, magnetometer, poses)
        )
        aligned = align_to_gravity(fitted, sweep.magnetometer, sweep.accelerometer, inclination_deg=dip)
        results[f"{name}: + align gravity (WMM dip)"] = rms_by_tilt(
            heading_errors(aligned.calibration, magnetometer, poses)
        )
        free = align_to_gravity(fitted, sweep.magnetometer, sweep.accelerometer)
        results[f"{name}: + align gravity (dip fitted)"] = rms_by_tilt(
            heading_errors(free.calibration, magnetometer, poses)
        )
    rng = np.random.default_rng(seed)
    true, stated = table_poses(rng, 25, 0.3)
    recording = simulate_recording(magnetometer, attitude=true, field_ned=FIELD_UT, seed=seed + 1000)
    known = OrientationCalibrator(field_ned=FIELD_UT).fit(recording.magnetometer, stated)
    results["24 known poses, stated to 0.3° RMS"] = rms_by_tilt(heading_errors(known.calibration_, magnetometer, poses))
    return results


def main() -> None:
    parser = _harness.parser(__doc__)
    parser.add_argument("--seeds", type=int, help="independent simulations (default 10; 1 with --check)")
    args = parser.parse_args()
    seeds = args.seeds or (1 if args.check else 10)
    with _harness.section(args, __file__, packages=("scipy",)):
        runs = [run(seed) for seed in range(seeds)]
        print(f"Heading RMS (°) on noise-free held-out static poses, mean over {seeds} seeds [worst seed]:\n")
        print("| calibration | " + " | ".join(f"tilt {t:g}°" for t in TILTS_DEG) + " | all |")
        print("| --- | " + " | ".join("---" for _ in TILTS_DEG) + " | --- |")
        for name in runs[0]:
            table = np.array([r[name] for r in runs])  # seeds × tilts
            overall = np.sqrt(np.mean(table**2, axis=1))  # equal weight per tilt
            cells = [f"{table[:, i].mean():.3f} [{table[:, i].max():.3f}]" for i in range(table.shape[1])]
            cells.append(f"{overall.mean():.3f} [{overall.max():.3f}]")
            print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
