"""How much field one count is: ``--units counts:0.15uT``, ``counts:1090/gauss`` or a part's datasheet gain.

Most logs hold raw counts. Stating their size keeps the calibration in counts (what the
firmware reads) and lets ``rumbo export`` write the offsets in the autopilot's unit.
:func:`parse_units` reads the ``--units`` text; :data:`PARTS` holds common magnetometers'
datasheet sensitivities, each at its ranges (the default first), selectable by name:
``counts:HMC5883L`` or ``counts:HMC5883L@0.88gauss``.
"""

from __future__ import annotations

import re

from ..conventions import FIELD_UNITS, Sensitivity
from ..errors import InputError

__all__ = ["PARTS", "parse_units", "part_sensitivity"]

#: Part → (unit, {range: field per count}), the default range first. From each datasheet.
PARTS: dict[str, tuple[str, dict[str, float]]] = {
    "HMC5883L": ("gauss", {  # gain setting 1 (the default) first; the Mongoose firmware's self-test leaves gain 0
        "1.3gauss": 1 / 1090, "0.88gauss": 1 / 1370, "1.9gauss": 1 / 820, "2.5gauss": 1 / 660,
        "4gauss": 1 / 440, "4.7gauss": 1 / 390, "5.6gauss": 1 / 330, "8.1gauss": 1 / 230,
    }),
    "HMC5843": ("gauss", {"1gauss": 1 / 1300, "0.7gauss": 1 / 1620, "1.5gauss": 1 / 970, "2gauss": 1 / 780}),
    "QMC5883L": ("gauss", {"2gauss": 1 / 12000, "8gauss": 1 / 3000}),
    "AK09916": ("uT", {"4900uT": 0.15}),  # the ICM-20948's magnetometer
    "ICM-20948": ("uT", {"4900uT": 0.15}),
    "AK8963": ("uT", {"16bit": 0.15, "14bit": 0.6}),  # the MPU-9250's magnetometer
    "MPU-9250": ("uT", {"16bit": 0.15, "14bit": 0.6}),
    "LSM9DS1": ("mgauss", {"4gauss": 0.14, "8gauss": 0.29, "12gauss": 0.43, "16gauss": 0.58}),
    "LIS3MDL": ("gauss", {"4gauss": 1 / 6842, "8gauss": 1 / 3421, "12gauss": 1 / 2281, "16gauss": 1 / 1711}),
    "LSM303AGR": ("mgauss", {"50gauss": 1.5}),
    "IST8310": ("uT", {"1600uT": 0.3}),
    "MMC5883MA": ("gauss", {"8gauss": 1 / 4096}),
    "RM3100": ("uT", {"cc200": 1 / 75, "cc100": 1 / 38, "cc50": 1 / 20}),
}  # fmt: skip

_VALUE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*(/)?\s*([A-Za-zµ]+)\s*$")


def _key(text: str) -> str:
    return re.sub(r"[^0-9A-Z.]", "", text.upper())


def _range_key(text: str) -> str:
    key = text.strip().lower().replace("µ", "u")
    return re.sub(r"(?<=[0-9])(g|ga|gs)$", "gauss", key)


def part_sensitivity(name: str) -> Sensitivity:
    """The datasheet sensitivity of part ``name`` (``HMC5883L``, ``ICM-20948``, ``LSM9DS1@8gauss`` ...).

    Examples
    --------
    >>> part_sensitivity("hmc5883l").label()
    '0.000917431 gauss per count (HMC5883L at 1.3gauss, datasheet)'
    >>> part_sensitivity("LSM9DS1@8G").per_count
    0.29
    """
    part, _, wanted = name.partition("@")
    found = next((key for key in PARTS if _key(key) == _key(part)), None)
    if found is None:
        raise InputError(
            f"no datasheet sensitivity for {part!r}; known parts: {', '.join(PARTS)} (or give e.g. counts:0.15uT)"
        )
    unit, ranges = PARTS[found]
    chosen = _range_key(wanted) if wanted else next(iter(ranges))
    if chosen not in ranges:
        raise InputError(
            f"{found} has no range {wanted!r}; its ranges are {', '.join(ranges)} (the first is its default)"
        )
    return Sensitivity(ranges[chosen], unit, f"{found} at {chosen}, datasheet")


def parse_units(text: str | None) -> tuple[str | None, Sensitivity | None]:
    """A ``--units`` text: a unit (``uT``, ``counts``, ...) and, for counts, their sensitivity.

    ``counts:0.15uT`` is 0.15 µT per count, ``counts:1090/gauss`` 1090 counts per gauss,
    ``counts:HMC5883L`` (or ``counts:HMC5883L@0.88gauss``) a part's datasheet gain.

    Examples
    --------
    >>> parse_units("counts:0.15uT")
    ('counts', Sensitivity(per_count=0.15, units='uT', part=''))
    >>> parse_units("counts:1000/gauss")[1].per_count
    0.001
    >>> parse_units("uT")
    ('uT', None)
    """
    if text is None:
        return None, None
    unit, colon, size = text.partition(":")
    unit = unit.strip()
    if not colon:
        return unit, None
    if unit != "counts":
        raise InputError(f"a sensitivity applies to counts (--units counts:{size}); {unit} is already a field unit")
    match = _VALUE.match(size)
    if match is None or match.group(3) not in FIELD_UNITS:
        if match is None and size.strip():
            return "counts", part_sensitivity(size.strip())
        raise InputError(
            f"--units counts:SIZE takes a field per count (counts:0.15uT), counts per unit (counts:1090/gauss) "
            f"or a part ({', '.join(PARTS)}); got {text!r}"
        )
    value = float(match.group(1))
    if value <= 0:
        raise InputError(f"a sensitivity must be positive; got {text!r}")
    return "counts", Sensitivity(1.0 / value if match.group(2) else value, match.group(3))
