"""Reading speed of issue 26's new reader paths beside the plain CSV reader, in one process.

One recording of ``ROWS`` samples (time, magnetometer, accelerometer in m/s², gyroscope)
is written in each layout, then each file is read with ``rumbo.io.read_log`` in interleaved
rounds (``REPEATS``), so all are timed under the same machine load; each ratio is per round,
median (min–max). The table gives each
time, the rows per second and the ratio to the plain CSV (``t,mx,...`` with the
accelerometer's unit stated in its header, so no unit is inferred there):

- CSV, the accelerometer's unit told by its magnitude at rest (item 3b);
- an instrument's export: grouped headings over axis names, header rows ending in a
  delimiter the data lack, semicolons (item 3a);
- PX4 ULog before 1.9 (sensor_combined, the magnetometer repeated 4× at the gyroscope's
  rate) beside a current one (sensor_mag, sensor_accel, sensor_gyro) (item 3c);
- MATLAB v5 (uncompressed, and compressed as MATLAB's ``save -v7`` writes it) and v7.3
  (item 3d); on the v5 files rumbo's own MAT-file parser alone beside ``scipy.io.loadmat``
  alone (which rumbo does not use: it crashes on some damaged files).

Run: ``.venv/bin/python benchmarks/readers.py [--rows N] [--repeats N]`` (``--check``: 2,000 rows,
2 rounds; ``--write``: its section of BENCHMARKS.md).
"""

from __future__ import annotations

import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))  # the ULog and MATLAB writers the tests use
sys.path.insert(0, str(ROOT / "benchmarks"))
import _harness  # noqa: E402

from rumbo.errors import DataWarning  # noqa: E402
from rumbo.io import read_log  # noqa: E402

ROWS = 200_000
REPEATS = 5


def _recording(n: int):
    rng = np.random.default_rng(26)
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    mag = np.round(40.0 * directions + [6.0, -3.0, 2.0] + rng.normal(0, 0.2, (n, 3)), 3)  # µT
    acc = np.round(9.80665 * directions + rng.normal(0, 0.05, (n, 3)), 4)  # m/s²
    gyro = np.round(rng.normal(0.0, 0.5, (n, 3)), 4)
    return 0.004 * np.arange(n), mag, acc, gyro


def _csv(path: Path, t, mag, acc, gyro, *, acc_unit: bool) -> None:
    acc_names = "ax (m/s^2),ay (m/s^2),az (m/s^2)" if acc_unit else "ax,ay,az"
    header = f"t,mx,my,mz,{acc_names},gx,gy,gz"
    np.savetxt(path, np.column_stack([t, mag, acc, gyro]), fmt="%.6g", delimiter=",", header=header, comments="")


def _export(path: Path, t, mag, acc, gyro) -> None:
    headings = "Time (s);IMU Magnetometer (uT);;;IMU Acceleration (m/s^2);;;IMU Gyroscope (rad/s);;;"
    axes = ";" + ";".join(["X", "Y", "Z"] * 3) + ";"
    body = np.column_stack([t, mag, acc, gyro])
    with open(path, "w") as stream:
        stream.write(f"{headings}\n{axes}\n")
        np.savetxt(stream, body, fmt="%.6g", delimiter=";")


def _ulogs(folder: Path, t, mag, acc, gyro) -> dict[str, Path]:
    from support.ulog_writer import SENSOR_ACCEL, SENSOR_GYRO, SENSOR_MAG, old_px4_topics, write_ulog

    stamps = (1_000_000 + t * 1e6).astype(np.uint64)
    old = folder / "px4_1_8.ulg"
    write_ulog(old, old_px4_topics(stamps, gyro, acc, mag / 100.0, 4))  # gauss

    def sensor(index, values, fields):
        data = {"timestamp": stamps[index], "timestamp_sample": stamps[index]}
        data["device_id"] = np.full(len(index), 7, np.uint32)
        data.update({axis: values[index, k].astype(np.float32) for k, axis in enumerate("xyz")})
        for kind, field in fields:
            data.setdefault(field, np.zeros(len(index), np.float32 if kind == "float" else np.uint32))
        return data

    every, quarter = np.arange(len(t)), np.arange(0, len(t), 4)
    new = folder / "px4_1_14.ulg"
    write_ulog(
        new,
        [
            ("sensor_mag", 0, SENSOR_MAG, sensor(quarter, mag / 100.0, SENSOR_MAG)),
            ("sensor_accel", 0, SENSOR_ACCEL, sensor(every, acc, SENSOR_ACCEL)),
            ("sensor_gyro", 0, SENSOR_GYRO, sensor(every, gyro, SENSOR_GYRO)),
        ],
    )
    return {"ULog, PX4 1.14 (sensor_mag, ¼ of the rows)": new, "ULog, PX4 1.8 (sensor_combined, ¼ of the rows)": old}


