"""ArduPilot compass parameters (a ``.parm`` file for Mission Planner / MAVProxy).

ArduPilot corrects each compass as ``C = s · D · (m + OFS) + MOT · x``
(``AP_Compass_Backend::correct_field``), with ``m``, ``OFS`` and ``C`` in milligauss,
``s = COMPASS_SCALE`` and ``D`` symmetric, ``DIA_X/Y/Z`` on its diagonal and
``ODI_X = D[0,1]``, ``ODI_Y = D[0,2]``, ``ODI_Z = D[1,2]``. So ``COMPASS_OFS = -b`` and
``s D = P``, the symmetric part of ``K``; rumbo writes ``s = 1``.

The motor compensation ``MOT · x`` is added *after* the matrix: ``x`` is the battery
current in amperes (``COMPASS_MOTCT 2``, ``AP::battery().current_amps``) or the throttle
from 0 to 1 (``COMPASS_MOTCT 1``, ``motors->get_throttle()``, which ``CTUN.ThO`` logs), and
``COMPASS_MOT_X/Y/Z`` is in milligauss per ampere (or at full throttle) in the corrected
frame. rumbo's ``P (m - b - d x)`` is that with ``MOT = -P d``. A calibration without a
motors' field leaves ``COMPASS_MOT*`` alone. The correction works in the board frame
after ``COMPASS_ORIENT``, which is also the frame of the ``MAG`` messages of a DataFlash log.

A calibration from motion (``--method motion``) carries the magnetometer's mounting in
``K = R S``: ``COMPASS_ORIENT`` is then the nearest right-angle rotation ``R₀`` (with
``OFS = -R₀ b`` and ``D`` the symmetric part of ``K R₀ᵀ``), or, when the fine angle left
is 0.5° or more, custom rotation 1 holding ``R`` whole (``COMPASS_ORIENT 101``,
``CUST_ROT1_ROLL/PITCH/YAW``), with which ``D = R S Rᵀ`` is exact.
"""

from __future__ import annotations

import numpy as np

from ..conventions import unit_scale
from ..errors import InputError
from ..model import Calibration
from ._common import header_lines, in_field_unit, mounting_form, number, symmetric_part

__all__ = ["format_ardupilot", "parameter_names"]

#: ArduPilot refuses to arm with a compass offset longer than COMPASS_OFFS_MAX (default 1800 mGauss).
OFFSETS_MAX_MGAUSS = 1800.0
#: The range ArduPilot documents for COMPASS_MOT_X/Y/Z (mGauss per ampere or at full throttle).
MOT_RANGE = 1000.0
#: COMPASS_MOTCT of each interference source.
MOTOR_COMPENSATION_TYPES = {"throttle": 1, "current": 2}


def parameter_names(instance: int) -> dict[str, str]:
    """Parameter name prefixes for compass ``instance`` (1, 2 or 3)."""
    if instance not in (1, 2, 3):
        raise InputError(f"ArduPilot compass instance must be 1, 2 or 3; got {instance}")
    suffix = "" if instance == 1 else str(instance)
    return {key: f"COMPASS_{key}{suffix}" for key in ("OFS", "DIA", "ODI", "SCALE", "MOT", "ORIENT")}


