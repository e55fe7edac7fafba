"""``rumbo batch``: every log of a fleet calibrated on Dask, one Parquet row per log and sensor instance."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..batch import STEP_FLOOR_PERCENT, STEP_SIGMAS, Plan, compass_health, find_logs, run_batch
from ..batch.health import HEALTH_COLUMNS
from ..batch.store import ResultStore, table_of_rows
from ..batch.work import KEEP_SAMPLES
from ..errors import InputError
from ..io.atomic import check_not_input, open_atomic, write_text_atomic
from .batch_text import format_health, format_run, format_steps, format_table
from .commands import add_command
from .common import add_log_arguments, json_text, print_notes, reading_of
from .fit import add_fit_options, settings_of
from .progress import ProgressBar

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "batch",
        description=(
            "Calibrate every log (files, folders, patterns; any format rumbo reads) with the pipeline of "
            "'rumbo fit', on a local Dask cluster (--workers) or a running one (--scheduler), and write one "
            "Parquet row per log and sensor instance: the calibration, its quality and trust findings, the "
            "log's metadata and content hash. A log that fails records its error in its row. Running it "
            "again skips the logs already in the output, so an interrupted batch resumes. --by vehicle "
            "follows each vehicle's compasses from log to log (offset and field-strength steps, drift) and "
            "--merge fits one calibration per compass from its logs' merged moments."
        ),
    )
    add_log_arguments(parser, many=True)
    for action in parser._actions:  # the shared LOG argument's help speaks of fitting logs together
        if action.dest == "logs":
            action.help = "log files, folders (searched recursively) or quoted patterns like 'fleet/**/*.ulg'"
    add_fit_options(parser)
    parser.add_argument("-o", "--output", required=True, metavar="RESULTS.parquet", help="the Parquet file of rows")
    parser.add_argument(
        "--workers", type=int, default=_usable_cpus(), metavar="N",
        help="worker processes of the local Dask cluster (default: one per CPU; 0: a plain loop in this process)",
    )  # fmt: skip
    parser.add_argument(
        "--scheduler", metavar="tcp://HOST:8786",
        help="a running Dask scheduler to use instead of a local cluster (the workers must see the logs' paths)",
    )  # fmt: skip
    parser.add_argument(
        "--memory-limit", metavar="SIZE", help="memory of each local worker, e.g. 2GiB (default: the machine's, shared)"
    )
    parser.add_argument(
        "--vehicle-from", default="log", metavar="RULE",
        help="where a log's vehicle comes from when the log records none: 'folder' (its folder's name) or a regular "
        "expression searched in its path (its group 'vehicle', else its first group); default 'log': the log's own",
    )  # fmt: skip
    parser.add_argument(
        "--by", choices=("vehicle",), help="report each vehicle's compasses over time (steps, drift, status)"
    )
    parser.add_argument(
        "--merge",
        action="store_true",
        help="with --by vehicle: one calibration per compass from its logs since its last step",
    )
    parser.add_argument(
        "--step-sigmas", type=float, default=STEP_SIGMAS, metavar="K",
        help=f"a change is a step beyond K times the two calibrations' combined uncertainty (default {STEP_SIGMAS:g})",
    )  # fmt: skip
    parser.add_argument(
        "--step-floor", type=float, default=STEP_FLOOR_PERCENT, metavar="PERCENT",
        help=f"... and beyond this share of the field (default {STEP_FLOOR_PERCENT:g} %%)",
    )  # fmt: skip
    parser.add_argument(
        "--health", metavar="HEALTH.parquet", help="with --by vehicle: write every consecutive pair here"
    )
    parser.add_argument(
        "--calibrations",
        metavar="FOLDER",
        help="with --merge: write each merged calibration as VEHICLE-INSTANCE.json here",
    )
    parser.add_argument("--retry-errors", action="store_true", help="process again the logs whose rows hold an error")
    parser.add_argument(
        "--keep-samples", type=int, default=KEEP_SAMPLES, metavar="N",
        help=f"samples of each log kept in its row for --merge (default {KEEP_SAMPLES}; 0: none)",
    )  # fmt: skip
    parser.add_argument(
        "--log-timeout", type=float, metavar="SECONDS",
        help="stop a log's work after this long (default: the reader's limit for its size plus 120 s)",
    )  # fmt: skip
    parser.set_defaults(run=run)


def _usable_cpus() -> int:
    """CPUs this process may run on (its affinity, where the system says), else all."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _check(args: argparse.Namespace) -> None:
    if args.workers < 0:
        raise InputError(f"--workers must be 0 (a plain loop) or more; got {args.workers}")
    if args.merge and args.by != "vehicle":
        raise InputError("--merge merges each vehicle's logs: give it with --by vehicle")
    if args.health and args.by != "vehicle":
        raise InputError("--health writes the per-vehicle steps: give it with --by vehicle")
    if args.calibrations and not args.merge:
        raise InputError("--calibrations writes the merged calibrations: give it with --merge")
    if args.calibrations and not Path(args.calibrations).is_dir():
        raise InputError(f"--calibrations {args.calibrations} is not a folder; create it first")
    if args.keep_samples < 0:
        raise InputError(f"--keep-samples must be 0 or more; got {args.keep_samples}")
    if args.step_sigmas <= 0 or args.step_floor < 0:
        raise InputError("--step-sigmas must be positive and --step-floor 0 or more")
    if args.log_timeout is not None and args.log_timeout <= 0:
        raise InputError(f"--log-timeout must be positive; got {args.log_timeout:g}")
    if not args.output.endswith(".parquet"):
        raise InputError(f"-o {args.output}: the output is a Parquet file; name it like fleet.parquet")


