"""rumbo's calibrations on the real recordings of ../shared/data (issue 13): never worse than raw.

    python benchmarks/real_data.py            # every BROAD trial, whole recordings (several minutes)

For each BROAD trial (an IMU with an optical reference orientation): the field's world-frame
heading spread and dip spread (rumbo.assess.world_field) of the raw readings and of each
calibration — ``--method auto``, ``--method auto --align gravity`` (or the reason it was
refused), and the single models for contrast — fitted to the whole recording.
"""

from __future__ import annotations

import sys
from pathlib import Path

from rumbo.assess.world_field import world_field
from rumbo.errors import RumboError
from rumbo.io import read_log
from rumbo.pipeline import Settings, calibrate

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "broad"

CANDIDATES = {
    "--method auto": Settings(method="auto"),
    "--method auto --align gravity": Settings(method="auto", align="gravity"),
    "--method sphere": Settings(method="sphere"),
    "--method ellipsoid (als)": Settings(),
    "--method ellipsoid --estimator li-griffiths": Settings(estimator="li-griffiths"),
    "--method ellipsoid --robust": Settings(robust="biweight"),
}


def main() -> None:
    trials = sorted(DATA.glob("*.hdf5"))
    if not trials:
        sys.exit(f"no BROAD trials in {DATA}")
    print("| trial | calibration | chosen | heading spread ° | dip spread ° | vs raw |")
    print("| --- | --- | --- | ---: | ---: | ---: |")
    for path in trials:
        log = read_log(path)
        reference = log.reference_attitude
        raw = world_field(log.magnetometer, reference)
        print(f"| {path.stem[:2]} | raw readings | | {raw.heading_spread_deg:.2f} | {raw.dip_spread_deg:.2f} | |")
        for label, settings in CANDIDATES.items():
            try:
                result = calibrate(log, settings)
            except RumboError as error:
                print(f"| {path.stem[:2]} | {label} | refused: {str(error)[:90]}… | | | |")
                continue
            field = world_field(result.calibration.apply(log.magnetometer), reference)
            chosen = result.calibration.method
            print(
                f"| {path.stem[:2]} | {label} | {chosen} | {field.heading_spread_deg:.2f} | {field.dip_spread_deg:.2f} "
                f"| {field.heading_spread_deg - raw.heading_spread_deg:+.2f} |"
            )
        print(f"  {path.stem}: done", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
