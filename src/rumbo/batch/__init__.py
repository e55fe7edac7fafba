"""A fleet's logs: every log calibrated on Dask, and each vehicle's compasses followed over time.

:func:`find_logs` expands files, folders and patterns; :func:`run_batch` calibrates each
log's sensor instances on the workers of a ``dask.distributed`` cluster (or in a plain
loop) with the pipeline of ``rumbo fit`` and writes one row per log and instance to a
Parquet file, resuming where an interrupted run stopped; :func:`compass_health` follows
each vehicle's compasses from log to log (steps, drift, one merged calibration).
``rumbo batch`` is the command; docs/batch.md the guide.
"""

from .files import LogFile, content_hash, find_logs
from .health import STEP_FLOOR_PERCENT, STEP_SIGMAS, CompassHealth, Step, compass_health, merged_calibration
from .run import BatchReport, run_batch
from .store import ResultStore
from .work import Outcome, Plan, process_log, process_logs

__all__ = [
    "LogFile",
    "find_logs",
    "content_hash",
    "Plan",
    "Outcome",
    "process_log",
    "process_logs",
    "run_batch",
    "BatchReport",
    "ResultStore",
    "compass_health",
    "merged_calibration",
    "CompassHealth",
    "Step",
    "STEP_SIGMAS",
    "STEP_FLOOR_PERCENT",
]
