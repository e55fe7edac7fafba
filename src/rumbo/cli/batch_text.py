"""What ``rumbo batch`` prints: the run, the output's summary by format, each compass's health and its steps."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ..batch import BatchReport, CompassHealth

__all__ = ["format_run", "format_table", "format_health", "format_steps", "FAILURES_SHOWN"]

#: Failed logs listed by name under the summary (the rest are counted).
FAILURES_SHOWN = 10


def _columns(rows: Sequence[Sequence[Any]], header: Sequence[str]) -> list[str]:
    """Left-aligned first column, right-aligned others, two spaces apart."""
    table = [list(map(str, header)), *[list(map(str, row)) for row in rows]]
    widths = [max(len(row[i]) for row in table) for i in range(len(header))]
    lines = []
    for row in table:
        cells = [row[0].ljust(widths[0])] + [cell.rjust(width) for cell, width in zip(row[1:], widths[1:])]
        lines.append("  ".join(cells).rstrip())
    return lines


def format_run(report: BatchReport, output: str) -> str:
    """What this run did: logs found, done, skipped; time and rate; the output.

    Examples
    --------
    >>> report = BatchReport(found=3, processed=2, failed=1, unchanged=1, rows=2, error_rows=1, seconds=2.0, workers=2)
    >>> print(format_run(report, "f.parquet"))
    batch             3 logs: 2 processed (2 rows, 1 of them with an error), 1 unchanged since the output's run
                      2.0 s on 2 Dask workers, 1.0 logs/s
    """
    parts = [f"{report.processed} processed ({report.rows} rows, {report.error_rows} of them with an error)"]
    if report.unchanged:
        parts.append(f"{report.unchanged} unchanged since the output's run")
    if report.already_done:
        parts.append(f"{report.already_done} already in the output (same content)")
    if report.duplicates:
        parts.append(f"{report.duplicates} copies of another log (recorded once)")
    where = f"on {report.workers} Dask workers" if report.workers else "in a plain loop"
    rate = report.processed / report.seconds if report.seconds > 0 else 0.0
    lines = [
        f"batch             {report.found} logs: {', '.join(parts)}",
        f"                  {report.seconds:.1f} s {where}, {rate:.1f} logs/s",
    ]
    if report.interrupted:
        lines.append("                  interrupted: the rest is done by running the same command again")
    return "\n".join(lines)


def format_table(table: Any) -> str:
    """The output's rows counted by format and verdict, then the failed logs."""
    from ..batch.rows import outcome, outcome_counts

    rows = table.select([c for c in ("name", "path", "format", "verdict", "error") if c in table.column_names])
    records = rows.to_pylist()
    counts = outcome_counts(records)
    lines = [f"written           {len(records)} rows in the output"]
    body = [(name, c["rows"], c["good"], c["marginal"], c["poor"], c["failed"]) for name, c in counts.items()]
    lines += ["", *_columns(body, ("format", "rows", "good", "marginal", "poor", "failed"))]
    failed = [record for record in records if outcome(record) == "failed"]
    if failed:
        lines += ["", f"failed ({len(failed)} rows of the output):"]
        for record in failed[:FAILURES_SHOWN]:
            lines.append(f"  {record.get('name') or record.get('path')}: {record.get('error') or 'no verdict'}")
        if len(failed) > FAILURES_SHOWN:
            lines.append(
                f"  ... and {len(failed) - FAILURES_SHOWN} more (SELECT name, error FROM 'OUTPUT' WHERE error IS NOT NULL)"
            )
    return "\n".join(lines)


def _vector(values: Any, radius: Any = None) -> str:
    """Components to about 1e-4 of the field's radius (4 significant digits without one)."""
    if radius is None or not radius > 0:
        return " ".join(f"{float(v):+.4g}" for v in values)
    decimals = max(0, int(-math.floor(math.log10(1e-4 * float(radius)))))
    return " ".join(f"{float(v):+.{decimals}f}" for v in values)


def _instance(instance: Any) -> str:
    return "" if instance is None else f" instance {instance}"


def format_health(health: Sequence[CompassHealth], *, merge: bool = False) -> str:
    """One line per compass: logs, steps, status, drift since the last step, latest (and merged) offset."""
    if not health:
        return "\nno vehicle named by any log: give --vehicle-from folder or a pattern"
    header = ["vehicle", "instance", "logs", "failed", "steps", "status", "since", "drift %", "offset (latest)"]
    if merge:
        header += ["offset (merged)", "merged"]
    body = []
    for compass in health:
        latest = compass.latest
        offset = [latest.get(f"hard_iron_offset_{a}") for a in "xyz"]
        row = [
            compass.vehicle,
            "-" if compass.instance is None else compass.instance,
            compass.logs,
            compass.failed,
            sum(step.step for step in compass.steps),
            compass.status,
            compass.since or "-",
            "-" if compass.drift_percent is None else f"{compass.drift_percent:.2f}",
            "-" if None in offset else _vector(offset, latest.get("field_radius")),
        ]
        if merge:
            merged = compass.merged
            if merged is None:
                row += ["-", "0"]
            else:
                row += [_vector(merged.calibration.hard_iron_offset, latest.get("field_radius")), compass.merged_logs]
        body.append(row)
    return "\n".join(["", *_columns(body, header)])


def format_steps(health: Sequence[CompassHealth], sigmas: float, floor_percent: float) -> str:
    """Every step, with its change and how far beyond the uncertainty it is."""
    lines = []
    for compass in health:
        for step in compass.steps:
            if not step.step:
                continue
            what = []
            if step.compass_changed:
                what.append("compass device changed")
            if step.offset_step or step.offset_change_percent > floor_percent:
                sigma = "" if step.offset_sigmas is None else f", {step.offset_sigmas:.0f} sigma"
                change = _vector(step.offset_change, compass.latest.get("field_radius"))
                what.append(f"offset {change} ({step.offset_change_percent:.1f} % of the field{sigma})")
            if step.radius_step:
                what.append(f"field strength {step.radius_change_percent:+.1f} % ({step.radius_basis})")
            where = f"{compass.vehicle}{_instance(compass.instance)}"
            lines.append(f"  {where}: {step.previous} -> {step.current}: {'; '.join(what)}")
    head = f"\nsteps (beyond {sigmas:g} sigma of the two calibrations and {floor_percent:g} % of the field):"
    return head + ("\n" + "\n".join(lines) if lines else " none")
