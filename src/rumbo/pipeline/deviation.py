"""A deviation card from a log: the compass swing of a boat or rover that never tilts much.

:func:`deviation_card` takes the level compass heading of every raw sample (``atan2(−my,
mx)``: what a 2-D compass shows), the reference heading of the same moment — stated
(``yaw_deg``), the log's attitude, or the GPS course over ground when moving — and the
declination where it was recorded (``--field``/``--location``, else the WMM at the log's
median GPS position and date), and fits the card of :mod:`rumbo.fit.deviation` to
``deviation = reference − declination − compass``.

**Tilt.** A level compass tilted by ``θ`` reads the Earth's vertical field into its
horizontal axes: heading north and rolled ``θ``, it errs by ``atan(tan|I| sin θ)`` at
inclination ``I`` — 1° already at 1.2° of tilt at Montevideo's 40° of dip, 8.6° at 5° of
tilt at 60°. Where the log knows each sample's tilt (its attitude, the pose columns, else
the accelerometer with the reference heading) rumbo levels each sample first
(:func:`levelled`: it takes away the change the tilt makes in the body field, in raw units
by the horizontal scale of the swing's circle, then by the soft iron a first card implies), so
a rolling or heeling hull leaves the card right; the error stays in every
reading a 2-D compass makes in use, which no card can remove. The run
states the limit ``θ₁ = asin(tan 1° / tan|I|)`` (the tilt at which the heeling error alone
reaches 1°), warns when the log's heeling error is above 1° RMS, and refuses above
:data:`MAX_HEELING_ERROR_DEG` RMS: then calibrate in 3-D (``--method orientations``) and
tilt-compensate.

**Course over ground** is the heading only when the vehicle does not drift (current,
leeway, side slip); it is taken at ground speeds of at least ``Settings.min_speed``, from
the positions :data:`COURSE_WINDOW_S` apart (centred, so a steady turn gives the heading
at the middle).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import DegenerateDataError, InputError
from ..fit.deviation import DeviationCard, DeviationFit, fit_deviation
from ..io import SensorLog
from .flight_log import POSE_COLUMNS, field_of_log
from .load import Loaded
from .settings import EarthField, Settings

__all__ = [
    "CardResult",
    "deviation_card",
    "course_over_ground",
    "level_heading",
    "levelled",
    "horizontal_scale",
    "heeling_error_deg",
    "tilt_limit_deg",
    "HEELING_ERROR_LIMIT_DEG",
    "MAX_HEELING_ERROR_DEG",
    "COURSE_WINDOW_S",
    "WARN_GAP_DEG",
    "MAX_GAP_DEG",
]

#: The heeling error (deg) a card's tilt limit allows; warned above it, RMS over the log.
HEELING_ERROR_LIMIT_DEG = 1.0
#: Above this RMS heeling error (deg) a 2-D card is refused: the compass needs tilt compensation.
MAX_HEELING_ERROR_DEG = 5.0
#: Positions this far apart in time give the course over ground.
COURSE_WINDOW_S = 2.0
#: A swing that leaves an arc of compass headings wider than this is warned about (a classic
#: swing takes eight headings 45° apart) ...
WARN_GAP_DEG = 45.0
#: ... and one wider than this is refused: the card would be extrapolated across it.
MAX_GAP_DEG = 90.0
_WGS84_A, _WGS84_E2 = 6378137.0, 6.69437999014e-3


def _wrap180(degrees: Any) -> np.ndarray:
    return (np.asarray(degrees, dtype=float) + 180.0) % 360.0 - 180.0


def level_heading(body: Any) -> np.ndarray:
    """The heading a level compass shows for body-frame field vectors (FRD), degrees in
    ``[0, 360)``: ``atan2(−y, x)``.

    Examples
    --------
    >>> level_heading([[1.0, 0.0, 0.5], [0.0, -1.0, 0.5]])
    array([ 0., 90.])
    """
    vectors = np.asarray(body, dtype=float).reshape(-1, 3)
    return np.mod(np.degrees(np.arctan2(-vectors[:, 1], vectors[:, 0])), 360.0)


def tilt_limit_deg(inclination_deg: float, error_deg: float = HEELING_ERROR_LIMIT_DEG) -> float:
    """The tilt at which a level compass errs by ``error_deg`` at inclination ``I``:
    ``asin(tan(error) / tan|I|)`` (90 when even a vertical compass errs less).

    Examples
    --------
    >>> round(tilt_limit_deg(-39.9), 2), round(tilt_limit_deg(60.0), 2), round(tilt_limit_deg(60.0, 8.63), 1)
    (1.2, 0.58, 5.0)
    """
    ratio = np.tan(np.radians(error_deg)) / max(abs(np.tan(np.radians(inclination_deg))), 1e-12)
    return float(np.degrees(np.arcsin(min(ratio, 1.0))))


def heeling_error_deg(attitude: Rotation, field_ned: Any) -> np.ndarray:
    """What a perfect level compass errs (deg) at each attitude: the level heading of the
    body field ``Rᵀ F`` minus the magnetic heading of the body's x axis."""
    field = np.asarray(field_ned, dtype=float)
    shown = level_heading(attitude.inv().apply(field))
    nose = attitude.apply([1.0, 0.0, 0.0])
    magnetic = np.degrees(np.arctan2(nose[:, 1], nose[:, 0]) - np.arctan2(field[1], field[0]))
    return _wrap180(shown - magnetic)


