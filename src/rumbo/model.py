"""The calibration model, written once.

.. math::  \\mathbf{c} = K\\,(\\mathbf{m} - \\mathbf{b} - \\mathbf{d}\\,s)

``m`` is a raw sample, ``b`` the :attr:`Calibration.hard_iron_offset` (raw units), ``K`` the
:attr:`Calibration.soft_iron_matrix`, and ``c`` the calibrated field, whose magnitude is
:attr:`Calibration.field_strength` (in :attr:`Calibration.units`) wherever the Earth's field
is undisturbed. The last term is optional: the motors' field, ``d`` the
:attr:`Calibration.interference` (raw units per unit of source) times ``s``, the battery
current in amperes or the throttle from 0 to 1 (:attr:`Calibration.interference_source`)
of the same sample. Without it (``interference`` None) the model is ``K (m - b)``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from ._validate import as_matrix, as_series, as_vector, as_vectors
from .conventions import Sensitivity
from .errors import FileFormatError, InputError

__all__ = [
    "Calibration",
    "SCHEMA",
    "SCHEMA_VERSION",
    "INTERFERENCE_SCHEMA_VERSION",
    "MODEL_EQUATION",
    "INTERFERENCE_MODEL_EQUATION",
    "INTERFERENCE_SOURCES",
]

SCHEMA = "rumbo.calibration"
#: The version of a calibration without an interference term (every rumbo reads it).
SCHEMA_VERSION = 1
#: The version of a calibration with one: a rumbo that predates the term refuses the file
#: (it reads version 1 only) instead of loading it without the term.
INTERFERENCE_SCHEMA_VERSION = 2
MODEL_EQUATION = "calibrated = soft_iron_matrix @ (raw - hard_iron_offset)"
INTERFERENCE_MODEL_EQUATION = (
    "calibrated = soft_iron_matrix @ (raw - hard_iron_offset - interference * interference_source)"
)
#: What an interference term is proportional to: battery current in amperes, or throttle from 0 to 1.
INTERFERENCE_SOURCES = ("current", "throttle")
#: The source's words, for messages.
_SOURCE_WORDS = {"current": "the battery current (A)", "throttle": "the throttle (0 to 1)"}


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclasses.dataclass(frozen=True, eq=False)
class Calibration:
    """A fitted sensor calibration: ``calibrated = K (raw - b)``.

    Parameters
    ----------
    hard_iron_offset : array_like, shape (3,)
        ``b``, the offset subtracted from raw samples, in ``raw_units``.
    soft_iron_matrix : array_like, shape (3, 3)
        ``K``; row ``i`` gives calibrated component ``i``. Must be invertible.
    field_strength : float, default 1.0
        Magnitude of the calibrated field the fit aimed for, in ``units``
        (1.0 for the seed's normalised unit sphere).
    units : str, default "normalised"
        Unit of the calibrated output (``"normalised"``, ``"uT"``, ``"nT"``, ``"gauss"``, ...).
    raw_units : str, default "counts"
        Unit of the raw input samples.
    method : str, default ""
        What produced this calibration, e.g. ``"ellipsoid/li-griffiths/symmetric"``.
    sensor : str, default "magnetometer"
        ``"magnetometer"`` or ``"accelerometer"``.
    raw_sensitivity : Sensitivity, optional
        For raw samples in counts: the field of one count, when it was stated
        (``--units counts:0.15uT``); exports then write the target's unit. In the JSON
        document as ``raw_sensitivity`` (absent when unknown; older rumbo versions ignore it).
    interference : array_like, shape (3,), optional
        ``d``, the motors' field in ``raw_units`` per unit of ``interference_source``: the
        raw reading moves by ``d * s`` at source ``s`` (``rumbo fit --compensate``).
    interference_source : {"current", "throttle"}, optional
        What ``s`` is: battery current in amperes or throttle from 0 to 1. Given exactly
        when ``interference`` is.

    Examples
    --------
    >>> cal = Calibration([10.0, -5.0, 2.0], np.diag([0.5, 0.5, 0.25]))
    >>> cal.apply([[12.0, -5.0, 6.0]])
    array([[1., 0., 1.]])
    >>> np.allclose(cal.inverse().apply(cal.apply([[1.0, 2.0, 3.0]])), [[1.0, 2.0, 3.0]])
    True

    With the motors' field, 0.5 raw units per ampere along x, the current of each sample is needed:

    >>> motors = Calibration([10.0, -5.0, 2.0], np.eye(3), interference=[0.5, 0.0, 0.0], interference_source="current")
    >>> motors.apply([[12.0, -5.0, 2.0], [22.0, -5.0, 2.0]], source=[4.0, 24.0])
    array([[0., 0., 0.],
           [0., 0., 0.]])
    """

    hard_iron_offset: np.ndarray
    soft_iron_matrix: np.ndarray
    field_strength: float = 1.0
    units: str = "normalised"
    raw_units: str = "counts"
    method: str = ""
    sensor: str = "magnetometer"
    raw_sensitivity: Sensitivity | None = None
    interference: np.ndarray | None = None
    interference_source: str | None = None

    def __post_init__(self) -> None:
        offset = as_vector(self.hard_iron_offset, "hard_iron_offset")
        matrix = as_matrix(self.soft_iron_matrix, "soft_iron_matrix")
        if not np.isfinite(np.linalg.cond(matrix)) or abs(np.linalg.det(matrix)) == 0.0:
            raise InputError("soft_iron_matrix is singular; a calibration must be invertible")
        strength = float(self.field_strength)
        if not (math.isfinite(strength) and strength > 0.0):
            raise InputError(f"field_strength must be a positive number; got {self.field_strength!r}")
        if self.sensor not in ("magnetometer", "accelerometer"):
            raise InputError(f"sensor must be 'magnetometer' or 'accelerometer'; got {self.sensor!r}")
        sensitivity = self.raw_sensitivity
        if isinstance(sensitivity, Mapping):
            sensitivity = Sensitivity.from_dict(sensitivity)
        if sensitivity is not None and self.raw_units != "counts":
            raise InputError(f"raw_sensitivity applies to raw samples in counts; raw_units is {self.raw_units!r}")
        object.__setattr__(self, "raw_sensitivity", sensitivity)
        object.__setattr__(self, "hard_iron_offset", _frozen(offset))
        object.__setattr__(self, "soft_iron_matrix", _frozen(matrix))
        object.__setattr__(self, "field_strength", strength)
        if (self.interference is None) != (self.interference_source is None):
            raise InputError(
                "interference and interference_source go together: give both (the motors' field per unit of "
                "'current' or 'throttle') or neither"
            )
        if self.interference is not None:
            if self.interference_source not in INTERFERENCE_SOURCES:
                raise InputError(
                    f"interference_source must be 'current' or 'throttle'; got {self.interference_source!r}"
                )
            object.__setattr__(self, "interference", _frozen(as_vector(self.interference, "interference")))

    # ------------------------------------------------------------------ the model
    def apply(self, raw: Any, source: Any = None) -> np.ndarray:
        """Calibrate raw samples: ``K (raw - b - d s)`` for each row. Returns shape (N, 3).

        ``source`` (N values) is the interference source of each row — the battery current
        in amperes or the throttle from 0 to 1, as :attr:`interference_source` says; it is
        required when the calibration has an interference term and ignored when it has none.
        """
        samples = self.compensate(raw, source)
        return (samples - self.hard_iron_offset) @ self.soft_iron_matrix.T

    def compensate(self, raw: Any, source: Any = None) -> np.ndarray:
        """Raw samples with the motors' field removed: ``raw - d s`` (raw units), or the
        samples unchanged (a copy) when the calibration has no interference term.

        Examples
        --------
        >>> cal = Calibration(np.zeros(3), np.eye(3), interference=[0.0, 0.0, 2.0], interference_source="throttle")
        >>> cal.compensate([[1.0, 1.0, 1.0]], source=[0.5])
        array([[1., 1., 0.]])
        >>> cal.compensate([[1.0, 1.0, 1.0]])
        Traceback (most recent call last):
        ...
        rumbo.errors.InputError: this calibration removes the motors' field in proportion to the throttle (0 to 1); give the throttle of every sample (source=...)
        """
        samples = as_vectors(raw, "raw samples")
        if self.interference is None:
            return samples
        if source is None:
            raise InputError(
                f"this calibration removes the motors' field in proportion to "
                f"{_SOURCE_WORDS[self.interference_source]}; give the {self.interference_source} of every sample "
                "(source=...)"
            )
        values = as_series(source, self.interference_source, samples.shape[0])
        return samples - values[:, None] * self.interference

    def without_interference(self) -> Calibration:
        """The same calibration without its interference term: ``K (raw - b)``, the
        calibration at zero current or throttle."""
        if self.interference is None:
            return self
        return dataclasses.replace(self, interference=None, interference_source=None)

    def inverse(self) -> Calibration:
        """The calibration that maps calibrated values back to raw ones.

        ``raw = K⁻¹ c + b + d s`` written in the same model: ``K' = K⁻¹``, ``b' = -K b``
        and ``d' = -K d`` for the same source.
        """
        interference = None if self.interference is None else -self.soft_iron_matrix @ self.interference
        return dataclasses.replace(
            self,
            hard_iron_offset=-self.soft_iron_matrix @ self.hard_iron_offset,
            soft_iron_matrix=np.linalg.inv(self.soft_iron_matrix),
            field_strength=self.field_strength,
            units=self.raw_units,
            raw_units=self.units,
            raw_sensitivity=None,
            method=f"inverse of {self.method}" if self.method else "inverse",
            interference=interference,
        )

    def compose(self, inner: Calibration) -> Calibration:
        """The single calibration equal to applying ``inner`` first, then ``self``.

        Use it to calibrate data that was already corrected by ``inner``:
        ``K = K_self K_inner`` and ``b = b_inner + K_inner⁻¹ b_self``; interference terms
        add the same way, ``d = d_inner + K_inner⁻¹ d_self``, when both have the same source
        (or only one has a term).

        Examples
        --------
        >>> old = Calibration([1.0, 2.0, 3.0], 2.0 * np.eye(3))
        >>> new = Calibration([0.5, 0.0, 0.0], np.diag([1.0, 1.0, 0.5]))
        >>> x = np.array([[4.0, 5.0, 6.0]])
        >>> np.allclose(new.compose(old).apply(x), new.apply(old.apply(x)))
        True
        """
        k_inner = inner.soft_iron_matrix
        sources = {c.interference_source for c in (self, inner) if c.interference is not None}
        if len(sources) > 1:
            raise InputError(
                "these calibrations remove the motors' field in proportion to different sources (current and "
                "throttle); one calibration holds one source: refit on the raw log with one --compensate"
            )
        interference = None
        if sources:
            interference = np.zeros(3) if inner.interference is None else inner.interference.copy()
            if self.interference is not None:
                interference += np.linalg.solve(k_inner, self.interference)
        return dataclasses.replace(
            self,
            hard_iron_offset=inner.hard_iron_offset + np.linalg.solve(k_inner, self.hard_iron_offset),
            soft_iron_matrix=self.soft_iron_matrix @ k_inner,
            raw_units=inner.raw_units,
            raw_sensitivity=inner.raw_sensitivity,
            method=f"{self.method} after {inner.method}".strip(),
            interference=interference,
            interference_source=next(iter(sources), None),
        )

    # ------------------------------------------------------------------ structure
    def polar(self) -> tuple[np.ndarray, np.ndarray]:
        """Split ``K = R P`` into an orthogonal ``R`` and a symmetric positive-definite ``P``.

        ``P`` carries the scale and non-orthogonality; ``R`` is the rotation (a reflection
        when ``det K < 0``) that the calibration applies on top. For the seed's upper-
        triangular (Cholesky) form ``R`` is a spurious rotation of the sensor frame.

        Computed from the singular value decomposition ``K = W S Vᵀ``: ``R = W Vᵀ`` and
        ``P = V S Vᵀ`` (as ``scipy.linalg.polar``, without importing scipy).

        Examples
        --------
        >>> turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        >>> rotation, symmetric = Calibration(np.zeros(3), turn @ np.diag([2.0, 1.0, 1.0])).polar()
        >>> np.allclose(rotation, turn), np.allclose(symmetric, np.diag([2.0, 1.0, 1.0]))
        (True, True)
        """
        w, singular, vt = np.linalg.svd(self.soft_iron_matrix)
        symmetric = (vt.T * singular) @ vt
        return w @ vt, (symmetric + symmetric.T) / 2.0

    @property
    def rotation_deg(self) -> float:
        """Angle of the rotation part ``R`` of ``K = R P``, in degrees."""
        rotation, _ = self.polar()
        if np.linalg.det(rotation) < 0:
            rotation = -rotation
        # sin and cos of the angle from the skew and trace parts: accurate near 0 and 180°.
        skew = np.array(
            [rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0], rotation[1, 0] - rotation[0, 1]]
        )
        return float(np.degrees(np.arctan2(np.linalg.norm(skew) / 2.0, (np.trace(rotation) - 1.0) / 2.0)))

    @property
    def is_reflection(self) -> bool:
        """True when ``det K < 0``: the calibration mirrors the sensor frame."""
        return bool(np.linalg.det(self.soft_iron_matrix) < 0)

    def symmetric(self) -> Calibration:
        """The same calibration with the rotation removed (``K → P``)."""
        _, symmetric = self.polar()
        return dataclasses.replace(self, soft_iron_matrix=symmetric, method=f"{self.method} (symmetric part)")

    def allclose(self, other: Calibration, *, rtol: float = 1e-9, atol: float = 1e-12) -> bool:
        """True when both calibrations have the same parameters to within tolerance."""
        if self.interference_source != other.interference_source:
            return False
        same_interference = self.interference is None or np.allclose(
            self.interference, other.interference, rtol=rtol, atol=atol
        )
        return bool(
            np.allclose(self.hard_iron_offset, other.hard_iron_offset, rtol=rtol, atol=atol)
            and np.allclose(self.soft_iron_matrix, other.soft_iron_matrix, rtol=rtol, atol=atol)
            and math.isclose(self.field_strength, other.field_strength, rel_tol=rtol)
            and same_interference
        )

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary with the schema name and version (version 2, with the
        ``interference`` and ``interference_source`` keys, only for a calibration with an
        interference term)."""
        plain = self.interference is None
        document = {
            "schema": SCHEMA,
            "schema_version": SCHEMA_VERSION if plain else INTERFERENCE_SCHEMA_VERSION,
            "model": MODEL_EQUATION if plain else INTERFERENCE_MODEL_EQUATION,
            "sensor": self.sensor,
            "method": self.method,
            "hard_iron_offset": self.hard_iron_offset.tolist(),
            "soft_iron_matrix": self.soft_iron_matrix.tolist(),
            "field_strength": self.field_strength,
            "units": self.units,
            "raw_units": self.raw_units,
        }
        if self.raw_sensitivity is not None:
            document["raw_sensitivity"] = self.raw_sensitivity.to_dict()
        if not plain:
            document["interference"] = self.interference.tolist()
            document["interference_source"] = self.interference_source
        return document

    @classmethod
    def from_dict(cls, document: Mapping[str, Any]) -> Calibration:
        """Build a calibration from :meth:`to_dict` output (extra keys are ignored)."""
        if not isinstance(document, Mapping):
            raise FileFormatError("a calibration must be a JSON object")
        if document.get("schema") != SCHEMA:
            raise FileFormatError(
                f"not a rumbo calibration (schema is {document.get('schema')!r}, expected {SCHEMA!r}); "
                "create one with 'rumbo fit LOG -o CAL.json'"
            )
        version = document.get("schema_version")
        if version not in (SCHEMA_VERSION, INTERFERENCE_SCHEMA_VERSION) or isinstance(version, bool):
            raise FileFormatError(
                f"calibration schema_version {version!r} is not supported (this rumbo reads versions "
                f"{SCHEMA_VERSION} and {INTERFERENCE_SCHEMA_VERSION}); upgrade rumbo or refit"
            )
        required = ["hard_iron_offset", "soft_iron_matrix"]
        if version == INTERFERENCE_SCHEMA_VERSION:
            required += ["interference", "interference_source"]
        missing = [key for key in required if key not in document]
        if missing:
            raise FileFormatError(f"calibration is missing {', '.join(missing)}")
        if version == SCHEMA_VERSION and document.get("interference") is not None:
            raise FileFormatError(
                f"calibration schema_version {SCHEMA_VERSION} has no interference term, but this file holds one; "
                f"a calibration with the motors' field is version {INTERFERENCE_SCHEMA_VERSION} (refit, or fix the file)"
            )
        interference = document.get("interference") if version == INTERFERENCE_SCHEMA_VERSION else None
        return cls(
            hard_iron_offset=document["hard_iron_offset"],
            soft_iron_matrix=document["soft_iron_matrix"],
            field_strength=document.get("field_strength", 1.0),
            units=str(document.get("units", "normalised")),
            raw_units=str(document.get("raw_units", "counts")),
            method=str(document.get("method", "")),
            sensor=str(document.get("sensor", "magnetometer")),
            raw_sensitivity=document.get("raw_sensitivity"),
            interference=interference,
            interference_source=None if interference is None else document["interference_source"],
        )

    def to_json(self, **extra: Any) -> str:
        """JSON text of :meth:`to_dict`, with ``extra`` top-level keys (e.g. ``quality``)."""
        return json.dumps({**self.to_dict(), **extra}, indent=2) + "\n"

    @classmethod
    def from_json(cls, text: str) -> Calibration:
        """Parse JSON text written by :meth:`to_json`."""
        try:
            document = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"calibration is not valid JSON ({exc.msg} at line {exc.lineno})") from None
        return cls.from_dict(document)

    def save(self, path: str | os.PathLike[str], **extra: Any) -> None:
        """Write the JSON file atomically (a temporary file renamed into place)."""
        from .io.atomic import write_text_atomic

        write_text_atomic(path, self.to_json(**extra))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Calibration:
        """Read a calibration JSON file."""
        from .io.atomic import read_text

        return cls.from_json(read_text(path, what="calibration file"))
