"""A C header for rumbo's C library (``c/Rumbo``), with a block for x-io's Fusion.

The header defines the calibration three ways, all meaning ``calibrated = K (raw - b)``
with ``K`` row-major (``calibrated[i] = Σ_j K[i][j] (raw[j] - b[j])``), so no matrix is
ever transposed by hand:

- macros ``<PREFIX>_HARD_IRON_OFFSET``, ``<PREFIX>_SOFT_IRON_MATRIX`` and
  ``<PREFIX>_FIELD_STRENGTH`` (plain initialisers, for any firmware);
- ``static const RumboCalibration <name>`` for ``RumboCalibrationApply`` (it includes
  ``RumboCalibration.h``; define ``RUMBO_EXPORT_FUSION_ONLY`` to leave it out);
- when Fusion's headers were included first, ``<name>FusionHardIronOffset`` and
  ``<name>FusionSoftIronMatrix`` for ``FusionCalibrationMagnetic(raw, matrix, offset)``,
  which computes the same ``K (raw - b)``.

An accelerometer calibration is written with the accelerometer's names: macros
``<PREFIX>_OFFSET``, ``<PREFIX>_MATRIX`` and ``<PREFIX>_GRAVITY``, and for Fusion
``<name>FusionMisalignment``, ``<name>FusionSensitivity`` (ones) and ``<name>FusionOffset``
for ``FusionCalibrationInertial(raw, misalignment, sensitivity, offset)``, which computes
``misalignment · ((raw − offset) ∘ sensitivity)`` = ``K (raw − b)``. Its default name is
``rumboAccelerometerCalibration``, so it can be included beside a magnetometer's; give each
header its own ``name`` (``rumbo export --name``) for more: the include guard and every
symbol follow it.

Numbers are written with 9 significant digits, which round-trip every float32.
"""

from __future__ import annotations

import re

import numpy as np

from ..errors import InputError
from ..model import Calibration
from ._common import header_lines, refuse_interference

__all__ = ["format_c_header", "C_FLOAT_DIGITS", "DEFAULT_NAMES"]

#: Significant digits of each number: enough to round-trip a float32.
C_FLOAT_DIGITS = 9

_FLOAT32_MAX = float(np.finfo(np.float32).max)
_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9]*\Z")
_FUSION_ELEMENTS = (("xx", "xy", "xz"), ("yx", "yy", "yz"), ("zx", "zy", "zz"))


def _c_float(value: float) -> str:
    text = f"{float(value):.{C_FLOAT_DIGITS}g}"
    if text == "-0":
        text = "0"
    if "e" not in text and "." not in text:
        text += ".0"
    return text + "f"


def _macro_prefix(name: str) -> str:
    """``rumboCalibration`` → ``RUMBO_CALIBRATION``."""
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name).upper()


#: The default ``name`` per sensor.
DEFAULT_NAMES = {"magnetometer": "rumboCalibration", "accelerometer": "rumboAccelerometerCalibration"}


