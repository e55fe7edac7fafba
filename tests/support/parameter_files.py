"""Reading the parameter files rumbo exports for ArduPilot and PX4, as the tests check them."""

from __future__ import annotations

__all__ = ["parameters"]


def parameters(text: str, separator: str) -> dict[str, float]:
    """Name → value of an exported parameter file (``,``: ArduPilot's; tab: QGroundControl's)."""
    values = {}
    for line in text.splitlines():
        if line.startswith("#") or not line.strip():
            continue
        fields = line.split(separator)
        name, value = (fields[0], fields[1]) if separator == "," else (fields[2], fields[3])
        values[name] = float(value)
    return values
