"""What a calibration run is asked to do: :class:`Settings`, and the Earth's field it may know."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..conventions import FIELD_UNITS, unit_scale
from ..earth.geomag import GeomagneticField
from ..errors import InputError
from ..fit.models import MODEL_NAMES
from ..io import SensorLog
from ..model import INTERFERENCE_SOURCES, Calibration

__all__ = ["EarthField", "Settings", "METHODS", "SENSORS", "ALIGNMENTS", "HEADING_REFERENCES"]

#: What ``Settings.method`` takes: a model of the table, ``"auto"`` (the model the data
#: support), ``"orientations"`` (known poses — stated, or the log's own attitude — against the
#: Earth's field, the seed's first method) or ``"deviation"`` (a 2-D compass's deviation card,
#: :func:`rumbo.pipeline.deviation_card`).
METHODS = (*MODEL_NAMES, "auto", "orientations", "deviation")
#: Where a deviation card's reference headings come from: the pose columns' yaw, the log's
#: attitude, the GPS course over ground, or the first of those the log has (``"auto"``).
HEADING_REFERENCES = ("auto", "poses", "attitude", "course")
#: Which sensor a run calibrates.
SENSORS = ("magnetometer", "accelerometer")
#: How an ellipsoid is turned onto the body: by gravity (refused, with the reason, when it
#: does not help on held-out data), by gravity only when it helps ("auto": otherwise the
#: unaligned calibration, with a note), or by a log of known poses.
ALIGNMENTS = ("gravity", "auto", "poses")


@dataclasses.dataclass(frozen=True, eq=False)
class EarthField:
    """The Earth's field where a log was taken: a NED vector in ``units`` and, when it
    came from the World Magnetic Model, that model's answer (declination and all).

    Examples
    --------
    >>> field = EarthField(np.array([17.4, -3.0, -14.8]))
    >>> round(field.inclination_deg, 1), round(field.magnitude_in("nT"), 0)
    (-40.0, 23039.0)
    >>> field.magnitude_in("counts") is None
    True
    """

    ned: np.ndarray
    units: str = "uT"
    geomagnetic: GeomagneticField | None = None

    @classmethod
    def from_model(cls, geomagnetic: GeomagneticField, units: str = "uT") -> EarthField:
        """The field of a World Magnetic Model result, in ``units``."""
        return cls(geomagnetic.vector(units), units, geomagnetic)

    @property
    def inclination_deg(self) -> float:
        """Dip below the horizontal, degrees (positive down)."""
        n, e, d = self.ned
        return float(np.degrees(np.arctan2(d, np.hypot(n, e))))

    def magnitude_in(self, unit: str) -> float | None:
        """``|ned|`` in ``unit``, or None when ``unit`` is not a field unit (counts)."""
        if unit not in FIELD_UNITS:
            return None
        return float(np.linalg.norm(self.ned)) * unit_scale(self.units, unit)


@dataclasses.dataclass(frozen=True, eq=False)
class Settings:
    """Everything :func:`rumbo.pipeline.calibrate` is asked to do (``rumbo fit``'s options).

    Attributes
    ----------
    method : str
        A model of :data:`rumbo.fit.models.MODELS` (``"sphere"``, ``"diagonal"``,
        ``"ellipsoid"``), ``"auto"`` or ``"orientations"`` (see :data:`METHODS`).
    matrix : {"symmetric", "cholesky"} or None
        Form of K (None: the model's default, symmetric).
    estimator : {"als", "li-griffiths"} or None
        The algebraic estimator (None: the default, adjusted least squares; see
        :data:`rumbo.fit.ellipsoid.ESTIMATORS`).
    sensor : {"magnetometer", "accelerometer"}
    robust : str or None
        Re-weighting loss (``"biweight"``, ``"huber"``, ``"cauchy"``).
    reject : {"magneto"} or None
        Magneto's 2σ raw-length rule before the fit (ellipsoid models only).
    refine : bool
        Geometric refinement after the algebraic fit.
    field_strength : float or None
        Radius of the calibrated field in ``units`` (default 1, normalised; the Earth's
        field's magnitude in ``earth_field.units`` when that is known).
    units : str or None
        Unit of ``field_strength`` (default: the raw samples' unit).
    earth_field : EarthField or None
        The local field: the target of known orientations and pose alignment, the
        magnitude of ``fix_radius`` and the inclination of the expected heading error.
    fix_radius : bool or (float, str or None)
        Hold the fitted radius at the known magnitude: ``True`` for ``earth_field``'s, or
        ``(value, unit)`` (unit None: the log's); needs a log in a field unit.
    inclination_deg : float or None
        The site's inclination, for the expected heading error and the dip a gravity
        alignment holds (default: ``earth_field``'s; else measured with the accelerometer,
        and fitted by the alignment).
    uncertainty : {"jacobian", "bootstrap"}
    align : {"gravity", "auto", "poses"} or None
        Turn the fitted ellipsoid onto the body frame: ``"gravity"`` (an error when the
        held-out check of :mod:`rumbo.fit.alignment_check` refuses it), ``"auto"`` (gravity
        when that check accepts it, else the unaligned calibration and a note), ``"poses"``.
    poses : SensorLog or None
        For ``align="poses"``: a log with ``yaw_deg, pitch_deg, roll_deg`` columns.
    accelerometer_calibration : Calibration or None
        For ``align="gravity"``: applied to the accelerometer first.
    max_rate_dps : float or None
        For ``align="gravity"`` with times: quasi-static samples turn slower than this
        (None: every sample whose |a| is near 1 g).
    heading_offset : bool
        For ``method="orientations"``: also estimate a yaw offset common to all poses.
    field_units : str
        Unit of the Earth's field when it is looked up from the log's position and date
        (the output unit of ``"orientations"``).
    heading_reference : {"auto", "poses", "attitude", "course"}
        For ``method="deviation"``: where the reference headings come from (see
        :data:`HEADING_REFERENCES`).
    min_speed : float
        For a deviation card from the GPS course: the slowest ground speed (m/s) whose
        course is taken as the heading.
    compensate : {"current", "throttle"} or None
        Also fit the motors' field in proportion to the log's battery current or throttle
        (:mod:`rumbo.pipeline.interference`); the calibration then carries it.
    """

    method: str = "ellipsoid"
    matrix: str | None = None
    estimator: str | None = None
    sensor: str = "magnetometer"
    robust: str | None = None
    reject: str | None = None
    refine: bool = False
    field_strength: float | None = None
    units: str | None = None
    earth_field: EarthField | None = None
    fix_radius: bool | tuple[float, str | None] = False
    inclination_deg: float | None = None
    uncertainty: str = "jacobian"
    align: str | None = None
    poses: SensorLog | None = None
    accelerometer_calibration: Calibration | None = None
    max_rate_dps: float | None = 10.0
    heading_offset: bool = False
    field_units: str = "uT"
    heading_reference: str = "auto"
    min_speed: float = 1.5
    compensate: str | None = None

    def replace(self, **changes: Any) -> Settings:
        """A copy with ``changes``."""
        return dataclasses.replace(self, **changes)

    @property
    def plain(self) -> bool:
        """A fit that only needs the samples' moments (streamable): a model of the table,
        no alignment, re-weighting, rejection, bootstrap or motors' field, of the magnetometer
        (``motion`` needs the samples themselves)."""
        return (
            self.method in MODEL_NAMES
            and self.method != "motion"  # the kinematic constraint needs every sample in time order
            and not (self.align or self.robust or self.reject or self.compensate)
            and self.uncertainty == "jacobian"
            and self.sensor == "magnetometer"
        )

    def check(self) -> None:
        """Refuse settings that cannot go together, with one line naming them."""
        _choice("method", self.method, METHODS)
        _choice("sensor", self.sensor, SENSORS)
        if self.align is not None:
            _choice("align", self.align, ALIGNMENTS)
        _choice("heading reference", self.heading_reference, HEADING_REFERENCES)
        if self.compensate is not None:
            _choice("compensate", self.compensate, INTERFERENCE_SOURCES)
            if self.sensor != "magnetometer":
                raise InputError("--compensate removes the motors' field from the magnetometer; drop it with --sensor")
        if self.sensor == "accelerometer" and (
            self.method in ("orientations", "deviation")
            or self.align
            or self.earth_field is not None
            or self.fix_radius
        ):
            raise InputError(
                "--sensor accelerometer fits gravity's sphere: it takes no --method orientations or deviation, "
                "--align, --fix-radius or magnetic field"
            )
        if self.method in ("orientations", "deviation"):
            method = self.method
            if self.align:
                what = (
                    "is already aligned to the body by its poses" if method == "orientations" else "corrects headings"
                )
                raise InputError(f"--method {method} {what}; drop --align")
            if self.field_strength is not None:
                raise InputError(
                    f"with --method {method} the field comes from --field, --location or the log's GPS; drop "
                    "--field-strength"
                )
            if self.fix_radius:
                raise InputError("--fix-radius applies to a magnetometer fit by sphere, diagonal, ellipsoid or auto")
            for name in ("matrix", "estimator", "robust", "reject"):
                if getattr(self, name) is not None:
                    raise InputError(f"--{name} applies to the ellipsoid models; --method {method} takes none")
            if self.refine:
                raise InputError(f"--refine applies to the ellipsoid models; --method {method} takes none")
        if self.method == "deviation" and self.heading_offset:
            raise InputError(
                "--heading-offset applies to --method orientations: a deviation card's constant term A is the offset"
            )
        if self.heading_reference != "auto" and self.method != "deviation":
            raise InputError("--heading-reference applies to --method deviation only")
        if not (np.isfinite(self.min_speed) and self.min_speed > 0):
            raise InputError(f"--min-speed must be a positive speed in m/s; got {self.min_speed:g}")
        if self.heading_offset and self.method not in ("orientations", "deviation"):
            raise InputError("--heading-offset applies to --method orientations only")
        if self.align == "poses":
            if self.field_strength is not None:
                raise InputError(
                    "with --align poses the field strength comes from --field or --location; drop --field-strength"
                )
            if self.poses is None:
                raise InputError("--align poses needs a log of known poses: --align poses LOG2")
        if self.accelerometer_calibration is not None and self.align not in ("gravity", "auto"):
            raise InputError("--accelerometer-calibration is used by --align gravity (or auto) only")
        if self.method == "auto" and self.fix_radius:
            raise InputError(
                "--method auto already weighs the radius-fixed models when the field is known; drop --fix-radius"
            )
        if self.method == "sphere":
            if self.matrix is not None:
                raise InputError("--matrix chooses the form of a full K; the sphere's K is a scale (drop --matrix)")
            if self.reject is not None:
                raise InputError(
                    "--reject magneto is Magneto's rule for its ellipsoid fit; the sphere takes none (use --robust)"
                )


def _choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise InputError(f"{name} must be one of {', '.join(choices)}; got {value!r}")