def run(args: argparse.Namespace) -> int:
    _check(args)
    settings = settings_of(args)
    settings.check()
    if args.merge and not settings.plain:
        raise InputError(
            "--merge fits the merged moments of a vehicle's logs, which only a plain fit can: --method sphere, "
            "diagonal or ellipsoid, without --robust, --reject, --align or --uncertainty bootstrap"
        )
    if getattr(args, "log_with", None):
        raise InputError(
            "--with merges other files of one recording onto its LOG's clock; rumbo batch reads many recordings: "
            "merge each with rumbo fit LOG --with FILE"
        )
    outputs = [args.output, *(path for path in (args.health,) if path)]
    logs = find_logs(args.logs, vehicle_from=args.vehicle_from, exclude=outputs)
    for output in outputs:
        check_not_input(output, [log.path for log in logs])
    plan = Plan(settings, reading_of(args), keep_samples=args.keep_samples, seconds=args.log_timeout)
    with ProgressBar("logs", quiet=args.quiet, unit="log") as bar:
        report = run_batch(
            logs,
            plan,
            args.output,
            workers=args.workers,
            scheduler=args.scheduler,
            memory_limit=args.memory_limit,
            retry_errors=args.retry_errors,
            progress=bar,
        )
    print(format_run(report, args.output))
    table = report.table
    print(format_table(table))
    if args.by == "vehicle" and not report.interrupted:
        _health(args, settings, ResultStore(args.output))
    if report.interrupted:
        print(
            f"rumbo: interrupted: {report.processed} logs of this run are in {args.output}; "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    return 0


def _health(args: argparse.Namespace, settings, store: ResultStore) -> None:
    rows = [row for table in store.tables(HEALTH_COLUMNS) for row in table.to_pylist()]
    health = compass_health(
        rows, sigmas=args.step_sigmas, floor_percent=args.step_floor, merge=settings if args.merge else None
    )
    unassigned = sum(1 for row in rows if not row.get("vehicle"))
    print(format_health(health, merge=args.merge))
    print(format_steps(health, args.step_sigmas, args.step_floor))
    if unassigned:
        print_notes(
            args,
            [
                f"{unassigned} rows name no vehicle and are left out of --by vehicle; give --vehicle-from folder or a pattern"
            ],
        )
    if args.health:
        from .._optional import require

        pq = require("pyarrow.parquet", "batch", "rumbo batch's Parquet output")
        steps = table_of_rows([step.to_row() for compass in health for step in compass.steps])
        with open_atomic(args.health, "wb") as stream:
            pq.write_table(steps, stream)
        print(f"written           {args.health} ({steps.num_rows} pairs of consecutive logs)")
    if args.calibrations:
        written = 0
        for compass in health:
            if compass.merged is not None:
                name = f"{compass.vehicle}-{compass.instance if compass.instance is not None else 0}.json"
                safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in name)
                write_text_atomic(Path(args.calibrations) / safe, json_text(compass.merged.to_dict()))
                written += 1
        print(f"written           {written} merged calibrations in {args.calibrations}")
