"""PX4 magnetometer calibration parameters (a QGroundControl ``.params`` file).

PX4 corrects each magnetometer as ``C = S · (m - OFF)`` (``sensors::calibration::
Magnetometer::Correct``, before the ``CAL_MAGn_ROT`` rotation), with ``m`` and
``OFF = CAL_MAGn_XOFF/YOFF/ZOFF`` in gauss and ``S`` symmetric: ``CAL_MAGn_XSCALE/
YSCALE/ZSCALE`` on the diagonal, ``XODIAG = S[0,1]``, ``YODIAG = S[0,2]``,
``ZODIAG = S[1,2]``. So ``OFF = b`` and ``S = P``, the symmetric part of ``K``.

``CAL_MAGn_ID`` must hold the device id of the magnetometer the data came from (see
``sensor_mag.device_id`` in the ULog); PX4 ignores a calibration whose id does not match.

The motors' field: PX4 corrects ``C = S · ((m + p · COMP) - OFF)`` (``Correct``, with
``COMP = CAL_MAGn_XCOMP/YCOMP/ZCOMP``), adding the compensation to the raw reading
*before* the offset, where ``p`` is set by ``CAL_MAG_COMP_TYP`` in ``VehicleMagnetometer``:
2 (3) the current of ``battery_status`` instance 0 (1) in kiloamperes
(``current_a * 0.001``), 1 the throttle (0 to 1; the thrust setpoint in recent PX4,
applied only when armed). rumbo's ``P (m - b - d s)`` is that with ``COMP = -d`` in
gauss per kiloampere (``-1000 d`` per ampere) or in gauss at full throttle.

A calibration from motion (``--method motion``) carries the magnetometer's mounting in
``K = R S``; PX4 rotates after its correction, so ``CAL_MAGn_ROT`` is the nearest
right-angle rotation ``R₀`` and ``S`` the symmetric part of ``R₀ᵀ K`` (the fine angle
left is discarded, and said so).
"""

from __future__ import annotations

from ..conventions import unit_scale
from ..errors import InputError
from ..model import Calibration
from ._common import header_lines, in_field_unit, mounting_form, number, symmetric_part

__all__ = ["format_px4"]

_FLOAT = 9  # MAV_PARAM_TYPE_REAL32 in QGroundControl's parameter files
_INT32 = 6  # MAV_PARAM_TYPE_INT32
#: CAL_MAG_COMP_TYP of each interference source (current: battery_status instance 0).
COMPENSATION_TYPES = {"throttle": 1, "current": 2}
#: PX4's power signal per unit of rumbo's source: kiloamperes per ampere, throttle per throttle.
POWER_PER_SOURCE = {"current": 1e-3, "throttle": 1.0}


def format_px4(calibration: Calibration, *, instance: int | None = None) -> str:
    """The ``CAL_MAGn_*`` parameters in QGroundControl's tab-separated format.

    Examples
    --------
    >>> import numpy as np
    >>> cal = Calibration([0.1, -0.05, 0.2], np.eye(3), units="gauss", raw_units="gauss")
    >>> [line.split("\\t")[2:4] for line in format_px4(cal).splitlines() if "XOFF" in line]
    [['CAL_MAG0_XOFF', '0.1']]
    """
    index = 0 if instance is None else instance
    if index not in (0, 1, 2, 3):
        raise InputError(f"PX4 magnetometer instance must be 0 to 3 (CAL_MAG0..3); got {index}")
    sensor, mounting, orientation = mounting_form(calibration, board_frame=False, custom=False)
    symmetric, discarded = symmetric_part(sensor, "PX4")
    form = in_field_unit(symmetric, "gauss", "PX4")
    matrix = form.matrix
    prefix = f"CAL_MAG{index}_"
    formula = "S * (m - OFF)" if calibration.interference is None else "S * ((m + p * COMP) - OFF)"
    lines = header_lines(calibration, f"PX4 magnetometer calibration: C = {formula}, {prefix}*")
    lines.append(f"# {discarded.message('PX4')}")
    if form.note:
        lines.append(f"# note: {form.note}")
    lines += [
        f"# set {prefix}ID to this magnetometer's device id (sensor_mag.device_id); PX4 ignores a calibration",
        f"# whose id does not match the device. Check {prefix}ROT too.",
        "# Vehicle-Id\tComponent-Id\tName\tValue\tType",
    ]
    values = [(name, form.offset[k]) for k, name in enumerate(("XOFF", "YOFF", "ZOFF"))]
    values += [(name, matrix[k, k]) for k, name in enumerate(("XSCALE", "YSCALE", "ZSCALE"))]
    values += list(zip(("XODIAG", "YODIAG", "ZODIAG"), (matrix[0, 1], matrix[0, 2], matrix[1, 2])))
    if calibration.interference is not None:
        source = calibration.interference_source
        compensation = -calibration.interference * unit_scale(calibration.raw_units, "gauss") / POWER_PER_SOURCE[source]
        values += list(zip(("XCOMP", "YCOMP", "ZCOMP"), compensation))
        lines.insert(
            -1,
            "# motors' field: C = S * ((m + p * COMP) - OFF) with p the battery current in kA (CAL_MAG_COMP_TYP 2, "
            "battery_status instance 0; 3 for instance 1), COMP in gauss per kA"
            if source == "current"
            else "# motors' field: C = S * ((m + p * COMP) - OFF) with p the throttle 0-1 (CAL_MAG_COMP_TYP 1, "
            "applied when armed), COMP in gauss at full throttle",
        )
    lines += [f"1\t1\t{prefix}{name}\t{number(value)}\t{_FLOAT}" for name, value in values]
    if mounting is not None:
        lines.insert(
            -len(values) - 1,
            f"# mounting found from the gyroscope: {mounting.name} ({mounting.orientation}) and "
            f"{mounting.residual_deg:.2f} deg off it (PX4 has no place for the fine angle: it is the rotation discarded above)",
        )
        lines.append(f"1\t1\t{prefix}ROT\t{orientation}\t{_INT32}")
    if calibration.interference is not None:
        lines.append(f"1\t1\tCAL_MAG_COMP_TYP\t{COMPENSATION_TYPES[calibration.interference_source]}\t{_INT32}")
    return "\n".join(lines) + "\n"
