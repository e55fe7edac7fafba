"""``rumbo bearing``: a reference bearing between two map points (grid, convergence, true)."""

from __future__ import annotations

import argparse
import re

from ..earth.geodesy import bearing_from_grid, bearing_from_latlon, bearing_from_utm
from ..errors import InputError
from .commands import add_command
from .common import json_text, parse_vector

# "-34.9,-56.16" starts with "-": let argparse take it as a value, not an option.
_NEGATIVE_VALUE = re.compile(r"^-\.?\d")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "bearing",
        description=(
            "Bearing from one point to another, in degrees clockwise from north in [0, 360): the grid "
            "bearing on the UTM map, the meridian convergence at the first point (true = grid + "
            "convergence) and the true bearing (geodesic azimuth on the grid's ellipsoid, WGS 84 for UTM, computed with "
            "pyproj). --crs takes any other projected grid (national grids, ETRS89 / UTM, state planes)."
        ),
    )
    parser._negative_number_matcher = _NEGATIVE_VALUE
    parser.add_argument(
        "--utm-zone", metavar="ZONE", help="UTM zone and hemisphere, like 21S (required with --from/--to)"
    )
    parser.add_argument(
        "--crs",
        metavar="CRS",
        help="another projected map grid for --from/--to, e.g. EPSG:5382 (instead of --utm-zone)",
    )
    parser.add_argument("--from", dest="from_point", metavar="E,N", help="start point: easting,northing in metres")
    parser.add_argument("--to", dest="to_point", metavar="E,N", help="end point: easting,northing in metres")
    parser.add_argument("--from-latlon", metavar="LAT,LON", help="start point in degrees (instead of --from)")
    parser.add_argument("--to-latlon", metavar="LAT,LON", help="end point in degrees (instead of --to)")
    parser.add_argument(
        "--json", action="store_true", help="print grid_bearing_deg, convergence_deg, true_bearing_deg, ..."
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    utm = args.from_point is not None or args.to_point is not None
    geographic = args.from_latlon is not None or args.to_latlon is not None
    if utm == geographic:
        raise InputError(
            "give either --from E,N --to E,N (with --utm-zone) or --from-latlon LAT,LON --to-latlon LAT,LON"
        )
    if args.crs is not None and (args.utm_zone is not None or not utm):
        raise InputError("--crs names the grid of --from/--to; give it instead of --utm-zone, not with --from-latlon")
    if utm:
        if args.from_point is None or args.to_point is None or (args.utm_zone is None and args.crs is None):
            raise InputError(
                "--from, --to and --utm-zone (or --crs) go together, e.g. --utm-zone 21S --from 576039,6135625 --to 572118,6136415"
            )
        points = parse_vector(args.from_point, "--from", 2), parse_vector(args.to_point, "--to", 2)
        result = (
            bearing_from_grid(*points, args.crs) if args.crs is not None else bearing_from_utm(*points, args.utm_zone)
        )
    else:
        if args.from_latlon is None or args.to_latlon is None:
            raise InputError("--from-latlon and --to-latlon go together")
        result = bearing_from_latlon(
            parse_vector(args.from_latlon, "--from-latlon", 2),
            parse_vector(args.to_latlon, "--to-latlon", 2),
            args.utm_zone,
        )
    if args.json:
        print(json_text(result.to_dict()), end="")
        return 0
    grid = round(result.grid_bearing_deg, 2) % 360.0  # so 359.999 prints as 0.00, not 360.00
    side = f"{360 - grid:.2f} deg west" if grid > 180 else f"{grid:.2f} deg east"
    grid_name = result.zone if args.crs is not None else f"UTM {result.zone}"
    print(
        "\n".join(
            [
                f"grid bearing      {grid:.2f} deg ({side} of grid north, {grid_name})",
                f"convergence       {result.convergence_deg:+.3f} deg (true = grid + convergence)",
                f"true bearing      {round(result.true_bearing_deg, 2) % 360.0:.2f} deg (geodesic azimuth on the grid's ellipsoid)",
                f"distance          {result.distance_m:.1f} m",
                f"from              {result.from_latlon[0]:.6f}, {result.from_latlon[1]:.6f}",
                f"to                {result.to_latlon[0]:.6f}, {result.to_latlon[1]:.6f}",
            ]
        )
    )
    return 0
