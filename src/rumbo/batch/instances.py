"""The sensor instances of one log: each magnetometer of a ULog (``multi_id``) or DataFlash log
(compass instance) is a row of its own; the other formats hold one.

The listing is each reader's own (:func:`rumbo.io.formats.ulog.ulog_instances`,
:func:`rumbo.io.formats.dataflash.dataflash_instances`); an ``instance`` given in the reading
options picks that one alone.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from ..io import detect_format

__all__ = ["instances_of", "INSTANCE_FORMATS"]

#: Formats whose reader takes ``instance=``, and how their instances are listed.
INSTANCE_FORMATS = ("ulog", "dataflash")


def instances_of(path: str | os.PathLike[str], reading: Mapping[str, Any]) -> tuple[str, tuple[int | None, ...]]:
    """``(format, instances)`` of a log: ``(None,)`` for a format of one sensor, the listed
    instances (at least ``0``, whose reading then says what is wrong) for the others.

    Examples
    --------
    >>> instances_of("flight.csv", {})
    ('csv', (None,))
    >>> instances_of("flight.ulg", {"instance": 1})
    ('ulog', (1,))
    """
    name = detect_format(path, reading.get("format"))
    if name not in INSTANCE_FORMATS:
        return name, (None,)
    if reading.get("instance") is not None:
        return name, (int(reading["instance"]),)
    if name == "ulog":
        from ..io.formats.ulog import ulog_instances

        found = ulog_instances(path, reading.get("topic") or "sensor_mag")
    else:
        from ..io.formats.dataflash import dataflash_instances

        found = dataflash_instances(path)
    return name, found or (0,)