def format_c_header(calibration: Calibration, *, name: str | None = None) -> str:
    """The text of a C header defining ``calibration`` for the Rumbo C library and Fusion.

    Parameters
    ----------
    calibration : Calibration
        The calibration to export.
    name : str, optional
        Name of the ``RumboCalibration`` constant (letters and digits, starting with a
        letter); the macros take its upper-case form as prefix (``RUMBO_CALIBRATION_...``)
        and the include guard its prefix too. Default: :data:`DEFAULT_NAMES` of the sensor.

    Returns
    -------
    str
        The header, ending with a newline.

    Raises
    ------
    InputError
        If ``name`` is not a plain C identifier or a value does not fit in a C float.

    Examples
    --------
    >>> cal = Calibration([1.0, 2.0, 3.0], [[2.0, 0.5, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]])
    >>> text = format_c_header(cal)
    >>> print(next(line for line in text.splitlines() if "_SOFT_IRON_MATRIX {" in line))
    #define RUMBO_CALIBRATION_SOFT_IRON_MATRIX {{2.0f, 0.5f, 0.0f}, {0.0f, 2.0f, 0.0f}, {0.0f, 0.0f, 2.0f}}
    """
    refuse_interference(calibration, "the C header (the C library's RumboCalibrationApply takes no current)")
    name = DEFAULT_NAMES[calibration.sensor] if name is None else name
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise InputError(f"name must be a C identifier of letters and digits starting with a letter; got {name!r}")
    offset = np.asarray(calibration.hard_iron_offset, dtype=float)
    matrix = np.asarray(calibration.soft_iron_matrix, dtype=float)
    values = np.concatenate([offset, matrix.ravel(), [calibration.field_strength]])
    if not (np.all(np.isfinite(values)) and np.all(np.abs(values) <= _FLOAT32_MAX)):
        raise InputError("the calibration has a value that does not fit in a C float (32-bit); refit the calibration")
    prefix = _macro_prefix(name)
    offset_text = "{" + ", ".join(_c_float(v) for v in offset) + "}"
    matrix_text = "{" + ", ".join("{" + ", ".join(_c_float(v) for v in row) + "}" for row in matrix) + "}"
    accelerometer = calibration.sensor == "accelerometer"
    names = (
        {"offset": "OFFSET", "matrix": "MATRIX", "strength": "GRAVITY", "what": "accelerometer"}
        if accelerometer
        else {"offset": "HARD_IRON_OFFSET", "matrix": "SOFT_IRON_MATRIX", "strength": "FIELD_STRENGTH",
              "what": "magnetometer"}
    )  # fmt: skip
    fusion_offset = ", ".join(f".{axis} = {_c_float(v)}" for axis, v in zip("xyz", offset))
    fusion_matrix = ", ".join(
        f".{element} = {_c_float(matrix[i, j])}"
        for i, row in enumerate(_FUSION_ELEMENTS)
        for j, element in enumerate(row)
    )
    if accelerometer:
        fusion = [
            f"/** For FusionCalibrationInertial(raw, {name}FusionMisalignment, {name}FusionSensitivity, "
            f"{name}FusionOffset). */",
            f"static const FusionMatrix {name}FusionMisalignment = {{.element = {{{fusion_matrix}}}}};",
            f"static const FusionVector {name}FusionSensitivity = {{.axis = {{.x = 1.0f, .y = 1.0f, .z = 1.0f}}}};",
            f"static const FusionVector {name}FusionOffset = {{.axis = {{{fusion_offset}}}}};",
        ]
    else:
        fusion = [
            f"/** For FusionCalibrationMagnetic(raw, {name}FusionSoftIronMatrix, {name}FusionHardIronOffset). */",
            f"static const FusionVector {name}FusionHardIronOffset = {{.axis = {{{fusion_offset}}}}};",
            f"static const FusionMatrix {name}FusionSoftIronMatrix = {{.element = {{{fusion_matrix}}}}};",
        ]
    strength_words = "gravity" if accelerometer else "field strength"
    guard = f"{prefix}_EXPORTED_H"
    lines = [
        "/**",
        f" * @file {name}.h",
        f" * @brief {names['what'].capitalize()} calibration exported by rumbo (rumbo export --format c-header).",
        " */",
        "",
        *header_lines(calibration, f"{names['what']} calibration for the Rumbo C library and Fusion", "//"),
        "// K is row-major: calibrated[i] = sum over j of K[i][j] * (raw[j] - b[j])",
        f"// expected |calibrated| ({strength_words}): {_c_float(calibration.field_strength)[:-1]} {calibration.units}",
        "",
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "//------------------------------------------------------------------------------",
        "// Definitions",
        "",
        f"/** {'Offset' if accelerometer else 'Hard iron offset'} b, {calibration.raw_units}. */",
        f"#define {prefix}_{names['offset']} {offset_text}",
        "",
        f"/** {'Scale and misalignment' if accelerometer else 'Soft iron'} matrix K, row-major, "
        f"{calibration.units} per {calibration.raw_units}. */",
        f"#define {prefix}_{names['matrix']} {matrix_text}",
        "",
        f"/** Magnitude of a calibrated sample {'at rest' if accelerometer else 'in the calibration field'}, "
        f"{calibration.units}. */",
        f"#define {prefix}_{names['strength']} ({_c_float(calibration.field_strength)})",
        "",
        "#ifndef RUMBO_EXPORT_FUSION_ONLY",
        '#include "RumboCalibration.h"',
        "",
        "/** For RumboCalibrationApply(&" + name + ", raw, &calibrated). */",
        f"static const RumboCalibration {name} = {{.hardIronOffset = {prefix}_{names['offset']}, "
        f".softIronMatrix = {prefix}_{names['matrix']}}};",
        "#endif",
        "",
        "#if defined(FUSION_H) || defined(FUSION_MATH_H)",
        *fusion,
        "#endif",
        "",
        "#endif",
        "",
        "//------------------------------------------------------------------------------",
        "// End of file",
        "",
    ]
    return "\n".join(lines)
