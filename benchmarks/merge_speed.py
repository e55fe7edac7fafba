"""Merging files on time (``--with``): what it costs next to reading the magnetometer's CSV alone,
side by side in one process (issue 26).

One simulated 10-minute hand-tumbled recording written as two files with their own clocks: the
magnetometer at 75 Hz (45 000 rows: t, mx, my, mz) and the IMU at 100 Hz (60 000 rows: time,
ax..az, gx..gz) on a clock 3.7 s off that drifts 400 ppm. Interleaved rounds after a warm-up round, each ratio per round
(median and range):

1. the magnetometer's CSV read alone (``read_log``);
2. the IMU's CSV read alone;
3. both read and merged with the offset given (``--with-clock SECONDS``: resampling only);
4. both read and merged, the offset and drift found from the motion (``--with``, the default).

Ratios are the point; absolute times depend on the machine.

Run: ``.venv/bin/python benchmarks/merge_speed.py`` (``--check``: a 30 s recording, 2 rounds;
``--write``: its section of BENCHMARKS.md).
"""

from __future__ import annotations

import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo.io import read_log
from rumbo.io.merge import clock_fit
from rumbo.pipeline import load_logs

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
from support.clock_writer import write_two_clocks  # noqa: E402  (the tests' writer of two clocks)


def main() -> None:
    args = _harness.parser(__doc__).parse_args()
    seconds, rounds = (30.0, 2) if args.check else (600.0, 9)
    with (
        tempfile.TemporaryDirectory(prefix="rumbo-merge-") as name,
        _harness.section(args, __file__, packages=("scipy",)),
    ):
        folder = pathlib.Path(name)
        truth = write_two_clocks(folder, seconds=seconds, mag_hz=75.0, imu_hz=100.0, start_s=-3.7, ppm=400.0)
        mag, imu = str(folder / "mag.csv"), str(folder / "imu.csv")
        reading = {"accelerometer_units": "g"}
        times = _harness.interleaved(
            {
                "plain": lambda: read_log(mag),
                "alone": lambda: read_log(imu, sensor="accelerometer", accelerometer_units="g"),
                "given": lambda: load_logs([mag], {**reading, "with": [imu], "with_clock": "3.7"}),
                "found": lambda: load_logs([mag], {**reading, "with": [imu]}),
            },
            rounds,
        )
        fit = clock_fit(read_log(mag), read_log(imu, sensor="accelerometer", accelerometer_units="g"))
        rows = len(read_log(mag))
        print(
            f"A simulated {seconds / 60:g}-minute hand-tumbled recording as two CSVs: the magnetometer at 75 Hz "
            f"({rows} rows) and the IMU at 100 Hz on a clock 3.7 s off that drifts 400 ppm; {rounds} interleaved "
            "rounds in one process, each ratio per round: median (min–max).\n"
        )
        print("| read | ÷ the magnetometer's CSV alone |")
        print("| --- | --- |")
        for label, key in (
            ("the IMU's CSV alone", "alone"),
            ("both, merged with the offset given (`--with imu.csv --with-clock 3.7`)", "given"),
            ("both, merged with offset and drift from the motion (`--with imu.csv`)", "found"),
        ):
            print(f"| {label} | {_harness.spread(_harness.ratios(times, key, 'plain'), 2)} |")
        print(
            f"\nFound: offset {fit.offset_s:+.4f} s (truth {truth.offset_s:+.4f}), drift {fit.drift * 1e6:+.1f} ppm "
            f"(truth {truth.drift * 1e6:+.1f}), correlation {fit.correlation:.3f}, bound {fit.bound_s * 1e3:.1f} ms."
        )


if __name__ == "__main__":
    main()
