"""PX4 magnetometer calibration parameters (a QGroundControl ``.params`` file).

PX4 corrects each magnetometer as ``C = S · (m - OFF)`` (``sensors::calibration::
Magnetometer::Correct``, before the ``CAL_MAGn_ROT`` rotation), with ``m`` and
``OFF = CAL_MAGn_XOFF/YOFF/ZOFF`` in gauss and ``S`` symmetric: ``CAL_MAGn_XSCALE/
YSCALE/ZSCALE`` on the diagonal, ``XODIAG = S[0,1]``, ``YODIAG = S[0,2]``,
``ZODIAG = S[1,2]``. So ``OFF = b`` and ``S = P``, the symmetric part of ``K``.

``CAL_MAGn_ID`` must hold the device id of the magnetometer the data came from (see
``sensor_mag.device_id`` in the ULog); PX4 ignores a calibration whose id does not match.
"""

from __future__ import annotations

from ..errors import InputError
from ..model import Calibration
from ._common import header_lines, in_field_unit, number, symmetric_part

__all__ = ["format_px4"]

_FLOAT = 9  # MAV_PARAM_TYPE_REAL32 in QGroundControl's parameter files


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
    symmetric, discarded = symmetric_part(calibration, "PX4")
    form = in_field_unit(symmetric, "gauss", "PX4")
    matrix = form.matrix
    prefix = f"CAL_MAG{index}_"
    lines = header_lines(calibration, f"PX4 magnetometer calibration: C = S * (m - OFF), {prefix}*")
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
    lines += [f"1\t1\t{prefix}{name}\t{number(value)}\t{_FLOAT}" for name, value in values]
    return "\n".join(lines) + "\n"
