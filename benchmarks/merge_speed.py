"""Merging files on time (``--with``): what it costs next to reading the magnetometer's CSV alone,
side by side in one process (issue 26).

One simulated 10-minute hand-tumbled recording written as two files with their own clocks: the
magnetometer at 75 Hz (45 000 rows: t, mx, my, mz) and the IMU at 100 Hz (60 000 rows: time,
ax..az, gx..gz) on a clock 3.7 s off that drifts 400 ppm. Best of 15, after a warm-up round:

1. the magnetometer's CSV read alone (``read_log``);
2. the IMU's CSV read alone;
3. both read and merged with the offset given (``--with-clock SECONDS``: resampling only);
4. both read and merged, the offset and drift found from the motion (``--with``, the default).

Ratios are the point; absolute times depend on the machine.

Run: ``.venv/bin/python benchmarks/merge_speed.py``.
"""

from __future__ import annotations

import pathlib
import sys
import tempfile

from heading import best_of  # benchmarks/heading.py: the same best-of-N timer

from rumbo.io import read_log
from rumbo.io.merge import clock_fit
from rumbo.pipeline import load_logs

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
from support.clock_writer import write_two_clocks  # noqa: E402  (the tests' writer of two clocks)


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="rumbo-merge-") as name:
        folder = pathlib.Path(name)
        truth = write_two_clocks(folder, seconds=600.0, mag_hz=75.0, imu_hz=100.0, start_s=-3.7, ppm=400.0)
        mag, imu = str(folder / "mag.csv"), str(folder / "imu.csv")
        reading = {"accelerometer_units": "g"}
        load_logs([mag], {**reading, "with": [imu]})  # warm up: imports, caches
        plain = best_of(lambda: read_log(mag), 15)
        alone = best_of(lambda: read_log(imu, sensor="accelerometer", accelerometer_units="g"), 15)
        given = best_of(lambda: load_logs([mag], {**reading, "with": [imu], "with_clock": "3.7"}), 15)
        found = best_of(lambda: load_logs([mag], {**reading, "with": [imu]}), 15)
        fit = clock_fit(read_log(mag), read_log(imu, sensor="accelerometer", accelerometer_units="g"))
        rows = len(read_log(mag))
        print(f"magnetometer CSV alone ({rows} rows)    {1e3 * plain:8.1f} ms   1.0x")
        print(f"IMU CSV alone                         {1e3 * alone:8.1f} ms   {alone / plain:5.1f}x")
        print(f"merged, offset given                  {1e3 * given:8.1f} ms   {given / plain:5.1f}x")
        print(f"merged, offset and drift from motion  {1e3 * found:8.1f} ms   {found / plain:5.1f}x")
        print(
            f"found offset {fit.offset_s:+.4f} s (truth {truth.offset_s:+.4f}), drift {fit.drift * 1e6:+.1f} ppm "
            f"(truth {truth.drift * 1e6:+.1f}), correlation {fit.correlation:.3f}, bound {fit.bound_s * 1e3:.1f} ms"
        )


if __name__ == "__main__":
    main()
