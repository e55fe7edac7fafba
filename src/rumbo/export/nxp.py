"""NXP sensor-fusion form (also what MotionCal sends to a board): ``V``, ``invW``, ``B``.

NXP's magnetic calibration corrects as ``Bc = invW · (Br - V)`` with ``Br`` and ``V`` in
µT, ``invW`` symmetric with determinant 1, and ``B`` the geomagnetic field strength in
µT, the magnitude of ``Bc``. rumbo's ``K = R P`` gives ``invW = P / cbrt(det P)``,
``V = b`` and ``B = field_strength / cbrt(det P)`` (the raw ellipsoid's mean radius).

MotionCal sends these as a 68-byte packet: bytes 117, 84; then little-endian float32
accelerometer offsets (3, zero), gyroscope offsets (3, zero), ``V`` (3), ``B``, and
``invW[0][0], [1][1], [2][2], [0][1], [0][2], [1][2]``; then a CRC-16 (polynomial
0xA001, initial 0xFFFF) of the first 66 bytes, low byte first.
"""

from __future__ import annotations

import struct

import numpy as np

from ..model import Calibration
from ._common import header_lines, in_field_unit, number, refuse_interference, symmetric_part

__all__ = ["nxp_parameters", "motioncal_packet", "crc16", "format_nxp"]


def nxp_parameters(calibration: Calibration) -> tuple[np.ndarray, np.ndarray, float]:
    """``(V, invW, B)`` in µT.

    Examples
    --------
    >>> cal = Calibration([10.0, 0.0, 0.0], np.diag([2.0, 2.0, 2.0]) / 50.0, raw_units="uT")
    >>> V, invW, B = nxp_parameters(cal)
    >>> V.tolist(), np.round(np.diag(invW), 12).tolist(), round(B, 9)
    ([10.0, 0.0, 0.0], [1.0, 1.0, 1.0], 25.0)
    """
    refuse_interference(calibration, "NXP's form")
    symmetric, _ = symmetric_part(calibration, "NXP")
    form = in_field_unit(symmetric, "uT", "NXP")
    size = float(np.cbrt(np.linalg.det(form.matrix)))
    strength = calibration.field_strength * form.scale
    return form.offset, form.matrix / size, strength / size


def crc16(data: bytes) -> int:
    """CRC-16 with the reflected polynomial 0xA001 and initial value 0xFFFF (as MotionCal).

    Examples
    --------
    >>> hex(crc16(b"123456789"))
    '0x4b37'
    """
    crc = 0xFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc


def motioncal_packet(calibration: Calibration) -> bytes:
    """The 68-byte calibration packet MotionCal sends to the board."""
    offset, inverse, strength = nxp_parameters(calibration)
    values = [0.0] * 6 + list(offset) + [strength]
    values += [inverse[0, 0], inverse[1, 1], inverse[2, 2], inverse[0, 1], inverse[0, 2], inverse[1, 2]]
    body = bytes([117, 84]) + struct.pack("<16f", *values)
    return body + struct.pack("<H", crc16(body))


def format_nxp(calibration: Calibration) -> str:
    """``V``, ``invW``, ``B`` and the MotionCal packet in hexadecimal."""
    _, discarded = symmetric_part(calibration, "NXP")
    offset, inverse, strength = nxp_parameters(calibration)
    lines = header_lines(calibration, "NXP sensor fusion magnetic calibration: Bc = invW * (Br - V), uT")
    lines.append(f"# {discarded.message('NXP')}")
    lines.append(f"V = {' '.join(number(v) for v in offset)}")
    lines += [f"invW[{i}] = {' '.join(number(v) for v in inverse[i])}" for i in range(3)]
    lines.append(f"B = {number(strength)}")
    lines.append(f"# MotionCal packet (68 bytes, float32 little-endian, CRC-16): {motioncal_packet(calibration).hex()}")
    return "\n".join(lines) + "\n"
