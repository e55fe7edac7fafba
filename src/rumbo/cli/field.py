"""``rumbo field``: the Earth's field at a place and date, from the World Magnetic Model."""

from __future__ import annotations

import argparse

from ..conventions import FIELD_UNITS, unit_scale
from .commands import add_command
from .common import json_text
from .earth_field import add_earth_field_arguments, location_field


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "field",
        description=(
            "Print the World Magnetic Model field (north, east, down, horizontal, total, inclination, "
            "declination) at a location and date. The WMM edition valid on the date is used "
            "(WMM2010 to WMM2025)."
        ),
    )
    add_earth_field_arguments(parser, field_option=False, required=True)
    parser.add_argument(
        "--units", default="nT", metavar="UNIT", help=f"unit of the field values: {', '.join(FIELD_UNITS)} (default nT)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    scale = unit_scale("nT", args.units)
    result = location_field(args)
    if args.json:
        print(json_text(result.to_dict(args.units)), end="")
        return 0

    def value(nanotesla: float) -> str:
        return f"{nanotesla:.1f} nT" if args.units == "nT" else f"{nanotesla * scale:.6g} {args.units}"

    lines = [
        f"model             {result.model} (decimal year {result.decimal_year:.4f})",
        f"location          {result.latitude_deg:g}, {result.longitude_deg:g}, {result.altitude_m:g} m above WGS 84",
        f"north             {value(result.north_nT)}",
        f"east              {value(result.east_nT)}",
        f"down              {value(result.down_nT)}",
        f"horizontal        {value(result.horizontal_nT)}",
        f"total             {value(result.total_nT)}",
        f"inclination       {result.inclination_deg:.2f} deg (dip, positive down)",
        f"declination       {result.declination_deg:.2f} deg (east positive; true = magnetic + declination)",
    ]
    if result.zone != "normal":
        lines.append(
            f"warning           the horizontal field is only {value(result.horizontal_nT)} (NOAA's {result.zone} "
            "zone near a magnetic pole): heading from a magnetometer is unreliable here"
        )
    print("\n".join(lines))
    return 0