def horizontal_scale(samples: Any, field_ned: Any) -> float:
    """Raw units per field unit of a compass's horizontal axes: the radius of the circle its
    horizontal readings trace over a swing (a least-squares circle, so hard iron does not
    count) over the horizontal field; the median reading's when the circle is undetermined.

    Examples
    --------
    >>> angle = np.radians(np.arange(0.0, 360.0, 10.0))
    >>> readings = np.column_stack([5 + 30 * np.cos(angle), -8 - 30 * np.sin(angle), np.zeros(36)])
    >>> round(horizontal_scale(readings, [3.0, 4.0, 10.0]), 9)
    6.0
    """
    horizontal = np.asarray(samples, dtype=float)[:, :2]
    horizontal = horizontal[np.isfinite(horizontal).all(axis=1)]
    field = float(np.hypot(*np.asarray(field_ned, dtype=float)[:2]))
    design = np.column_stack([2 * horizontal, np.ones(len(horizontal))])
    solution, _, rank, _ = np.linalg.lstsq(design, np.sum(horizontal**2, axis=1), rcond=None)
    radius_squared = solution[2] + solution[0] ** 2 + solution[1] ** 2
    if rank == 3 and radius_squared > 0:
        return float(np.sqrt(radius_squared)) / field
    return float(np.median(np.hypot(horizontal[:, 0], horizontal[:, 1]))) / field


def levelled(samples: Any, attitude: Rotation, field_ned: Any, matrix: Any) -> np.ndarray:
    """Raw samples as the compass would read them level at the same heading: each minus
    ``P (Rᵀ F − R_levelᵀ F)``, the change its tilt makes in the body field, turned into raw units
    by ``matrix`` ``P`` (2×2 on the horizontal axes, or a number: ``P = λ I``).

    Examples
    --------
    A compass with a gain of 10 rolled 10° at heading north reads the vertical field on its y
    axis; levelled, it reads the level field:

    >>> field = np.array([17.4, -3.0, -14.8])
    >>> rolled = Rotation.from_euler("ZYX", [[0.0, 0.0, 10.0]], degrees=True)
    >>> np.round(levelled(10 * rolled.inv().apply(field), rolled, field, 10.0), 6) + 0.0
    array([[ 174.,  -30., -148.]])
    """
    samples = np.array(samples, dtype=float)
    field = np.asarray(field_ned, dtype=float)
    nose = attitude.apply([1.0, 0.0, 0.0])
    level = Rotation.from_euler("z", np.arctan2(nose[:, 1], nose[:, 0])[:, None])
    change = attitude.inv().apply(field) - level.inv().apply(field)
    scale = np.asarray(matrix, dtype=float) * (np.eye(2) if np.ndim(matrix) == 0 else 1.0)
    samples[:, :2] -= change[:, :2] @ scale.T
    samples[:, 2] -= change[:, 2] * float(np.sqrt(abs(np.linalg.det(scale))))
    return samples


