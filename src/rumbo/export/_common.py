"""What every exporter needs: the calibration in the target's units, and its symmetric part.

Targets apply a correction in a physical unit (ArduPilot milligauss, PX4 gauss, NXP µT).
:func:`in_field_unit` rewrites ``c = K (m - b)`` for raw samples and output in that unit;
a calibration of counts needs their size (``raw_sensitivity``, from ``--units
counts:0.15uT`` or a part's datasheet gain): the target's driver scales the counts into
its unit before the correction, and so does the exported offset.
A calibration whose output is ``normalised`` (unit sphere) is first rescaled by
``1 / cbrt(det K)``, so its output keeps the raw ellipsoid's mean radius: the Earth's
field in the raw unit, which is what the targets' health checks expect.

Targets that store only a symmetric matrix get the symmetric polar factor ``P`` of
``K = R P``; :func:`symmetric_part` says how large the discarded rotation ``R`` is.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from ..conventions import FIELD_UNITS, unit_scale
from ..errors import InputError
from ..model import Calibration

__all__ = [
    "FieldForm",
    "DiscardedRotation",
    "in_field_unit",
    "symmetric_part",
    "number",
    "header_lines",
    "refuse_interference",
]


@dataclasses.dataclass(frozen=True)
class FieldForm:
    """``output = matrix @ (raw - offset)``, raw and output both in ``unit``.

    ``scale`` is the factor from :meth:`Calibration.apply`'s output to this output.
    """

    offset: np.ndarray
    matrix: np.ndarray
    unit: str
    scale: float
    note: str = ""


@dataclasses.dataclass(frozen=True)
class DiscardedRotation:
    """The rotation ``R`` of ``K = R P`` that a symmetric-only target cannot hold.

    ``angle_deg`` is its size; ``level_heading_deg`` its turn about the body z axis, the
    heading error it causes for a level vehicle (in other attitudes up to ``angle_deg``).
    """

    angle_deg: float
    level_heading_deg: float

    def message(self, target: str) -> str:
        """One sentence for the user."""
        return (
            f"{target} holds only a symmetric matrix: the calibration's rotation of {self.angle_deg:.2f} deg "
            f"was discarded; it shifts heading by {self.level_heading_deg:+.2f} deg when level "
            f"and by up to {self.angle_deg:.2f} deg in other attitudes"
        )


def in_field_unit(calibration: Calibration, unit: str, target: str) -> FieldForm:
    """The calibration for raw samples and output in ``unit`` (see the module notes).

    Examples
    --------
    >>> cal = Calibration([100.0, 0.0, 0.0], np.eye(3) * 2.0, units="mgauss", raw_units="mgauss")
    >>> form = in_field_unit(cal, "gauss", "PX4")
    >>> form.offset, float(form.matrix[0, 0]), form.scale
    (array([0.1, 0. , 0. ]), 2.0, 0.001)
    """
    if calibration.raw_units == "counts" and calibration.raw_sensitivity is not None:
        raw_scale = calibration.raw_sensitivity.scale_to(unit)
    elif calibration.raw_units in FIELD_UNITS:
        raw_scale = unit_scale(calibration.raw_units, unit)
    else:
        raise InputError(
            f"{target} works in a field unit ({unit}), but this calibration's raw samples are {calibration.raw_units} of unknown "
            "size; refit with the counts' size stated: --units counts:SIZE with the sensor's datasheet sensitivity "
            "(e.g. counts:0.15uT for an ICM-20948, counts:1090/gauss) or its part name (e.g. counts:HMC5883L; "
            "see rumbo fit --help), or with --units uT if the log is already in a field unit"
        )
    offset = calibration.hard_iron_offset * raw_scale
    matrix = calibration.soft_iron_matrix
    if calibration.units in FIELD_UNITS:
        scale = unit_scale(calibration.units, unit)
        note = ""
    else:
        scale = raw_scale / np.cbrt(abs(np.linalg.det(matrix)))
        note = (
            f"the calibration's output is {calibration.units}; it was rescaled so that {target} sees the "
            f"field at the raw data's mean radius, in {unit}"
        )
    return FieldForm(offset=offset, matrix=matrix * scale / raw_scale, unit=unit, scale=float(scale), note=note)


def symmetric_part(calibration: Calibration, target: str) -> tuple[Calibration, DiscardedRotation]:
    """``(P, discarded R)`` of ``K = R P``; a mirroring ``K`` (det < 0) cannot be exported,
    nor an accelerometer calibration (these targets' parameters are the compass's)."""
    if calibration.sensor != "magnetometer":
        raise InputError(
            f"this is an {calibration.sensor} calibration, and {target}'s parameters written here are the compass's; "
            "export it as json, c-header, matlab or uquad"
        )
    if calibration.is_reflection:
        raise InputError(
            f"the calibration mirrors the sensor frame (det K < 0), which {target} cannot represent; "
            "check the axis order of the log (e.g. the HMC5883L's X, Z, Y registers)"
        )
    rotation, _ = calibration.polar()
    vector = Rotation.from_matrix(rotation).as_rotvec(degrees=True)
    discarded = DiscardedRotation(angle_deg=float(np.linalg.norm(vector)), level_heading_deg=float(vector[2]))
    return calibration.symmetric(), discarded


def number(value: float) -> str:
    """A float with 10 significant digits (more than float32 firmware keeps).

    Examples
    --------
    >>> number(1 / 3), number(-2.0)
    ('0.3333333333', '-2')
    """
    text = f"{float(value):.10g}"
    return "0" if text == "-0" else text


def header_lines(calibration: Calibration, title: str, comment: str = "#") -> list[str]:
    """Comment lines naming what was exported and from what."""
    lines = [
        f"{comment} {title}",
        f"{comment} written by rumbo from a calibration fitted as {calibration.method or 'unspecified'}",
        f"{comment} rumbo model: calibrated = K (raw - b{' - d s' if calibration.interference is not None else ''}), "
        f"raw in {calibration.raw_units}, output in {calibration.units}",
    ]
    if calibration.raw_sensitivity is not None:
        lines.append(f"{comment} raw counts of {calibration.raw_sensitivity.label()}")
    return lines


def refuse_interference(calibration: Calibration, target: str) -> None:
    """Refuse a calibration with a motors' field for a ``target`` that has no term for it."""
    if calibration.interference is not None:
        raise InputError(
            f"{target} has no term for the motors' field this calibration removes in proportion to the "
            f"{calibration.interference_source}: export it to ardupilot, px4 or json, or refit without --compensate"
        )