def format_ardupilot(calibration: Calibration, *, instance: int | None = None) -> str:
    """The ``COMPASS_*`` parameters as ``NAME,VALUE`` lines with ``#`` comments.

    Examples
    --------
    >>> cal = Calibration([100.0, -50.0, 20.0], np.eye(3), units="mgauss", raw_units="mgauss")
    >>> [line for line in format_ardupilot(cal).splitlines() if line.startswith("COMPASS_OFS")]
    ['COMPASS_OFS_X,-100', 'COMPASS_OFS_Y,50', 'COMPASS_OFS_Z,-20']
    """
    names = parameter_names(1 if instance is None else instance)
    board, mounting, orientation = mounting_form(calibration, board_frame=True, custom=True)
    symmetric, discarded = symmetric_part(board, "ArduPilot")
    form = in_field_unit(symmetric, "mgauss", "ArduPilot")
    offsets = -form.offset
    matrix = form.matrix
    title = "ArduPilot compass calibration: C = COMPASS_SCALE * D * (m + COMPASS_OFS)"
    if calibration.interference is not None:
        title += f" + COMPASS_MOT * {calibration.interference_source}"
    lines = header_lines(calibration, title)
    lines.append(f"# {discarded.message('ArduPilot')}")
    if form.note:
        lines.append(f"# note: {form.note}")
    if np.linalg.norm(offsets) > OFFSETS_MAX_MGAUSS:
        lines.append(
            f"# warning: offset length {np.linalg.norm(offsets):.0f} mGauss exceeds COMPASS_OFFS_MAX's default "
            f"{OFFSETS_MAX_MGAUSS:.0f}; ArduPilot will refuse to arm unless you raise it"
        )
    if calibration.interference is None:
        lines.append("# set COMPASS_MOT* after this calibration (motor compensation is applied on top)")
    for axis, value in zip("XYZ", offsets):
        lines.append(f"{names['OFS']}_{axis},{number(value)}")
    for axis, value in zip("XYZ", np.diag(matrix)):
        lines.append(f"{names['DIA']}_{axis},{number(value)}")
    for axis, value in zip("XYZ", (matrix[0, 1], matrix[0, 2], matrix[1, 2])):
        lines.append(f"{names['ODI']}_{axis},{number(value)}")
    lines.append(f"{names['SCALE']},1")
    if mounting is not None:
        lines += _orientation_lines(mounting, orientation, names["ORIENT"])
    if calibration.interference is not None:
        lines += _motor_lines(calibration, form.matrix, names["MOT"])
    return "\n".join(lines) + "\n"


def _orientation_lines(mounting, orientation: int, name: str) -> list[str]:
    """``COMPASS_ORIENT`` for a calibration from motion: the nearest right-angle rotation,
    or ArduPilot's first custom rotation holding the whole mounting when the fine angle is
    worth it (``CUST_ROT1_*``, firmware 4.3 on; shared with any other use of Custom 1)."""
    lines = [
        f"# mounting found from the gyroscope: {mounting.name} ({mounting.orientation}) and "
        f"{mounting.residual_deg:.2f} deg off it; COMPASS_ORIENT applies to an external compass (COMPASS_EXTERNAL 1)"
    ]
    if orientation == mounting.orientation:
        return lines + [f"{name},{orientation}"]
    lines.append("# the fine angle is kept as custom rotation 1 (COMPASS_ORIENT 101, ArduPilot 4.3 or later)")
    return lines + [
        f"{name},{orientation}",
        "CUST_ROT_ENABLE,1",
        f"CUST_ROT1_ROLL,{number(round(mounting.roll_deg, 3))}",
        f"CUST_ROT1_PITCH,{number(round(mounting.pitch_deg, 3))}",
        f"CUST_ROT1_YAW,{number(round(mounting.yaw_deg, 3))}",
    ]


def _motor_lines(calibration: Calibration, matrix: np.ndarray, name: str) -> list[str]:
    """``COMPASS_MOTCT`` and ``COMPASS_MOTn_X/Y/Z = -D d`` (mGauss per ampere or per full throttle)."""
    source = calibration.interference_source
    per_unit = calibration.interference * unit_scale(calibration.raw_units, "mgauss")
    motor = -matrix @ per_unit
    unit = "mGauss per ampere of battery current" if source == "current" else "mGauss at full throttle"
    lines = [
        f"# motor compensation: C += COMPASS_MOT * {'current (A)' if source == 'current' else 'throttle (0-1)'}, "
        f"after the offsets and the matrix; COMPASS_MOT in {unit}",
        "# COMPASS_MOTCT is shared by every compass: set the other compasses' COMPASS_MOTn for the same source",
    ]
    if source == "current":
        lines.append("# current-based compensation needs a battery monitor that measures current (BATT_MONITOR)")
    if np.abs(motor).max() > MOT_RANGE:
        lines.append(
            f"# warning: COMPASS_MOT reaches {np.abs(motor).max():.0f}, beyond the ±{MOT_RANGE:.0f} ArduPilot "
            "documents: the motors' field is very large; move the compass away from the power leads"
        )
    lines.append(f"COMPASS_MOTCT,{MOTOR_COMPENSATION_TYPES[source]}")
    lines += [f"{name}_{axis},{number(value)}" for axis, value in zip("XYZ", motor)]
    return lines