def _soft_iron(card: DeviationCard, scale: float) -> np.ndarray:
    """The horizontal soft iron ``P`` a card implies, at ``scale`` raw units per field unit."""
    a, _, _, d, e = card.coefficients
    return scale * np.array([[1.0 + d, e - a], [e + a, 1.0 - d]])


def course_over_ground(
    position: np.ndarray, time: np.ndarray, window_s: float = COURSE_WINDOW_S
) -> tuple[np.ndarray, np.ndarray]:
    """True course (deg) and ground speed (m/s) at each row from the positions ``window_s``
    apart around it (NaN where the window leaves the data or a position is unknown).

    Examples
    --------
    Due east at 2 m/s on the equator:

    >>> t = np.arange(10.0)
    >>> p = np.column_stack([np.zeros(10), t * 2.0 / 111319.49, np.zeros(10)])
    >>> course, speed = course_over_ground(p, t)
    >>> float(course[5]), round(float(speed[5]), 3), bool(np.isnan(course[0]))
    (90.0, 2.0, True)
    """
    position = np.asarray(position, dtype=float)
    time = np.asarray(time, dtype=float)
    known = np.isfinite(position[:, :2]).all(axis=1) & np.isfinite(time)
    course = np.full(len(time), np.nan)
    speed = np.full(len(time), np.nan)
    if np.count_nonzero(known) < 2:
        return course, speed
    t, latitude, longitude = time[known], position[known, 0], position[known, 1]
    phi = np.radians(np.median(latitude))
    denominator = 1.0 - _WGS84_E2 * np.sin(phi) ** 2
    meridian = _WGS84_A * (1.0 - _WGS84_E2) / denominator**1.5
    parallel = _WGS84_A / np.sqrt(denominator) * np.cos(phi)
    north = np.radians(latitude - latitude[0]) * meridian
    east = np.radians(_wrap180(longitude - longitude[0])) * parallel
    half = window_s / 2.0
    inside = (time - half >= t[0]) & (time + half <= t[-1]) & known
    ahead, behind = time[inside] + half, time[inside] - half
    d_north = np.interp(ahead, t, north) - np.interp(behind, t, north)
    d_east = np.interp(ahead, t, east) - np.interp(behind, t, east)
    course[inside] = np.mod(np.degrees(np.arctan2(d_east, d_north)), 360.0)
    speed[inside] = np.hypot(d_north, d_east) / window_s
    return course, speed


@dataclasses.dataclass(frozen=True, eq=False)
class _Reference:
    heading_deg: np.ndarray  # true heading per row, NaN where unknown
    source: str
    attitude: Rotation | None  # per row (all rows) when the tilt is known
    tilt_source: str | None
    notes: tuple[str, ...] = ()


def _pose_rotation(log: SensorLog) -> Rotation | None:
    angles = np.column_stack([log.extra[name] for name in POSE_COLUMNS])
    if not np.isfinite(angles).all():
        return None
    return Rotation.from_euler("ZYX", angles, degrees=True)


def _attitude_rotation(log: SensorLog) -> tuple[Rotation, np.ndarray] | None:
    if log.attitude is None:
        return None
    quaternions = np.asarray(log.attitude, dtype=float)
    known = np.isfinite(quaternions).all(axis=1) & (np.abs(np.linalg.norm(quaternions, axis=1) - 1.0) < 0.1)
    if not known.any():
        return None
    filled = np.where(known[:, None], quaternions, [1.0, 0.0, 0.0, 0.0])
    return Rotation.from_quat(filled[:, [1, 2, 3, 0]]), known


