"""The motors' field fitted from flight logs (issue 19): recovery, the autopilots' corrections, heading.

Two simulated flights of ``tests/support/motor_flight.py`` (a magnetometer with hard iron, unequal gains
and 2 mGauss of noise; a motors' field of (1.2, −0.6, 1.8) mGauss per ampere, 39 % of the
230 mGauss field at 40 A; the current sweeping 0–40 A every 20 s):

- an acro flight (60 s of rolls and flips), written as an ArduPilot DataFlash log and a PX4 ULog
  by the test writers: ``rumbo fit --compensate current``, ``rumbo export``, then each autopilot's
  own correction with the exported parameters on the log's samples; the radial spread against the
  true calibration's on the same samples (the noise's), and against the fit without compensation;
- a level flight (120 s, pitch ±8°, roll ±12°, a sphere-like sensor, ``--method sphere``): the RMS
  heading error of ``rumbo heading`` against the log's attitude, with and without the compensation,
  beside the truth's (the true calibration; without: the offset at the mean current), each through
  the same ``rumbo heading`` command: per sample (``--filter none``) and fused (its default for a log
  with a gyroscope, ``--filter vqf``) in separate columns, never one compared with the other.

Run: ``.venv/bin/python benchmarks/motors_accuracy.py`` (``--check``: 20 s and 40 s flights; ``--write``: into
BENCHMARKS.md).
"""

from __future__ import annotations

import contextlib
import io
import json
import pathlib
import sys
import tempfile

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo.cli import main as rumbo  # noqa: E402
from rumbo.io import read_log  # noqa: E402
from rumbo.model import Calibration  # noqa: E402

from support.dataflash_writer import flight_messages, write_bin  # noqa: E402
from support.motor_flight import (  # noqa: E402
    CORRECTIONS,
    FIELD_NED_GAUSS,
    FIELD_PER_AMPERE_GAUSS,
    PER_GAUSS,
    motor_flight,
    radial_spread,
    true_calibration,
)
from support.ulog_writer import INFO, flight_topics, write_ulog  # noqa: E402

DECLINATION_DEG = float(np.degrees(np.arctan2(FIELD_NED_GAUSS[1], FIELD_NED_GAUSS[0])))


def quiet(*argv: str) -> None:
    errors = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(errors):
        status = rumbo(list(argv))
    assert status == 0, f"rumbo {' '.join(argv)}: {errors.getvalue()}"


def autopilots(folder: pathlib.Path, seconds: float) -> None:
    flight, truth = motor_flight(seconds)
    logs = {"ardupilot": folder / "acro.bin", "px4": folder / "acro.ulg"}
    write_bin(logs["ardupilot"], flight_messages(flight))
    write_ulog(logs["px4"], flight_topics(flight), info=INFO)
    print("| log | d fitted − true (per A) | its std | spread: noise only | compensated | without |")
    print("| --- | --- | --- | --- | --- | --- |")
    for target, path in logs.items():
        cal, plain = folder / f"{target}.json", folder / f"{target}-plain.json"
        quiet("fit", str(path), "--compensate", "current", "-o", str(cal))
        quiet("export", str(cal), "--format", target, "-o", str(folder / f"{target}.params"))
        quiet("fit", str(path), "-o", str(plain))
        quiet("export", str(plain), "--format", target, "-o", str(folder / f"{target}-plain.params"))
        log = read_log(path)
        document = json.loads(cal.read_text())
        error = np.array(document["interference"]) - np.array(FIELD_PER_AMPERE_GAUSS) * PER_GAUSS[target]
        std = np.array(document["quality"]["interference"]["per_unit_std"])
        noise = radial_spread(true_calibration(truth, PER_GAUSS[target], log.magnetometer_units).apply(
            log.magnetometer, log.current))  # fmt: skip
        spreads = [
            radial_spread(CORRECTIONS[target]((folder / name).read_text(), log.magnetometer, log.current))
            for name in (f"{target}.params", f"{target}-plain.params")
        ]
        unit = log.magnetometer_units
        print(
            f"| {target} ({unit}) | {' '.join(f'{v:+.2g}' for v in error)} | {' '.join(f'{v:.2g}' for v in std)} "
            f"| {100 * noise:.3f} % | {100 * spreads[0]:.3f} % | {100 * spreads[1]:.2f} % |"
        )
    print(f"\ninterference at 40 A: {document['quality']['interference']['percent']:.1f} % of the field")


def heading(folder: pathlib.Path, seconds: float) -> None:
    flight, truth = motor_flight(seconds, attitude="flight", scale=(1.0, 1.0, 1.0), seed=12)
    path = folder / "level.bin"
    write_bin(path, flight_messages(flight))
    log = read_log(path)
    yaw = Rotation.from_quat(log.attitude[:, [1, 2, 3, 0]]).as_euler("ZYX", degrees=True)[:, 0]

    def rms(heading_deg: np.ndarray) -> float:
        error = (heading_deg - yaw + 180.0) % 360.0 - 180.0
        return float(np.sqrt(np.nanmean(error**2)))

    def heading_rms(calibration: pathlib.Path, filter_: str) -> float:
        out = folder / f"{calibration.stem}-{filter_}.csv"
        quiet("heading", str(path), "--calibration", str(calibration), "--filter", filter_,
              "--declination", f"{DECLINATION_DEG:.6f}", "-o", str(out))  # fmt: skip
        header, *rows = out.read_text().splitlines()
        column = header.split(",").index("true_heading_deg")
        return rms(np.array([float(row.split(",")[column]) for row in rows]))

    per_ampere = 1000 * np.array(FIELD_PER_AMPERE_GAUSS)
    offset, matrix = 1000 * truth.hard_iron_offset, truth.soft_iron_matrix / 1000
    units = {"raw_units": log.magnetometer_units, "units": log.magnetometer_units}
    truths = {
        "compensated": Calibration(offset, matrix, interference=per_ampere, interference_source="current", **units),
        "without": Calibration(offset + per_ampere * log.current.mean(), matrix, **units),
    }
    rows = {}
    for name, extra in (("compensated", ["--compensate", "current"]), ("without", [])):
        fitted, true = folder / f"level-{name}.json", folder / f"level-{name}-truth.json"
        quiet("fit", str(path), "--method", "sphere", *extra, "-o", str(fitted))
        truths[name].save(true)
        rows[name] = [heading_rms(cal, f) for f in ("none", "vqf") for cal in (fitted, true)]
    print(f"\nA level flight of {seconds:g} s, `--method sphere`: RMS heading error of `rumbo heading` against the "
          "log's attitude, the fitted calibration beside the true one (without: the true offset at the mean "
          "current), through the same command:\n")  # fmt: skip
    print("| level flight | per sample (`--filter none`): fitted | true | fused (`--filter vqf`): fitted | true |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, values in rows.items():
        print(f"| {name} | " + " | ".join(f"{value:.2f}°" for value in values) + " |")


def main() -> None:
    args = _harness.parser(__doc__).parse_args()
    with _harness.section(args, __file__, packages=("scipy", "vqf")), tempfile.TemporaryDirectory() as folder:
        autopilots(pathlib.Path(folder), 20.0 if args.check else 60.0)
        heading(pathlib.Path(folder), 40.0 if args.check else 120.0)


if __name__ == "__main__":
    main()
