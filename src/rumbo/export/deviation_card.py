"""A deviation card in the forms people keep beside a compass: a text table, CSV, JSON.

The card is the JSON document ``rumbo fit LOG --method deviation -o card.json`` writes
(``kind: "deviation_card"``); these functions read its ``card`` rows and coefficients, so a
card written earlier exports without refitting. :data:`CARD_EXPORTERS` maps a format name
to ``function(document) -> str``.
"""

from __future__ import annotations

import io
import json
from collections.abc import Callable
from typing import Any

from ..errors import InputError

__all__ = ["CARD_EXPORTERS", "CARD_KIND", "is_card", "format_card_text", "format_card_csv", "format_card_json"]

#: The ``kind`` of a deviation card's document (as :data:`rumbo.fit.deviation.CARD_KIND`).
CARD_KIND = "deviation_card"


def is_card(document: Any) -> bool:
    """Whether ``document`` (a parsed JSON file) is a deviation card."""
    return isinstance(document, dict) and document.get("kind") == CARD_KIND


def _rows(document: dict[str, Any]) -> list[dict[str, Any]]:
    if not is_card(document):
        raise InputError('not a deviation card: its JSON has no "kind": "deviation_card"')
    rows = document.get("card")
    if not isinstance(rows, list) or not rows:
        raise InputError('the deviation card has no table (its "card" list is missing or empty)')
    try:
        return [
            {
                "compass": float(row["compass_heading_deg"]),
                "deviation": float(row["deviation_deg"]),
                "magnetic": float(row["magnetic_heading_deg"]),
                "std": None if row.get("std_deg") is None else float(row["std_deg"]),
            }
            for row in rows
        ]
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"the deviation card's table is damaged: {exc}") from None


def _signed(value: float) -> str:
    return "   --" if value != value else f"{value:+5.1f}"


def format_card_text(document: dict[str, Any]) -> str:
    """The card as a table for the chart table: compass heading, deviation (east +) and
    magnetic heading every 15°, two columns of headings side by side.

    Examples
    --------
    >>> from rumbo.fit.deviation import DeviationCard
    >>> card = DeviationCard((0.0, 0.05, 0.0, 0.0, 0.0)).to_dict()
    >>> print(format_card_text(card).splitlines()[3])
    compass  deviation  magnetic    compass  deviation  magnetic
    """
    rows = _rows(document)
    coefficients = document.get("coefficients_deg", {})
    lines = [
        "deviation card    magnetic heading = compass heading + deviation (east +, degrees)",
        f"compass           {document.get('compass', '')}",
        "coefficients      "
        + "  ".join(f"{name} {coefficients[name]:+.2f}" for name in "ABCDE" if name in coefficients),
        "compass  deviation  magnetic    compass  deviation  magnetic",
    ]
    half = (len(rows) + 1) // 2

    def cell(row: dict[str, Any]) -> str:
        std = "" if row["std"] is None else f" ±{row['std']:.1f}"
        return f"  {row['compass']:03.0f}    {_signed(row['deviation'])}{std:<5}  {row['magnetic']:05.1f}"

    for left, right in zip(rows[:half], rows[half:] + [None] * (2 * half - len(rows))):
        lines.append(cell(left) + ("    " + cell(right) if right is not None else ""))
    if "declination_deg" in document:
        lines.append(f"true heading      magnetic heading + declination ({document['declination_deg']:+.2f} deg)")
    return "\n".join(line.rstrip() for line in lines) + "\n"


def format_card_csv(document: dict[str, Any]) -> str:
    """The card as CSV: ``compass_heading_deg,deviation_deg,magnetic_heading_deg,std_deg``."""
    out = io.StringIO()
    out.write("compass_heading_deg,deviation_deg,magnetic_heading_deg,std_deg\n")
    for row in _rows(document):
        std = "" if row["std"] is None else f"{row['std']:.3f}"
        out.write(f"{row['compass']:g},{row['deviation']:.3f},{row['magnetic']:.3f},{std}\n")
    return out.getvalue()


def format_card_json(document: dict[str, Any]) -> str:
    """The card's document as it is (checked to be a card)."""
    _rows(document)
    return json.dumps(document, indent=2) + "\n"


#: Format name → card exporter.
CARD_EXPORTERS: dict[str, Callable[[dict[str, Any]], str]] = {
    "text": format_card_text,
    "csv": format_card_csv,
    "json": format_card_json,
}
