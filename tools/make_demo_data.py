"""Write the bundled demo recording (src/rumbo/data/*.csv) from the simulator.

Run `make data`; tests/test_demo_data.py checks the shipped files equal what this writes.
"""

from __future__ import annotations

from rumbo.data import demo_path
from rumbo.io import write_delimited
from rumbo.sim import recording_columns, seed_experiment


def main() -> None:
    sweep, table = seed_experiment()
    for name, recording in (("sweep", sweep), ("table", table)):
        path = demo_path(name)
        write_delimited(path, recording_columns(recording))
        print(f"wrote {path} ({len(recording.magnetometer)} samples)")


if __name__ == "__main__":
    main()
