"""Calibration parameters in the forms firmware loads.

:data:`EXPORTERS` maps a format name to ``function(calibration) -> str``. Each target's
correction formula is written in its module and checked in the tests against
:meth:`rumbo.model.Calibration.apply`. Formats in :data:`SYMMETRIC_ONLY` hold only a
symmetric matrix and get the symmetric polar factor of ``K``.
"""

from __future__ import annotations

from collections.abc import Callable

from ..errors import InputError
from ..model import Calibration
from .ardupilot import format_ardupilot
from .c_header import format_c_header
from .matlab import format_matlab
from .nxp import format_nxp
from .px4 import format_px4
from .uquad import format_uquad

__all__ = ["EXPORTERS", "SYMMETRIC_ONLY", "format_json", "export"]


def format_json(calibration: Calibration) -> str:
    """rumbo's own calibration JSON (what ``rumbo fit -o`` writes, without the quality block)."""
    return calibration.to_json()


#: Format name → exporter.
EXPORTERS: dict[str, Callable[[Calibration], str]] = {
    "json": format_json,
    "c-header": format_c_header,
    "ardupilot": format_ardupilot,
    "px4": format_px4,
    "matlab": format_matlab,
    "nxp": format_nxp,
    "uquad": format_uquad,
}
#: Formats whose target stores a symmetric matrix only (the rotation in K is discarded).
SYMMETRIC_ONLY = frozenset({"ardupilot", "px4", "nxp"})


def export(calibration: Calibration, format: str, **options) -> str:
    """The text of ``calibration`` in ``format`` (``options`` such as ``instance=`` go to the exporter)."""
    if format not in EXPORTERS:
        raise InputError(f"unknown export format {format!r}; use one of {', '.join(EXPORTERS)}")
    return EXPORTERS[format](calibration, **options)