def _from_gravity(log: SensorLog, heading_deg: np.ndarray) -> Rotation | None:
    """Attitudes from the reference heading and the accelerometer's roll and pitch."""
    if log.accelerometer is None:
        return None
    down = -np.asarray(log.accelerometer, dtype=float)
    roll = np.arctan2(down[:, 1], down[:, 2])
    pitch = np.arctan2(-down[:, 0], np.hypot(down[:, 1], down[:, 2]))
    angles = np.column_stack([np.radians(np.nan_to_num(heading_deg)), pitch, roll])
    if not np.isfinite(angles).all():
        return None
    return Rotation.from_euler("ZYX", angles)


def _choose_reference(log: SensorLog, settings: Settings) -> str:
    wanted = settings.heading_reference
    has = {
        "poses": "yaw_deg" in log.extra,
        "attitude": _attitude_rotation(log) is not None,
        "course": log.position is not None and log.time is not None,
    }
    if wanted == "auto":
        for name in ("poses", "attitude", "course"):
            if has[name]:
                return name
        raise InputError(
            f"{log.source} has no reference heading: a deviation card needs a yaw_deg column (known headings), "
            "the log's attitude, or GPS positions with times (the course over ground)"
        )
    if not has[wanted]:
        needs = {"poses": "a yaw_deg column", "attitude": "an attitude", "course": "GPS positions with times"}[wanted]
        raise InputError(f"--heading-reference {wanted} needs {needs}, and {log.source} has none")
    return wanted


def _reference(log: SensorLog, settings: Settings) -> _Reference:
    kind = _choose_reference(log, settings)
    logged = _attitude_rotation(log)
    notes: tuple[str, ...] = ()
    if kind == "poses":
        heading = np.asarray(log.extra["yaw_deg"], dtype=float) % 360.0
        source = "yaw_deg column (known headings)"
    elif kind == "attitude":
        rotation, known = logged  # type: ignore[misc]
        nose = rotation.apply([1.0, 0.0, 0.0])
        heading = np.where(known, np.mod(np.degrees(np.arctan2(nose[:, 1], nose[:, 0])), 360.0), np.nan)
        source = f"the log's attitude yaw ({log.attitude_source or 'unnamed'})"
        if not log.attitude_reference:
            notes += (
                "the reference is the vehicle's own yaw estimate: it is independent of this compass only when the "
                "estimator's yaw comes from GPS (a dual-antenna GPS yaw, or a GPS-velocity yaw in turns); "
                "otherwise take the course over ground: --heading-reference course",
            )
    else:
        course, speed = course_over_ground(log.position, log.time)  # type: ignore[arg-type]
        moving = speed >= settings.min_speed
        heading = np.where(moving, course, np.nan)
        source = f"GPS course over ground at {settings.min_speed:g} m/s or faster"
        notes += (
            "the course over ground is the heading only without drift (current, leeway, side slip): swing in calm "
            "water or on firm ground",
        )
    if logged is not None and bool(logged[1].all()):
        return _Reference(heading, source, logged[0], "the log's attitude", notes)
    if all(name in log.extra for name in POSE_COLUMNS):
        rotation = _pose_rotation(log)
        if rotation is not None:
            return _Reference(heading, source, rotation, "the pose columns", notes)
    rotation = _from_gravity(log, heading)
    if rotation is not None:
        return _Reference(heading, source, rotation, "the accelerometer", notes)
    return _Reference(heading, source, None, None, notes)


