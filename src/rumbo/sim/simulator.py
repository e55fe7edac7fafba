"""A magnetometer, accelerometer and gyroscope simulator with known truth.

Frames follow :mod:`rumbo.conventions`: body FRD, world NED, and an attitude ``R`` that
maps body vectors to world vectors. A sensor reads

    raw = gain · D · field_body + hard_iron + current · field_per_ampere + noise,
    D = diag(scale) · T · Mᵀ · S

where ``T`` (lower triangular) holds the axes' non-orthogonality, ``M`` the rotation of
the sensor relative to the body, and ``S`` soft iron fixed to the body. Readings are
then quantised and clipped as a real sensor's would be. The current term is the motors'
field (:mod:`rumbo.sim.flight`), zero unless a recording has motors; the gyroscope reads
the rate between consecutive attitudes (:mod:`rumbo.sim.gyroscope`). Everything is
reproducible from ``seed``.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputError
from ..model import Calibration
from .flight import Motors, flight_attitude, flight_throttle
from .gyroscope import Gyroscope

__all__ = [
    "Magnetometer",
    "Accelerometer",
    "Recording",
    "simulate_recording",
    "tilt_limited",
    "tumbling",
    "seed_table_positions",
    "recording_columns",
    "seed_experiment",
    "SEED_MAGNETOMETER",
    "MONTEVIDEO_2012_FIELD_NED_UT",
    "SEED_TABLE_POSES_DEG",
]

#: The Earth's field at Montevideo (34.90° S, 56.16° W, sea level) on 2012-07-01 from
#: WMM2010, in µT (north, east, down): 23.06 µT total, inclination −39.9°,
#: declination −9.83°.
MONTEVIDEO_2012_FIELD_NED_UT = (17.4369, -3.0207, -14.7896)

#: The seed's 18 table positions as (yaw, pitch, roll) in degrees, ZYX, from its
#: tables 1.3/1.4 (yaw relative to true north). Positions 1–6 stand the board on its
#: tail (pitch −90°), 7–12 on its side (roll 90°), 13–18 upside down (roll 180°).
SEED_TABLE_POSES_DEG = (
    (-101.39, -90.0, 0.0), (-71.39, -90.0, 0.0), (-56.39, -90.0, 0.0),
    (-41.39, -90.0, 0.0), (-11.39, -90.0, 0.0), (78.61, -90.0, 0.0),
    (-101.39, 0.0, 90.0), (-71.39, 0.0, 90.0), (-56.39, 0.0, 90.0),
    (-41.39, 0.0, 90.0), (-11.39, 0.0, 90.0), (78.61, 0.0, 90.0),
    (168.61, 0.0, 180.0), (-161.39, 0.0, 180.0), (-146.39, 0.0, 180.0),
    (-131.39, 0.0, 180.0), (-101.39, 0.0, 180.0), (-11.39, 0.0, 180.0),
)  # fmt: skip


def _vector(values: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=float).reshape(-1)
    if array.shape != (3,) or not np.isfinite(array).all():
        raise InputError(f"{name} must be three finite numbers; got {values!r}")
    return array


def _nonorthogonality(angles_deg: np.ndarray) -> np.ndarray:
    """Sensor axes (rows) with y tilted toward x by a0, z toward x by a1 and toward y by a2."""
    a = np.radians(angles_deg)
    sx, sy = np.sin(a[1]), np.sin(a[2])
    return np.array([[1.0, 0.0, 0.0], [np.sin(a[0]), np.cos(a[0]), 0.0], [sx, sy, np.sqrt(1.0 - sx * sx - sy * sy)]])


@dataclasses.dataclass(frozen=True)
class Magnetometer:
    """A distorted 3-axis magnetometer.

    Parameters
    ----------
    hard_iron : 3 floats, default zeros
        Offset in raw units (counts).
    scale : 3 floats, default ones
        Per-axis gain error (1 = nominal).
    nonorthogonality_deg : 3 floats, default zeros
        Skew of the sensor axes: y toward x, z toward x, z toward y.
    misalignment_deg : 3 floats, default zeros
        Rotation vector (degrees) of the sensor frame relative to the body frame.
    soft_iron : 3×3, default identity
        Soft-iron distortion fixed to the body, applied to the body-frame field.
    gain : float, default 1.0
        Raw units per field unit (e.g. counts per µT).
    noise : float, default 0.0
        Standard deviation of white Gaussian noise per axis, in raw units.
    quantise : bool, default False
        Round readings to whole counts.
    saturation : float, optional
        Readings are clipped to ``[-saturation, saturation]`` raw units.
    """

    hard_iron: Sequence[float] = (0.0, 0.0, 0.0)
    scale: Sequence[float] = (1.0, 1.0, 1.0)
    nonorthogonality_deg: Sequence[float] = (0.0, 0.0, 0.0)
    misalignment_deg: Sequence[float] = (0.0, 0.0, 0.0)
    soft_iron: Sequence[Sequence[float]] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    gain: float = 1.0
    noise: float = 0.0
    quantise: bool = False
    saturation: float | None = None

    @property
    def distortion(self) -> np.ndarray:
        """``D``, mapping the body-frame field to (offset-free, noise-free) raw readings / gain."""
        misalignment = Rotation.from_rotvec(np.radians(_vector(self.misalignment_deg, "misalignment_deg")))
        return (
            np.diag(_vector(self.scale, "scale"))
            @ _nonorthogonality(_vector(self.nonorthogonality_deg, "nonorthogonality_deg"))
            @ misalignment.as_matrix().T
            @ np.asarray(self.soft_iron, dtype=float)
        )

    def read(self, field_body: np.ndarray, rng: np.random.Generator, offsets: np.ndarray | None = None) -> np.ndarray:
        """Raw readings of body-frame field vectors (N×3); ``offsets`` (N×3, raw units) are
        added before the noise, rounding and clipping (the motors' field)."""
        raw = self.gain * field_body @ self.distortion.T + _vector(self.hard_iron, "hard_iron")
        if offsets is not None:
            raw = raw + offsets
        if self.noise:
            raw = raw + rng.normal(0.0, self.noise, raw.shape)
        if self.quantise:
            raw = np.round(raw)
        if self.saturation is not None:
            raw = np.clip(raw, -self.saturation, self.saturation)
        return raw

    def true_calibration(
        self, field_strength: float = 1.0, *, earth_field: float = 1.0, units: str = "normalised"
    ) -> Calibration:
        """The calibration that returns the body-frame field scaled to ``field_strength``.

        ``earth_field`` is the magnitude of the simulated Earth field (in field units).
        """
        matrix = np.linalg.inv(self.distortion) * (field_strength / (self.gain * earth_field))
        return Calibration(
            hard_iron_offset=_vector(self.hard_iron, "hard_iron"),
            soft_iron_matrix=matrix,
            field_strength=field_strength,
            units=units,
            method="truth (simulator)",
        )


@dataclasses.dataclass(frozen=True)
class Accelerometer:
    """A 3-axis accelerometer reading specific force (level and at rest: (0, 0, −g)).

    Parameters
    ----------
    bias : 3 floats, default zeros
        Offset in output units.
    scale : 3 floats, default ones
        Per-axis gain error.
    noise : float, default 0.0
        White noise standard deviation in output units.
    gravity : float, default 1.0
        Size of 1 g in output units (1.0 for g, 9.80665 for m/s²).
    """

    bias: Sequence[float] = (0.0, 0.0, 0.0)
    scale: Sequence[float] = (1.0, 1.0, 1.0)
    noise: float = 0.0
    gravity: float = 1.0

    def read(
        self, attitude: Rotation, rng: np.random.Generator, linear_acceleration: np.ndarray | None = None
    ) -> np.ndarray:
        """Readings for body→world attitudes, plus optional world-frame linear acceleration (in g)."""
        specific_force_world = np.tile([0.0, 0.0, -1.0], (len(attitude), 1))
        if linear_acceleration is not None:
            specific_force_world = specific_force_world + linear_acceleration
        body = attitude.inv().apply(specific_force_world) * self.gravity
        reading = body * _vector(self.scale, "scale") + _vector(self.bias, "bias")
        if self.noise:
            reading = reading + rng.normal(0.0, self.noise, reading.shape)
        return reading


def tilt_limited(n: int, max_tilt_deg: float = 180.0, *, seed: int | np.random.Generator | None = 0) -> Rotation:
    """``n`` attitudes with uniform yaw and the body z axis within ``max_tilt_deg`` of down.

    ``max_tilt_deg=180`` is the whole sphere (uniformly distributed); 30 is a vehicle
    that only tilts ±30°; ``180 - c`` leaves a cap of half-angle ``c`` unvisited.
    """
    if not 0.0 < max_tilt_deg <= 180.0:
        raise InputError(f"max_tilt_deg must be in (0, 180]; got {max_tilt_deg}")
    rng = np.random.default_rng(seed)
    yaw = rng.uniform(0.0, 2 * np.pi, n)
    cos_tilt = rng.uniform(np.cos(np.radians(max_tilt_deg)), 1.0, n)
    tilt = np.arccos(cos_tilt)
    azimuth = rng.uniform(0.0, 2 * np.pi, n)
    axis = np.column_stack([np.cos(azimuth), np.sin(azimuth), np.zeros(n)])
    return Rotation.from_rotvec(axis * tilt[:, None]) * Rotation.from_euler("z", yaw[:, None])


def tumbling(
    n: int, *, rate_hz: float = 50.0, angular_rate_dps: float = 90.0, seed: int | np.random.Generator | None = 0
) -> Rotation:
    """A smooth hand-tumbled path: angular velocity a random walk of about ``angular_rate_dps``."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate_hz
    rate = np.radians(angular_rate_dps)
    omega = np.zeros(3)
    steps = np.empty((n, 3))
    correlation = np.exp(-dt / 1.5)  # angular velocity decorrelates over ~1.5 s
    for i in range(n):
        omega = correlation * omega + np.sqrt(1 - correlation**2) * rng.normal(0.0, rate, 3)
        steps[i] = omega * dt
    attitude = [Rotation.identity()]
    for step in steps[:-1]:
        attitude.append(attitude[-1] * Rotation.from_rotvec(step))
    return Rotation.concatenate(attitude)


def seed_table_positions() -> Rotation:
    """The seed's 18 table positions as body→NED attitudes (ZYX yaw, pitch, roll)."""
    return Rotation.from_euler("ZYX", np.array(SEED_TABLE_POSES_DEG), degrees=True)


@dataclasses.dataclass(frozen=True, eq=False)
class Recording:
    """A simulated log with its truth.

    ``truth`` is the magnetometer's calibration at zero current; with motors, ``current``
    (A) and ``throttle`` (0–1) are the flight's and ``current_field`` is the body-fixed
    raw offset per ampere that was added. ``gyroscope`` is in rad/s (body FRD).
    """

    magnetometer: np.ndarray
    accelerometer: np.ndarray | None
    attitude: Rotation
    field_ned: np.ndarray
    truth: Calibration
    rate_hz: float
    gyroscope: np.ndarray | None = None
    throttle: np.ndarray | None = None
    current: np.ndarray | None = None
    current_field: np.ndarray | None = None

    @property
    def time(self) -> np.ndarray:
        """Sample times in seconds."""
        return np.arange(len(self.magnetometer)) / self.rate_hz


def simulate_recording(
    magnetometer: Magnetometer,
    *,
    n: int | None = None,
    attitude: Rotation | str = "sphere",
    field_ned: Sequence[float] = MONTEVIDEO_2012_FIELD_NED_UT,
    accelerometer: Accelerometer | None = None,
    rate_hz: float = 50.0,
    seed: int | None = 0,
    max_tilt_deg: float = 30.0,
    cap_deg: float = 60.0,
    gyroscope: Gyroscope | None = None,
    motors: Motors | None = None,
    throttle: np.ndarray | None = None,
) -> Recording:
    """Simulate a recording.

    Parameters
    ----------
    magnetometer : Magnetometer
        The sensor and its errors.
    n : int, optional
        Number of samples (required unless ``attitude`` is a Rotation).
    attitude : Rotation or {"sphere", "vehicle", "cap", "tumble", "table", "flight"}
        Body→NED attitudes, or a named sequence: ``"sphere"`` uniform over all
        attitudes, ``"vehicle"`` tilts within ``max_tilt_deg``, ``"cap"`` every attitude
        except those within ``cap_deg`` of upside down (a missing cap), ``"tumble"`` a
        smooth hand-tumbled path, ``"table"`` the seed's 18 positions repeated to ``n``
        samples, ``"flight"`` a vehicle's smooth turning path
        (:func:`~rumbo.sim.flight.flight_attitude`).
    field_ned : 3 floats
        The Earth's field in the world frame, in field units (default: Montevideo 2012, µT).
    accelerometer : Accelerometer, optional
        Also simulate accelerometer readings.
    rate_hz : float
        Sample rate, used for the time column and the tumbling path.
    seed : int, optional
        Seed of the random generator; the same seed gives the same recording.
    max_tilt_deg : float
        Tilt limit of ``"vehicle"``.
    cap_deg : float
        Half-angle of the unvisited cap of ``"cap"``.
    gyroscope : Gyroscope, optional
        Also simulate gyroscope readings of the motion (rad/s).
    motors : Motors, optional
        Add the motors' field for a battery current that follows ``throttle``.
    throttle : array of N floats in [0, 1], optional
        The throttle over the recording (with ``motors``; default
        :func:`~rumbo.sim.flight.flight_throttle`).
    """
    rng = np.random.default_rng(seed)
    if isinstance(attitude, str):
        if n is None or n < 1:
            raise InputError("n (the number of samples) must be a positive integer")
        if attitude == "sphere":
            attitude = tilt_limited(n, 180.0, seed=rng)
        elif attitude == "vehicle":
            attitude = tilt_limited(n, max_tilt_deg, seed=rng)
        elif attitude == "cap":
            attitude = tilt_limited(n, 180.0 - cap_deg, seed=rng)
        elif attitude == "tumble":
            attitude = tumbling(n, rate_hz=rate_hz, seed=rng)
        elif attitude == "table":
            positions = seed_table_positions()
            attitude = positions[np.arange(n) * len(positions) // n]
        elif attitude == "flight":
            attitude = flight_attitude(n, rate_hz=rate_hz, seed=rng)
        else:
            raise InputError(
                f"unknown attitude sequence {attitude!r}; use sphere, vehicle, cap, tumble, table or flight"
            )
    field = _vector(field_ned, "field_ned")
    strength = float(np.linalg.norm(field))
    if strength == 0:
        raise InputError("field_ned must not be zero")
    field_body = attitude.inv().apply(field)
    if field_body.ndim == 1:
        field_body = field_body[None, :]
    current = offsets = None
    if motors is not None:
        if throttle is None:
            throttle = flight_throttle(len(field_body), rate_hz=rate_hz, seed=rng)
        throttle = np.array(throttle, dtype=float).reshape(-1)
        if throttle.shape != (len(field_body),):
            raise InputError(f"throttle must have one value per sample ({len(field_body)}); got {throttle.shape[0]}")
        current = motors.current(throttle)
        offsets = motors.field(current)
    raw = magnetometer.read(field_body, rng, offsets)
    acc = accelerometer.read(attitude, rng) if accelerometer is not None else None
    rates = gyroscope.read(attitude, rate_hz, rng) if gyroscope is not None else None
    return Recording(
        magnetometer=raw,
        accelerometer=acc,
        attitude=attitude,
        field_ned=field,
        truth=magnetometer.true_calibration(1.0, earth_field=strength),
        rate_hz=float(rate_hz),
        gyroscope=rates,
        throttle=throttle if motors is not None else None,
        current=current,
        current_field=motors.vector() if motors is not None else None,
    )


def recording_columns(recording: Recording) -> dict[str, np.ndarray]:
    """The columns ``rumbo simulate`` writes: t, mx..mz, ax..az, gx..gz (rad/s), current (A)
    and throttle when simulated, and the true attitude as yaw_deg, pitch_deg, roll_deg
    (ZYX, body FRD relative to NED)."""
    columns: dict[str, np.ndarray] = {"t": recording.time}
    for prefix, values in (("m", recording.magnetometer), ("a", recording.accelerometer), ("g", recording.gyroscope)):
        if values is not None:
            for i, axis in enumerate("xyz"):
                columns[f"{prefix}{axis}"] = values[:, i]
    if recording.current is not None:
        columns["current"], columns["throttle"] = recording.current, recording.throttle
    with warnings.catch_warnings():  # at pitch ±90° scipy sets roll to 0 and says so
        warnings.simplefilter("ignore", UserWarning)
        euler = np.atleast_2d(recording.attitude.as_euler("ZYX", degrees=True))
    columns["yaw_deg"], columns["pitch_deg"], columns["roll_deg"] = euler[:, 0], euler[:, 1], euler[:, 2]
    return columns


#: The bundled demo's magnetometer: an HMC5883-like sensor on a Mongoose board, in counts
#: (9.2 counts/µT, so Montevideo's 23 µT reads about 212 counts), with offsets near the
#: seed's (33, −120, 5) counts and the distortion of the ellipsoid the seed fitted (its
#: method-2 K, whose weak z axis is the HMC5883's), mounted 3.4° off the body axes;
#: 2 counts of noise, integer output, 12-bit range.
SEED_MAGNETOMETER = Magnetometer(
    hard_iron=(33.0, -120.0, 5.0),
    soft_iron=((0.9977, 0.0028, -0.0270), (0.0028, 1.0359, -0.0069), (-0.0270, -0.0069, 0.8805)),
    misalignment_deg=(1.2, -1.8, 2.5),
    gain=9.2,
    noise=2.0,
    quantise=True,
    saturation=2047.0,
)


def seed_experiment(seed: int = 2012) -> tuple[Recording, Recording]:
    """The seed's experiment, simulated: a 60 s hand-tumbled sweep at 50 Hz (its second
    method) and its 18 table positions, 25 static samples each (its first method), both
    with accelerometer readings in g, at Montevideo in 2012."""
    accelerometer = Accelerometer(noise=0.004, gravity=1.0)
    sweep = simulate_recording(
        SEED_MAGNETOMETER, n=3000, attitude="tumble", accelerometer=accelerometer, rate_hz=50.0, seed=seed
    )
    table = simulate_recording(
        SEED_MAGNETOMETER, n=18 * 25, attitude="table", accelerometer=accelerometer, rate_hz=50.0, seed=seed + 1
    )
    return sweep, table
