"""Frames, units and sign conventions, declared once for the whole package.

See ``docs/conventions.md`` for the prose version. In short:

- **Body frame**: x forward, y right, z down (FRD).
- **World frame**: north, east, down (NED). :class:`Frame` names the alternatives.
- **Attitude**: a rotation ``R`` maps body vectors to world vectors,
  ``v_world = R @ v_body``; Euler angles are ZYX (yaw, pitch, roll), for display only.
- **Accelerometer**: reads specific force, so a level board at rest reads ``(0, 0, -g)``.
- **Heading**: degrees clockwise from north, in ``[0, 360)`` (:func:`wrap_heading`); declination is east-positive
  and ``true = magnetic + declination``.
- **Angles** are degrees at every public boundary, radians inside; differences of angles
  are wrapped to ``(-180, 180]`` (:func:`wrap180`).
- **Magnetic field** inside the library: whatever unit the raw samples carry; a
  :class:`~rumbo.model.Calibration` records its input and output units.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = [
    "Frame",
    "STANDARD_GRAVITY",
    "FIELD_UNITS",
    "unit_scale",
    "to_ned",
    "FLU_TO_FRD",
    "ENU_TO_NED",
    "flu_to_frd",
    "flu_enu_to_frd_ned",
    "body_frame_matrix",
    "BODY_FRAME_EXAMPLES",
    "ReferenceConvention",
    "DEFAULT_REFERENCE_CONVENTION",
    "reference_to_frd_ned",
    "reference_from_frd_ned",
    "Sensitivity",
    "wrap180",
    "wrap_heading",
]


def wrap180(degrees: Any) -> np.ndarray:
    """Wrap angle differences to ``(-180, 180]`` degrees (NaN stays NaN): the one rule for
    errors, residuals, spreads and longitudes differences in the package.

    Examples
    --------
    >>> wrap180([-180.0, 180.0, 190.0, -359.34]).round(6)
    array([ 180.  ,  180.  , -170.  ,    0.66])
    """
    return 180.0 - np.mod(180.0 - np.asarray(degrees, dtype=float), 360.0)


def wrap_heading(degrees: Any) -> np.ndarray:
    """Wrap angles to ``[0, 360)`` degrees, the range of a heading (NaN stays NaN).

    Examples
    --------
    >>> wrap_heading([-10.0, 360.0, 725.0, -1e-17])
    array([350.,   0.,   5.,   0.])
    """
    wrapped = np.mod(np.asarray(degrees, dtype=float), 360.0)
    return np.where(wrapped >= 360.0, 0.0, wrapped)


#: Standard gravity in m/s² (the accelerometer's "1 g").
STANDARD_GRAVITY = 9.80665


class Frame(str, enum.Enum):
    """A world frame convention, named by the directions of its x, y and z axes."""

    NED = "NED"
    ENU = "ENU"
    NWU = "NWU"


# Rows: the world-frame axes of each convention expressed in NED.
_TO_NED = {
    Frame.NED: np.eye(3),
    Frame.ENU: np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]),
    Frame.NWU: np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]),
}


def to_ned(vectors: np.ndarray, frame: Frame | str) -> np.ndarray:
    """Express world-frame vectors given in ``frame`` in NED.

    Examples
    --------
    >>> to_ned(np.array([1.0, 2.0, 3.0]), "ENU")  # east=1, north=2, up=3
    array([ 2.,  1., -3.])
    """
    return np.asarray(vectors, dtype=float) @ _TO_NED[Frame(frame)].T


#: Body axis letters and their direction in FRD; N, S, E, W name the forward, back, right
#: and left axes of a body whose frame is written like a world frame (``enu``: x right, y forward, z up).
_BODY_AXES = {
    "f": (0, 1.0), "b": (0, -1.0), "n": (0, 1.0), "s": (0, -1.0),
    "r": (1, 1.0), "l": (1, -1.0), "e": (1, 1.0), "w": (1, -1.0),
    "d": (2, 1.0), "u": (2, -1.0),
}  # fmt: skip
#: Body frames many loggers use (any right-handed three letters are understood).
BODY_FRAME_EXAMPLES = ("frd", "flu", "enu", "rfu", "ned", "nwu")


def body_frame_matrix(name: str) -> np.ndarray:
    """The matrix ``M`` with ``v_frd = M @ v`` for vectors in the body frame ``name``.

    ``name`` gives the directions of the frame's x, y and z axes, one letter each: F(orward)
    or B(ack), R(ight) or L(eft), D(own) or U(p) (or N, S, E, W for forward, back, right
    and left: ``enu`` is x right, y forward, z up, as a phone lying flat). The frame must be
    right-handed.

    Examples
    --------
    >>> body_frame_matrix("flu") @ np.array([1.0, 2.0, 9.81])
    array([ 1.  , -2.  , -9.81])
    >>> body_frame_matrix("enu") @ np.array([1.0, 2.0, 3.0])  # right 1, forward 2, up 3
    array([ 2.,  1., -3.])
    """
    from .errors import InputError

    letters = str(name).strip().lower()
    axes = [_BODY_AXES.get(letter) for letter in letters]
    if len(letters) != 3 or None in axes or sorted(axis for axis, _ in axes) != [0, 1, 2]:  # type: ignore[misc]
        raise InputError(
            f"body frame {name!r} must name its x, y and z axes by three letters from F/B, R/L, D/U (or N/S, E/W), "
            f"one of each pair, e.g. {', '.join(BODY_FRAME_EXAMPLES)}"
        )
    matrix = np.zeros((3, 3))
    for column, (row, sign) in enumerate(axes):  # type: ignore[misc]
        matrix[row, column] = sign
    if np.linalg.det(matrix) < 0:
        raise InputError(
            f"body frame {name!r} is left-handed (a mirror image of FRD); a sensor's axes are right-handed: "
            "check the letters (e.g. frd, flu, enu)"
        )
    return matrix


#: A z-up body frame (x forward, y left, z up: ROS REP 103, BROAD's IMU) expressed in FRD:
#: a 180° turn about x, so x (and the heading it defines) is unchanged. Readers of logs in
#: such a frame convert at their boundary; everything after them is FRD.
FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])


#: ENU world vectors expressed in NED (east and north swap, up becomes down): a rotation of
#: 180° about the horizontal axis halfway between north and east.
ENU_TO_NED = _TO_NED[Frame.ENU].copy()


def flu_to_frd(vectors: np.ndarray | None) -> np.ndarray | None:
    """Vectors (N×3) in a z-up FLU body frame, expressed in FRD (None stays None).

    Examples
    --------
    >>> flu_to_frd(np.array([[1.0, 2.0, 9.81]]))
    array([[ 1.  , -2.  , -9.81]])
    """
    return None if vectors is None else np.asarray(vectors, dtype=float) @ FLU_TO_FRD.T


def flu_enu_to_frd_ned(quaternions_wxyz: np.ndarray) -> np.ndarray:
    """Attitudes of a z-up body (FLU) in ENU as attitudes of the FRD body in NED.

    ``quaternions_wxyz`` (N×4, scalar first, Hamilton) rotate FLU body vectors into ENU
    (ROS REP 103 ``sensor_msgs/Imu.orientation``, BROAD's ``opt_quat``). The result rotates
    FRD body vectors into NED: ``R_ned = ENU_TO_NED · R_enu · FLU_TO_FRD`` (``FLU_TO_FRD``
    is its own inverse), normalised, with ``w >= 0``. Rows that are not finite or have a
    norm below 0.5 (no orientation) become NaN rows.

    Examples
    --------
    A level z-up board with x pointing east (identity in ENU) heads 90°: a turn of 90°
    about down.

    >>> flu_enu_to_frd_ned(np.array([[1.0, 0.0, 0.0, 0.0]])).round(6) + 0.0
    array([[0.707107, 0.      , 0.      , 0.707107]])
    """
    return reference_to_frd_ned(quaternions_wxyz, ReferenceConvention(Frame.ENU, "flu"))


@dataclasses.dataclass(frozen=True)
class ReferenceConvention:
    """How a log's reference attitude quaternions are written.

    Attributes
    ----------
    world : Frame
        The world frame the attitude maps into (NED, or the z-up ENU and NWU).
    body : str or None
        The body frame it maps from, as :func:`body_frame_matrix` names it (``frd``, ``flu``, ...);
        None: the log's own body frame (``--body-frame``, FRD by default).
    scalar_first : bool
        ``w x y z`` (True) or ``x y z w`` (scipy, ROS messages' field order, Eigen's storage).
    body_to_world : bool
        Whether the quaternion rotates body vectors into the world (True, rumbo's and ROS's
        meaning) or world vectors into the body (its inverse, as some motion-capture exports).

    The text form is ``WORLD-BODY-ORDER-DIRECTION``, e.g. ``enu-flu-wxyz-body2world``; trailing
    parts may be left out (``enu-flu`` is ``enu-flu-wxyz-body2world``), and ``body`` for BODY is the
    log's body frame.

    Examples
    --------
    >>> convention = ReferenceConvention.parse("enu-flu-xyzw")
    >>> convention.label(), ReferenceConvention.parse("ned").label("flu")
    ('enu-flu-xyzw-body2world', 'ned-flu-wxyz-body2world')
    """

    world: Frame = Frame.NED
    body: str | None = None
    scalar_first: bool = True
    body_to_world: bool = True

    def label(self, body_frame: str | None = None) -> str:
        """The text form, the log's ``body_frame`` (default frd) standing for an unstated body."""
        body = (self.body or body_frame or "frd").lower()
        order = "wxyz" if self.scalar_first else "xyzw"
        direction = "body2world" if self.body_to_world else "world2body"
        return f"{Frame(self.world).value.lower()}-{body}-{order}-{direction}"

    def with_body(self, body_frame: str | None) -> ReferenceConvention:
        """This convention with an unstated body taken as ``body_frame`` (FRD when None)."""
        return self if self.body is not None else dataclasses.replace(self, body=(body_frame or "frd").lower())

    @classmethod
    def parse(cls, text: str) -> ReferenceConvention:
        """``"enu-flu-wxyz-body2world"`` → the convention; one clear line for anything else."""
        from .errors import InputError

        parts = [part for part in str(text).strip().lower().replace(",", "-").split("-")]
        usage = (
            "--reference-convention takes WORLD-BODY-ORDER-DIRECTION: WORLD ned, enu or nwu; BODY three letters "
            "such as frd or flu (or 'body': the log's --body-frame); ORDER wxyz or xyzw; DIRECTION body2world or "
            f"world2body; trailing parts may be left out (e.g. enu-flu); got {text!r}"
        )
        if not 1 <= len(parts) <= 4 or parts[0].upper() not in Frame.__members__:
            raise InputError(usage)
        body = parts[1] if len(parts) > 1 else "body"
        order = parts[2] if len(parts) > 2 else "wxyz"
        direction = parts[3] if len(parts) > 3 else "body2world"
        if order not in ("wxyz", "xyzw") or direction not in ("body2world", "world2body"):
            raise InputError(usage)
        if body != "body":
            try:
                body_frame_matrix(body)
            except InputError as exc:
                raise InputError(f"{usage} ({exc})") from None
        return cls(
            Frame(parts[0].upper()), None if body == "body" else body, order == "wxyz", direction == "body2world"
        )


def _unit_rows(quaternions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quaternion rows (N×4) normalised, and which are attitudes (finite, norm over 0.5)."""
    q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    with np.errstate(over="ignore", invalid="ignore"):
        norm = np.linalg.norm(q, axis=1)
        good = np.isfinite(q).all(axis=1) & np.isfinite(norm) & (norm > 0.5)
        unit = np.where(good[:, None], q / np.where(good, norm, 1.0)[:, None], np.nan)
    return unit, good


#: What a reference attitude is unless stated: body → NED, scalar first, the body the log's own.
DEFAULT_REFERENCE_CONVENTION = ReferenceConvention()


def reference_to_frd_ned(
    quaternions: np.ndarray, convention: ReferenceConvention, body_frame: str | None = None
) -> np.ndarray:
    """Reference quaternions (N×4) written in ``convention`` as rumbo's attitudes: body FRD → NED,
    ``w x y z``, ``w >= 0``: ``R = T_world · R_given · M_bodyᵀ`` (``T_world`` the world frame's
    axes in NED, ``M_body`` = :func:`body_frame_matrix`), ``R_given`` inverted first when it maps
    world to body. ``body_frame`` is the log's, for a convention that leaves its body unstated.
    Rows that are not finite or have a norm below 0.5 become NaN rows.

    Examples
    --------
    A z-up body level in ENU heading east, scalar last, world → body: a 90° turn about down in NED.

    >>> q = np.array([[0.0, 0.0, 0.0, 1.0]])  # identity, x y z w
    >>> reference_to_frd_ned(q, ReferenceConvention.parse("enu-flu-xyzw-world2body")).round(6) + 0.0
    array([[0.707107, 0.      , 0.      , 0.707107]])
    """
    from scipy.spatial.transform import Rotation

    unit, good = _unit_rows(quaternions)
    out = np.full(unit.shape, np.nan)
    if good.any():
        attitude = Rotation.from_quat(unit[good][:, [1, 2, 3, 0]] if convention.scalar_first else unit[good])
        if not convention.body_to_world:
            attitude = attitude.inv()
        body = body_frame_matrix(convention.with_body(body_frame).body or "frd")
        matrices = _TO_NED[Frame(convention.world)] @ attitude.as_matrix() @ body.T  # (scipy's * is slow here)
        wxyz = Rotation.from_matrix(matrices).as_quat()[:, [3, 0, 1, 2]]
        wxyz *= np.where(wxyz[:, :1] < 0, -1.0, 1.0)
        out[good] = wxyz
    return out


def reference_from_frd_ned(
    quaternions_wxyz: np.ndarray, convention: ReferenceConvention, body_frame: str | None = None
) -> np.ndarray:
    """The inverse of :func:`reference_to_frd_ned`: body FRD → NED attitudes (N×4, w x y z) written
    in ``convention`` (NaN rows stay NaN).

    Examples
    --------
    >>> q = np.array([[0.9, 0.1, -0.3, 0.2]]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2])
    >>> convention = ReferenceConvention.parse("enu-flu-xyzw-world2body")
    >>> bool(np.allclose(reference_to_frd_ned(reference_from_frd_ned(q, convention), convention), q))
    True
    """
    from scipy.spatial.transform import Rotation

    unit, good = _unit_rows(quaternions_wxyz)
    out = np.full(unit.shape, np.nan)
    if good.any():
        attitude = Rotation.from_quat(unit[good][:, [1, 2, 3, 0]])
        body = body_frame_matrix(convention.with_body(body_frame).body or "frd")
        given = Rotation.from_matrix(_TO_NED[Frame(convention.world)].T @ attitude.as_matrix() @ body)
        if not convention.body_to_world:
            given = given.inv()
        xyzw = given.as_quat()
        out[good] = xyzw[:, [3, 0, 1, 2]] if convention.scalar_first else xyzw
    return out


#: Magnetic-field units rumbo understands, with their size in nanotesla.
FIELD_UNITS = {
    "T": 1e9,
    "mT": 1e6,
    "uT": 1e3,
    "nT": 1.0,
    "gauss": 1e5,
    "mgauss": 1e2,
}


def unit_scale(from_unit: str, to_unit: str) -> float:
    """Factor that converts a field value from ``from_unit`` to ``to_unit``.

    Examples
    --------
    >>> unit_scale("gauss", "uT")
    100.0
    """
    from .errors import InputError

    for unit in (from_unit, to_unit):
        if unit not in FIELD_UNITS:
            raise InputError(f"unknown field unit {unit!r}; use one of {', '.join(FIELD_UNITS)}")
    return FIELD_UNITS[from_unit] / FIELD_UNITS[to_unit]


@dataclasses.dataclass(frozen=True)
class Sensitivity:
    """How much field one count of a magnetometer is: ``per_count`` ``units`` per count.

    ``part`` says where it comes from (a datasheet's part and range), for messages.

    Examples
    --------
    >>> sensitivity = Sensitivity(0.15, "uT", "ICM-20948 (AK09916)")
    >>> sensitivity.scale_to("mgauss"), sensitivity.label()
    (1.5, '0.15 uT per count (ICM-20948 (AK09916))')
    """

    per_count: float
    units: str
    part: str = ""

    def __post_init__(self) -> None:
        from .errors import InputError

        if not (np.isfinite(self.per_count) and self.per_count > 0):
            raise InputError(f"a sensitivity must be a positive field per count; got {self.per_count!r}")
        if self.units not in FIELD_UNITS:
            raise InputError(f"unknown field unit {self.units!r} of a sensitivity; use one of {', '.join(FIELD_UNITS)}")
        object.__setattr__(self, "per_count", float(self.per_count))

    def scale_to(self, unit: str) -> float:
        """The field of one count, in ``unit``."""
        return self.per_count * unit_scale(self.units, unit)

    def label(self) -> str:
        """The sensitivity in words."""
        return f"{self.per_count:.6g} {self.units} per count" + (f" ({self.part})" if self.part else "")

    def to_dict(self) -> dict[str, Any]:
        """For the calibration JSON."""
        return {"per_count": self.per_count, "units": self.units, "part": self.part}

    @classmethod
    def from_dict(cls, document: Mapping[str, Any]) -> Sensitivity:
        """The inverse of :meth:`to_dict`."""
        from .errors import FileFormatError

        try:
            return cls(float(document["per_count"]), str(document["units"]), str(document.get("part", "")))
        except (KeyError, TypeError, ValueError) as exc:
            raise FileFormatError(f"a sensitivity needs per_count and units; got {document!r}") from exc
