"""rumbo's calibrations on the real recordings of ../shared/data (issue 13): never worse than raw.

    python benchmarks/real_data.py            # every BROAD trial, whole recordings (several minutes)
    python benchmarks/real_data.py --check    # trials 02 and 32, every 16th sample; nothing written
    python benchmarks/real_data.py --write    # every trial, into BENCHMARKS.md

For each BROAD trial (an IMU with an optical reference orientation): the field's world-frame
heading spread and dip spread (rumbo.assess.world_field) of the raw readings and of each
calibration — ``--method auto``, ``--method auto --align gravity`` (or the reason it was
refused), and the single models for contrast — fitted to the whole recording. It fails without
../shared/data/broad.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

from rumbo.assess.world_field import world_field
from rumbo.errors import RumboError
from rumbo.io import read_log
from rumbo.pipeline import Settings, calibrate

CANDIDATES = {
    "--method auto": Settings(method="auto"),
    "--method auto --align gravity": Settings(method="auto", align="gravity"),
    "--method sphere": Settings(method="sphere"),
    "--method ellipsoid (als)": Settings(),
    "--method ellipsoid --estimator li-griffiths": Settings(estimator="li-griffiths"),
    "--method ellipsoid --robust": Settings(robust="biweight"),
}


def main() -> None:
    args = _harness.parser(__doc__).parse_args()
    trials = sorted(_harness.shared_data("broad").glob("*.hdf5"))
    if not trials:
        sys.exit("no BROAD trials in ../shared/data/broad")
    every = 16 if args.check else 1
    if args.check:
        trials = [path for path in trials if path.stem[:2] in ("02", "32")]
    with _harness.section(args, __file__, packages=("scipy", "h5py")):
        print(f"Sample step {every} (1: every sample). Heading spread: the RMS angle of the world-frame horizontal "
              "field from its mean direction; \"vs raw\": its change, degrees (negative: steadier).\n")  # fmt: skip
        print("| trial | calibration | chosen | heading spread ° | dip spread ° | vs raw |")
        print("| --- | --- | --- | ---: | ---: | ---: |")
        for path in trials:
            log = read_log(path)
            log = log.rows(slice(None, None, every)) if every > 1 else log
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
                    f"| {path.stem[:2]} | {label} | {chosen} | {field.heading_spread_deg:.2f} "
                    f"| {field.dip_spread_deg:.2f} | {field.heading_spread_deg - raw.heading_spread_deg:+.2f} |"
                )
            print(f"  {path.stem}: done", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