def _matlab(folder: Path, t, mag, acc, gyro) -> dict[str, Path]:
    import scipy.io

    from support.matlab_writer import write_v73

    variables = {"mag": np.column_stack([t, mag]), "acc": np.column_stack([t, acc]), "gyro": np.column_stack([t, gyro])}
    paths = {
        "MATLAB v5": folder / "v5.mat",
        "MATLAB v7 (compressed)": folder / "v7.mat",
        "MATLAB v7.3": folder / "v73.mat",
    }
    scipy.io.savemat(paths["MATLAB v5"], variables)
    scipy.io.savemat(paths["MATLAB v7 (compressed)"], variables, do_compression=True)
    write_v73(paths["MATLAB v7.3"], variables)
    return paths


def main(rows: int = ROWS, repeats: int = REPEATS) -> None:
    import scipy.io

    from rumbo.io.formats.matlab import _v5_variables

    t, mag, acc, gyro = _recording(rows)
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        files: dict[str, tuple] = {}
        plain = folder / "plain.csv"
        _csv(plain, t, mag, acc, gyro, acc_unit=True)
        files["CSV, units in the header (baseline)"] = (lambda: read_log(plain), rows)
        inferred = folder / "inferred.csv"
        _csv(inferred, t, mag, acc, gyro, acc_unit=False)
        files["CSV, accelerometer unit from its magnitude at rest"] = (lambda: read_log(inferred), rows)
        export = folder / "export.csv"
        _export(export, t, mag, acc, gyro)
        files["CSV, an instrument's export (grouped headings, ;)"] = (lambda: read_log(export), rows)
        for label, path in _ulogs(folder, t, mag, acc, gyro).items():
            files[label] = (lambda path=path: read_log(path), rows // 4)
        for label, path in _matlab(folder, t, mag, acc, gyro).items():
            files[label] = (lambda path=path: read_log(path), rows)
        for label in ("MATLAB v5", "MATLAB v7 (compressed)"):
            path = str(folder / ("v5.mat" if label == "MATLAB v5" else "v7.mat"))
            files[f"{label}: rumbo's MAT-file parser alone"] = (lambda path=path: _v5_variables(path), rows)
            files[f"{label}: scipy.io.loadmat alone"] = (lambda path=path: scipy.io.loadmat(path), rows)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DataWarning)
            times = _harness.interleaved({label: read for label, (read, _) in files.items()}, repeats)
    baseline = "CSV, units in the header (baseline)"
    print(f"{rows:,} rows, {repeats} interleaved rounds in one process; ratio per round, median (min–max).\n")
    print("| file | read [s], median | samples/s | ÷ CSV baseline |")
    print("| --- | ---: | ---: | --- |")
    for label, seconds in times.items():
        median = float(np.median(seconds))
        ratio = _harness.spread(_harness.ratios(times, label, baseline), 2)
        print(f"| {label} | {median:.3f} | {files[label][1] / median:.3g} | {ratio} |")


if __name__ == "__main__":
    options = _harness.parser(__doc__)
    options.add_argument("--rows", type=int, default=ROWS)
    options.add_argument("--repeats", type=int, default=REPEATS)
    arguments = options.parse_args()
    rows, repeats = (2_000, 2) if arguments.check else (arguments.rows, arguments.repeats)
    with _harness.section(arguments, __file__, packages=("scipy", "h5py")):
        main(rows, repeats)
