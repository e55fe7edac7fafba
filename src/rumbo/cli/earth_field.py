"""Command-line options that name the Earth's field: ``--field N,E,D`` or
``--location LAT,LON[,ALT_M] --date YYYY-MM-DD`` (the World Magnetic Model)."""

from __future__ import annotations

import argparse
import re

import numpy as np

from ..earth.geomag import GeomagneticField, field
from ..errors import InputError
from ..pipeline import EarthField
from .common import parse_vector

__all__ = ["parse_location", "add_earth_field_arguments", "location_field", "earth_field"]

# Values such as "-34.9,-56.16" start with "-"; argparse takes them for options unless
# they look like negative numbers to it, so the parsers with these options widen its test.
_NEGATIVE_NUMBERS = re.compile(r"^-\.?\d")


def parse_location(text: str) -> tuple[float, float, float]:
    """``"LAT,LON"`` or ``"LAT,LON,ALT_M"`` → (latitude, longitude, altitude in metres)."""
    parts = [part.strip() for part in text.split(",")]
    try:
        values = [float(part) for part in parts]
    except ValueError:
        values = []
    if len(values) not in (2, 3) or not all(np.isfinite(values)):
        raise InputError(
            f"--location must be LAT,LON or LAT,LON,ALT_M in degrees and metres, like -34.90,-56.16,30; got {text!r}"
        )
    latitude, longitude = values[:2]
    return latitude, longitude, values[2] if len(values) == 3 else 0.0


def add_earth_field_arguments(
    parser: argparse.ArgumentParser, *, field_option: bool = True, required: bool = False
) -> None:
    """``--location`` and ``--date`` (required when ``required``), and ``--field`` unless
    ``field_option`` is False."""
    parser._negative_number_matcher = _NEGATIVE_NUMBERS  # accept --location -34.9,-56.16
    if field_option:
        parser.add_argument(
            "--field",
            metavar="N,E,D",
            help="the Earth's field in the NED frame, in the unit the calibration should output (e.g. uT)",
        )
    parser.add_argument(
        "--location",
        metavar="LAT,LON[,ALT_M]",
        required=required,
        help="where: degrees (north, east positive), height in metres above WGS 84",
    )
    parser.add_argument(
        "--date", metavar="YYYY-MM-DD", required=required, help="when (always explicit; selects the WMM edition)"
    )


def location_field(args: argparse.Namespace) -> GeomagneticField | None:
    """The WMM field for ``--location``/``--date``, or None when neither is given."""
    if args.location is None and args.date is None:
        return None
    if args.location is None or args.date is None:
        raise InputError(
            "--location and --date go together: give both (e.g. --location -34.9,-56.16 --date 2012-07-01)"
        )
    latitude, longitude, altitude = parse_location(args.location)
    return field(latitude, longitude, altitude, args.date)


def earth_field(args: argparse.Namespace, units: str) -> EarthField | None:
    """The Earth's field in ``units`` from ``--field N,E,D`` or ``--location``/``--date`` (the
    World Magnetic Model), or None when neither is given."""
    wmm = location_field(args)
    given = getattr(args, "field", None)
    if given is not None and wmm is not None:
        raise InputError("give either --field or --location/--date, not both")
    if given is not None:
        return EarthField(parse_vector(given, "--field"), units)
    if wmm is not None:
        return EarthField.from_model(wmm, units)
    return None