@dataclasses.dataclass(frozen=True, eq=False)
class CardResult:
    """A deviation card fitted to a log, with how it was made and how far it holds.

    Attributes
    ----------
    fit : DeviationFit
        The card, its residuals and its standard deviation at each heading.
    source : str
    reference : str
        Where the reference headings came from.
    declination_deg, inclination_deg : float
        The site's: true heading = magnetic + declination.
    earth_field : EarthField
    tilt : dict
        How far the log tilted, the heeling error it caused and the stated limit.
    warnings : tuple of str
        What limits the card (tilt, headings not swung).
    notes : tuple of str
        How the run went (the field's origin, the reference's caveats).
    """

    fit: DeviationFit
    source: str
    reference: str
    declination_deg: float
    inclination_deg: float
    earth_field: EarthField
    tilt: dict[str, Any]
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def card(self) -> DeviationCard:
        """The fitted card."""
        return self.fit.card

    def to_dict(self) -> dict[str, Any]:
        """The deviation card's JSON document (``rumbo fit --method deviation -o``)."""
        document = self.card.to_dict()
        for row, std in zip(document["card"], self.fit.card_std_deg):
            row["std_deg"] = float(std) if np.isfinite(std) else None
        document.update(
            {
                "magnetic_heading": "compass heading + deviation",
                "true_heading": "magnetic heading + declination",
                "declination_deg": self.declination_deg,
                "inclination_deg": self.inclination_deg,
                "fit": {
                    "samples": self.fit.n_samples,
                    "residual_rms_deg": self.fit.residual_rms_deg,
                    "largest_heading_gap_deg": self.fit.largest_gap_deg,
                    "outliers": int(np.count_nonzero(self.fit.weights < 0.5)),
                    "reference": self.reference,
                },
                "tilt": self.tilt,
                "warnings": list(self.warnings),
                "source": self.source,
            }
        )
        if self.earth_field.geomagnetic is not None:
            document["reference_field"] = self.earth_field.geomagnetic.to_dict(self.earth_field.units)
        return document


def _tilt_summary(
    reference: _Reference, rows: np.ndarray, heeling: np.ndarray | None, inclination: float
) -> dict[str, Any]:
    limit = tilt_limit_deg(inclination)
    summary: dict[str, Any] = {
        "known_from": reference.tilt_source,
        "limit_deg": limit,
        "limit_rule": f"the tilt at which a level compass errs by {HEELING_ERROR_LIMIT_DEG:g} deg at the site's dip",
        "inclination_deg": inclination,
    }
    if reference.attitude is None or heeling is None:
        return summary
    down = reference.attitude[np.flatnonzero(rows)].inv().apply([0.0, 0.0, 1.0])
    tilt = np.degrees(np.arccos(np.clip(down[:, 2], -1.0, 1.0)))
    summary.update(
        {
            "rms_deg": float(np.sqrt(np.mean(tilt**2))),
            "max_deg": float(tilt.max()),
            "beyond_limit_fraction": float(np.mean(tilt > limit)),
            "heeling_error_rms_deg": float(np.sqrt(np.mean(heeling**2))),
            "heeling_error_max_deg": float(np.abs(heeling).max()),
            "levelled_before_the_fit": True,
        }
    )
    return summary


