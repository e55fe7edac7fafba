"""A deviation card from a log: the compass swing of a boat or rover that never tilts much
(the level compass's geometry: :mod:`rumbo.pipeline.level_compass`).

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
the positions :data:`rumbo.earth.geodesy.COURSE_WINDOW_S` apart (centred, so a steady turn gives the heading
at the middle).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from ..conventions import wrap180
from ..earth.geodesy import course_over_ground
from ..errors import DegenerateDataError, InputError
from ..fit.deviation import DeviationCard, DeviationFit, fit_deviation
from ..io import SensorLog
from ..orientation.heading import level_heading
from .flight_log import POSE_COLUMNS, field_of_log, unhealthy_rows
from .level_compass import (
    HEELING_ERROR_LIMIT_DEG,
    card_soft_iron,
    heeling_error_deg,
    horizontal_scale,
    levelled,
    tilt_limit_deg,
)
from .load import Loaded
from .settings import EarthField, Settings

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

__all__ = ["CardResult", "deviation_card", "MAX_HEELING_ERROR_DEG", "WARN_GAP_DEG", "MAX_GAP_DEG"]

#: Above this RMS heeling error (deg) a 2-D card is refused: the compass needs tilt compensation.
MAX_HEELING_ERROR_DEG = 5.0
#: A swing that leaves an arc of compass headings wider than this is warned about (a classic
#: swing takes eight headings 45° apart) ...
WARN_GAP_DEG = 45.0
#: ... and one wider than this is refused: the card would be extrapolated across it.
MAX_GAP_DEG = 90.0


@dataclasses.dataclass(frozen=True, eq=False)
class _Reference:
    heading_deg: np.ndarray  # true heading per row, NaN where unknown
    source: str
    attitude: Rotation | None  # per row (all rows) when the tilt is known
    tilt_source: str | None
    notes: tuple[str, ...] = ()


def _pose_rotation(log: SensorLog) -> Rotation | None:
    from scipy.spatial.transform import Rotation

    angles = np.column_stack([log.extra[name] for name in POSE_COLUMNS])
    if not np.isfinite(angles).all():
        return None
    return Rotation.from_euler("ZYX", angles, degrees=True)


def _attitude_rotation(log: SensorLog) -> tuple[Rotation, np.ndarray] | None:
    from scipy.spatial.transform import Rotation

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
    from scipy.spatial.transform import Rotation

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
        trusted = known & ~unhealthy_rows(log)
        heading = np.where(trusted, np.mod(np.degrees(np.arctan2(nose[:, 1], nose[:, 0])), 360.0), np.nan)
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

    >>> from scipy.spatial.transform import Rotation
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
        return compass, wrap180(reference.heading_deg[rows] - declination - compass)

    compass, observed = swing(scale)
    if attitude is not None:  # level again with the soft iron the first card implies
        compass, observed = swing(card_soft_iron(fit_deviation(compass, observed).card, scale))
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