#: A mounting's fine angle (deg) from which ArduPilot gets a custom rotation instead of the
#: nearest right-angle one (whose leftover would otherwise be discarded).
CUSTOM_ROTATION_FROM_DEG = 0.5


def mounting_form(calibration: Calibration, *, board_frame: bool, custom: bool):
    """For a calibration from motion (``method`` ``motion/...``, whose ``K = R S`` turns the
    field into the IMU's frame): ``(calibration for the target's frame, Mounting, rotation
    used)``, or ``(calibration, None, None)`` for any other calibration.

    ``board_frame``: the target rotates the raw reading by its orientation *before* its
    correction (ArduPilot): ``K' = K R₀ᵀ``, ``b' = R₀ b``. Otherwise it corrects in the
    sensor's frame and rotates after (PX4): ``K' = R₀ᵀ K``. ``custom``: the target can take
    the whole mounting as its orientation when the fine angle is worth it."""
    import dataclasses

    from ..mounting import CUSTOM_ROTATION, mounting_of, orientation_matrix

    if not calibration.method.startswith("motion"):
        return calibration, None, None
    mounting = mounting_of(calibration.soft_iron_matrix)
    use_custom = custom and mounting.residual_deg >= CUSTOM_ROTATION_FROM_DEG
    rotation = mounting.rotation if use_custom else orientation_matrix(mounting.orientation)
    matrix = calibration.soft_iron_matrix
    if board_frame:
        form = dataclasses.replace(
            calibration, soft_iron_matrix=matrix @ rotation.T, hard_iron_offset=rotation @ calibration.hard_iron_offset
        )
    else:
        form = dataclasses.replace(calibration, soft_iron_matrix=rotation.T @ matrix)
    return form, mounting, (CUSTOM_ROTATION if use_custom else mounting.orientation)
