"""What a pipeline run produced: :class:`Result`, the calibration with its quality and notes."""

from __future__ import annotations

import dataclasses
from typing import Any

from ..assess.quality import Quality
from ..fit.alignment import Alignment
from ..fit.alignment_check import AlignmentCheck
from ..fit.base import BaseCalibrator
from ..fit.changes import FieldChanges
from ..model import Calibration
from ..mounting import Mounting
from .settings import EarthField

__all__ = ["Result"]


@dataclasses.dataclass(frozen=True, eq=False)
class Result:
    """What a pipeline run produced.

    Attributes
    ----------
    calibration : Calibration
        The recommended calibration.
    quality : Quality
        Its quality numbers and, for a fit, the trust findings (``quality.trust``).
    source : str
        The log(s) it came from.
    calibrator : BaseCalibrator or None
        The fitted calibrator (None for :func:`judge`).
    alignment : Alignment or None
        The rotation onto the body, when asked for.
    orientations : dict or None
        For known orientations: the seed's field-error numbers and the heading offset.
    earth_field : EarthField or None
        The Earth's field the run used.
    notes : tuple of str
        What the user should know about how the run went (not warnings about the data:
        those are in ``quality.warnings``).
    streamed : dict or None
        For a log fitted from its moments: rows, the stride of the assessed copy, the reader.
    alignment_check : AlignmentCheck or None
        For a gravity alignment: whether it helped on held-out data, and why.
    mounting : Mounting or None
        For a calibration from motion: the magnetometer's mounting on the IMU.
    field_changes : FieldChanges or None
        For a log with a gyroscope fitted by ``auto`` or ``motion``: where the sensor's own
        field changed (a magnet moving with it), and which part was fitted.
    """

    calibration: Calibration
    quality: Quality
    source: str
    calibrator: BaseCalibrator | None = None
    alignment: Alignment | None = None
    orientations: dict[str, Any] | None = None
    earth_field: EarthField | None = None
    notes: tuple[str, ...] = ()
    streamed: dict[str, Any] | None = None
    alignment_check: AlignmentCheck | None = None
    mounting: Mounting | None = None
    field_changes: FieldChanges | None = None

    @property
    def verdict(self) -> str:
        """``"good"``, ``"marginal"`` or ``"poor"``."""
        return self.quality.verdict

    def to_dict(self) -> dict[str, Any]:
        """The calibration JSON document ``rumbo fit -o`` writes."""
        document: dict[str, Any] = self.calibration.to_dict()
        if self.orientations is not None:
            # Known poses fix K whatever the coverage, so the ellipsoid's coverage verdict does not apply.
            document["sphere_fit"] = self.quality.sphere.to_dict()
            document["orientations"] = self.orientations
        else:
            document["quality"] = self.quality.to_dict()
            if self.quality.trust is not None:
                document["rejected_fraction"] = self.quality.trust.rejected_fraction
        if self.streamed is not None:
            document["streamed"] = self.streamed
        if self.alignment is not None:
            document["alignment"] = self.alignment.to_dict()
        if self.alignment_check is not None:
            document["alignment_check"] = self.alignment_check.to_dict()
        if self.mounting is not None:
            document["mounting"] = self.mounting.to_dict()
        if self.field_changes is not None:
            document["field_changes"] = self.field_changes.to_dict()
        document["source"] = self.source
        if self.earth_field is not None and self.earth_field.geomagnetic is not None:
            document["reference_field"] = self.earth_field.geomagnetic.to_dict(self.earth_field.units)
        return document
