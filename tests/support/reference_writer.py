"""Simulated logs whose reference attitude is written in a chosen convention (issue 26)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from rumbo.conventions import _TO_NED as TO_NED
from rumbo.conventions import Frame, ReferenceConvention, body_frame_matrix
from rumbo.io import write_delimited
from rumbo.sim import Accelerometer, Magnetometer, simulate_recording
from rumbo.sim.gyroscope import Gyroscope


def encode(attitude: Rotation, convention: ReferenceConvention) -> np.ndarray:
    """Body FRD → NED attitudes written in ``convention`` (N×4): R_given = T_worldᵀ · R · M_body."""
    matrix = TO_NED[Frame(convention.world)].T @ attitude.as_matrix() @ body_frame_matrix(convention.body or "frd")
    given = Rotation.from_matrix(matrix)
    if not convention.body_to_world:
        given = given.inv()
    xyzw = given.as_quat()
    return xyzw[:, [3, 0, 1, 2]] if convention.scalar_first else xyzw


def recording(
    n: int = 1500, seed: int = 1, rate_hz: float = 50.0, *, hard_iron=(10.0, -5.0, 3.0), noise=0.1, gyro_noise=0.001
):
    """A hand-tumbled recording with accelerometer (g) and gyroscope (rad/s)."""
    return simulate_recording(
        Magnetometer(hard_iron=hard_iron, noise=noise),
        accelerometer=Accelerometer(noise=0.002, gravity=1.0),
        gyroscope=Gyroscope(noise=gyro_noise),
        n=n,
        attitude="tumble",
        rate_hz=rate_hz,
        seed=seed,
    )


def write_reference_log(path, convention: str, *, body_frame: str = "frd", rec=None):
    """A CSV of t, m, a, g (in ``body_frame``) and reference_qw..qz written in ``convention``."""
    rec = recording() if rec is None else rec
    body = body_frame_matrix(body_frame)  # v_frd = M v
    q = encode(rec.attitude, ReferenceConvention.parse(convention).with_body(body_frame))
    columns = {"t": rec.time}
    for prefix, values in (("m", rec.magnetometer), ("a", rec.accelerometer), ("g", rec.gyroscope)):
        turned = values @ body  # (Mᵀ v_frd)ᵀ
        columns.update({f"{prefix}{axis}": turned[:, k] for k, axis in enumerate("xyz")})
    columns.update({f"reference_q{axis}": q[:, k] for k, axis in enumerate("wxyz")})
    write_delimited(path, columns)
    return rec
