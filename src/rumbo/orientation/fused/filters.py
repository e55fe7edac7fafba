"""The two fusion filters, each behind one function that speaks rumbo's conventions.

Every conversion between rumbo's frames and units and a filter's is made here, once:

- **VQF** (Laidig & Seel 2023, the ``vqf`` package): world ENU (z up), any right-handed body
  frame, gyroscope in rad/s, accelerometer in m/s² (specific force: +g up at rest),
  magnetometer in any unit (its disturbance checks are relative to the field's own size).
  rumbo's FRD samples are turned to the z-up FLU body frame (``FLU_TO_FRD`` is its own
  inverse), the accelerometer multiplied by standard gravity, and VQF's FLU → ENU quaternion
  converted by :func:`rumbo.conventions.flu_enu_to_frd_ned`; its bias estimate comes back
  to FRD the same way. ``offlineVQF`` (acausal: it runs forward and backward over the
  whole log) for a log; its ``VQF`` class, sample by sample, for what a vehicle would
  have computed in flight.
- **Fusion** (x-io Technologies' revised AHRS, the ``imufusion`` package), run as in x-io's
  own example: its ``Bias`` (gyroscope offset from stationary periods) then its ``Ahrs``,
  gyroscope in °/s, accelerometer in g. It runs with the NWU convention on the z-up FLU body
  (a level board reads +1 g on z, as in x-io's examples; imufusion 1.3's NED convention takes
  the accelerometer with the opposite sign of specific force), and its FLU → NWU quaternion
  becomes FRD → NED by the same 180° turn about x at both ends (``NWU_TO_NED = FLU_TO_FRD``):
  (w, x, y, z) → (w, x, −y, −z). Each Fusion update corrects its estimate with the
  accelerometer and magnetometer, then integrates the rate it is given: so update k gets
  sample k's accelerometer and magnetometer with the rate over the *next* step (sample k+1's),
  and rumbo reports its quaternion turned back by that step, ``q_k ⊗ exp(−ω_{k+1} Δt_{k+1})``:
  the estimate at ``t_k`` corrected by sample k. (Fed sample k's rate, as its examples do,
  Fusion's output leads the motion by up to a step, |ω|·Δt: 0.9° at 90°/s and 100 Hz.)
  Settings are x-io's recommendations (gain 0.5, rejection thresholds 10°, rejection timeout
  5 s); the gyroscope's range is unknown to rumbo, so overrange recovery is off. It computes
  in float32.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..._optional import require
from ...conventions import STANDARD_GRAVITY, flu_enu_to_frd_ned, flu_to_frd

__all__ = ["FilterOutput", "run_vqf", "run_fusion", "FUSION_GAIN", "FUSION_REJECTION_DEG", "FUSION_TIMEOUT_S"]

#: Fusion's gain (x-io: "appropriate for most applications"): the accelerometer and
#: magnetometer correct the gyroscope with a time constant of about 1 / gain = 2 s.
FUSION_GAIN = 0.5
#: Fusion ignores the accelerometer (magnetometer) when it disagrees with the estimate by more than this.
FUSION_REJECTION_DEG = 10.0
#: ... for at most this long before it trusts them again.
FUSION_TIMEOUT_S = 5.0

_FEATURE = "fused orientation (--filter {})"


@dataclasses.dataclass(frozen=True, eq=False)
class FilterOutput:
    """What a filter says about each sample of one uninterrupted stretch.

    Attributes
    ----------
    quaternion : ndarray, shape (N, 4)
        Body FRD → NED (magnetic north), w x y z, ``w >= 0``.
    magnetic_disturbance : ndarray of bool, shape (N,)
        Where the filter judged the field disturbed and left it out.
    gyroscope_bias : ndarray, shape (N, 3)
        The filter's estimate of the gyroscope's offset, rad/s, body FRD.
    rest : ndarray of bool, shape (N,) or None
        Where the filter detected rest (VQF only).
    """

    quaternion: np.ndarray
    magnetic_disturbance: np.ndarray
    gyroscope_bias: np.ndarray
    rest: np.ndarray | None = None


def run_vqf(
    gyroscope: np.ndarray,
    accelerometer_g: np.ndarray,
    magnetometer: np.ndarray,
    period: float,
    *,
    causal: bool = False,
) -> FilterOutput:
    """VQF over one stretch of FRD samples (gyroscope rad/s, accelerometer g, magnetometer any unit)
    at the fixed sampling time ``period`` (s); ``causal`` runs its ``VQF`` class sample by sample
    instead of ``offlineVQF``."""
    vqf = require("vqf", "fusion", _FEATURE.format("vqf"))
    gyr = np.ascontiguousarray(flu_to_frd(gyroscope))  # FRD → FLU: the same 180° turn about x
    acc = np.ascontiguousarray(flu_to_frd(accelerometer_g) * STANDARD_GRAVITY)
    mag = np.ascontiguousarray(flu_to_frd(magnetometer))
    if causal:
        out = vqf.VQF(float(period)).updateBatch(gyr, acc, mag)
    else:
        out = vqf.offlineVQF(gyr, acc, mag, float(period), None)
    return FilterOutput(
        quaternion=flu_enu_to_frd_ned(out["quat9D"]),
        magnetic_disturbance=np.asarray(out["magDistDetected"], dtype=bool),
        gyroscope_bias=flu_to_frd(out["bias"]),
        rest=np.asarray(out["restDetected"], dtype=bool),
    )


def run_fusion(
    gyroscope: np.ndarray, accelerometer_g: np.ndarray, magnetometer: np.ndarray, steps: np.ndarray
) -> FilterOutput:
    """x-io's Fusion (``Bias`` then ``Ahrs``, NED convention) over one stretch of FRD samples,
    each integrated over its own step (s)."""
    imufusion = require("imufusion", "fusion", _FEATURE.format("fusion"))
    period = float(np.median(steps))
    bias = imufusion.Bias()
    bias.set_settings(imufusion.BiasSettings(sample_rate=1.0 / period))
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(
        imufusion.AhrsSettings(
            sample_rate=1.0 / period,
            convention=imufusion.CONVENTION_NWU,
            gain=FUSION_GAIN,
            gyroscope_range=0.0,
            acceleration_rejection=FUSION_REJECTION_DEG,
            magnetic_rejection=FUSION_REJECTION_DEG,
            rejection_timeout=FUSION_TIMEOUT_S,
        )
    )
    n = gyroscope.shape[0]
    quaternion = np.empty((n, 4))
    ignored = np.zeros(n, dtype=bool)
    offset = np.empty((n, 3))
    following = np.r_[1:n, n - 1]  # the next step's rate and length (the last sample's own for the last)
    rate_dps = np.degrees(flu_to_frd(gyroscope))[following]  # FRD → FLU
    next_steps = np.asarray(steps, dtype=float)[following]
    accelerometer = flu_to_frd(accelerometer_g)
    field = flu_to_frd(magnetometer)
    for k in range(n):
        corrected = bias.update(rate_dps[k])
        ahrs.set_sample_period(float(next_steps[k]))
        ahrs.update(corrected, accelerometer[k], field[k])
        quaternion[k] = ahrs.get_quaternion()
        ignored[k] = ahrs.get_internal_states().magnetometer_ignored
        offset[k] = bias.get_offset()
    from scipy.spatial.transform import Rotation  # here, so importing the filters costs no scipy

    step_back = Rotation.from_rotvec(-np.radians(rate_dps - offset) * next_steps[:, None])
    attitude = Rotation.from_quat(quaternion[:, [1, 2, 3, 0]]) * step_back  # normalised: float32 inside
    flu_nwu = attitude.as_quat()[:, [3, 0, 1, 2]]
    frd_ned = flu_nwu * np.array([1.0, 1.0, -1.0, -1.0])  # F R F with F = diag(1, -1, -1)
    frd_ned *= np.where(frd_ned[:, :1] < 0, -1.0, 1.0)
    return FilterOutput(quaternion=frd_ned, magnetic_disturbance=ignored, gyroscope_bias=np.radians(flu_to_frd(offset)))