def deviation_card(log: SensorLog | Loaded, settings: Settings | None = None) -> CardResult:
    """The deviation card of a 2-D compass from ``log`` (``rumbo fit --method deviation``).

    Examples
    --------
    A level compass with hard iron swung through every heading, its yaw known: ``B`` and
    ``C`` are the hard iron's forward and right parts over the horizontal field (17.70 µT),
    in degrees (3 / 17.70 and −2 / 17.70 radians):

    >>> from rumbo.sim import Magnetometer, simulate_recording
    >>> yaw = np.arange(0.0, 360.0, 2.0)
    >>> rec = simulate_recording(Magnetometer(hard_iron=(3.0, -2.0, 5.0)), attitude=Rotation.from_euler(
    ...     "z", yaw[:, None], degrees=True))
    >>> log = SensorLog(rec.magnetometer, time=np.arange(180.0), extra={"yaw_deg": yaw})
    >>> field = EarthField(rec.field_ned)
    >>> result = deviation_card(log, Settings(method="deviation", earth_field=field))
    >>> result.card.coefficients_deg["B"], result.card.coefficients_deg["C"], result.fit.residual_rms_deg < 1e-9
    (9.713, -6.475, True)
    """
    settings = Settings(method="deviation") if settings is None else settings
    settings.check()
    if settings.method != "deviation":
        raise InputError(f"deviation_card makes a deviation card (method 'deviation'); got method {settings.method!r}")
    if isinstance(log, Loaded):
        log = log.log
    field, field_note = field_of_log(log, settings, "--method deviation")
    north, east, down = np.asarray(field.ned, dtype=float)
    if np.hypot(north, east) == 0:
        raise InputError("the field has no horizontal part (at a magnetic pole): a compass has no heading there")
    declination = (
        field.geomagnetic.declination_deg
        if field.geomagnetic is not None
        else float(np.degrees(np.arctan2(east, north)))
    )
    inclination = field.inclination_deg
    reference = _reference(log, settings)
    raw = np.asarray(log.magnetometer, dtype=float)
    heeling_all = None if reference.attitude is None else heeling_error_deg(reference.attitude, field.ned)
    rows = np.isfinite(reference.heading_deg) & np.isfinite(raw).all(axis=1)
    if heeling_all is not None:
        rows &= np.isfinite(heeling_all)
    if np.count_nonzero(rows) == 0:
        raise InputError(f"{log.source}: no sample has a reference heading ({reference.source})")
    heeling = None if heeling_all is None else heeling_all[rows]
    scale = horizontal_scale(raw[rows], field.ned)
    attitude = None if reference.attitude is None else reference.attitude[np.flatnonzero(rows)]

    def swing(matrix: Any) -> tuple[np.ndarray, np.ndarray]:
        """Compass headings (levelled by ``matrix`` when the tilt is known) and their deviations."""
        samples = raw[rows] if attitude is None else levelled(raw[rows], attitude, field.ned, matrix)
        compass = level_heading(samples)
        return compass, _wrap180(reference.heading_deg[rows] - declination - compass)

    compass, observed = swing(scale)
    if attitude is not None:  # level again with the soft iron the first card implies
        compass, observed = swing(_soft_iron(fit_deviation(compass, observed).card, scale))
    tilt = _tilt_summary(reference, rows, heeling, inclination)
    warnings: list[str] = []
    if heeling is not None:
        error = tilt["heeling_error_rms_deg"]
        words = (
            f"the vehicle tilts {tilt['rms_deg']:.1f} deg RMS ({tilt['max_deg']:.1f} max): at the site's dip of "
            f"{inclination:+.1f} deg a level compass errs by {error:.1f} deg RMS from tilt alone"
        )
        if error > MAX_HEELING_ERROR_DEG:
            raise DegenerateDataError(
                f"a 2-D deviation card cannot serve this vehicle: {words} (above {MAX_HEELING_ERROR_DEG:g} deg); "
                "calibrate in 3-D with --method orientations and tilt-compensate"
            )
        if error > HEELING_ERROR_LIMIT_DEG:
            warnings.append(
                f"{words}, whatever its card (the card is fitted to the samples levelled); the card holds within "
                f"{HEELING_ERROR_LIMIT_DEG:g} deg below {tilt['limit_deg']:.1f} deg of tilt: tilt-compensate with "
                "--method orientations"
            )
    fit = fit_deviation(compass, observed)
    if fit.largest_gap_deg > MAX_GAP_DEG:
        raise DegenerateDataError(
            f"the swing leaves {fit.largest_gap_deg:.0f} deg of compass headings without a sample (more than "
            f"{MAX_GAP_DEG:g}): the card would be a guess there; turn through every heading"
        )
    if fit.largest_gap_deg > WARN_GAP_DEG:
        warnings.append(
            f"the swing leaves {fit.largest_gap_deg:.0f} deg of compass headings without a sample: the card is "
            "interpolated across it (see its std_deg); a swing takes every 45 deg at least"
        )
    notes = tuple(note for note in (field_note,) if note) + reference.notes
    if reference.attitude is None:
        notes += ("the log has no attitude or accelerometer: its tilt is unknown and the card assumes a level compass",)
    return CardResult(
        fit=fit,
        source=log.source,
        reference=f"{reference.source}, {fit.n_samples} samples",
        declination_deg=float(declination),
        inclination_deg=float(inclination),
        earth_field=field,
        tilt=tilt,
        warnings=tuple(warnings),
        notes=notes,
    )
