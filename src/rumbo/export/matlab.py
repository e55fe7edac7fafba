"""MATLAB ``magcal`` form: ``C = (D - b) * A`` with samples as rows.

MATLAB's ``[A, b, expmfs] = magcal(D)`` returns a 3×3 ``A``, a 1×3 ``b`` and the
expected field strength ``expmfs``; the data are corrected as ``(D - b) * A``. With
rumbo's ``c = K (m - b)`` on column vectors that is ``A = Kᵀ`` and the same ``b``;
``expmfs`` is the calibration's ``field_strength`` (in its output unit). The full
matrix is kept, rotation included.
"""

from __future__ import annotations

import numpy as np

from ..model import Calibration
from ._common import header_lines, number, refuse_interference

__all__ = ["format_matlab"]


def _matrix(values: np.ndarray) -> str:
    rows = ["  ".join(number(value) for value in row) for row in np.atleast_2d(values)]
    return "[" + "; ".join(rows) + "]"


def format_matlab(calibration: Calibration) -> str:
    """A MATLAB/Octave script defining ``A``, ``b`` and ``expmfs``.

    Examples
    --------
    >>> cal = Calibration([1.0, 2.0, 3.0], [[2.0, 1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]])
    >>> print(format_matlab(cal).splitlines()[-3])
    A = [2  0  0; 1  2  0; 0  0  2];
    """
    refuse_interference(calibration, "MATLAB's magcal form")
    lines = header_lines(calibration, "MATLAB magcal form: C = (D - b) * A, one sample per row of D", "%")
    lines += [
        f"% b in {calibration.raw_units}; C and expmfs in {calibration.units}",
        f"A = {_matrix(calibration.soft_iron_matrix.T)};",
        f"b = {_matrix(calibration.hard_iron_offset)};",
        f"expmfs = {number(calibration.field_strength)};",
    ]
    return "\n".join(lines) + "\n"
