"""The one way from a log to a trusted calibration, used by every command.

:func:`load_logs` reads (or streams) the logs, :func:`calibrate` chooses, fits, assesses,
advises and aligns, :func:`judge` assesses an earlier calibration on a new log; each
returns what the next needs, and :class:`Result` carries the outcome to the CLI, the
report, the demo and the exports.
"""

from .calibrate import ADVICE_MIN_SAMPLES, POSE_COLUMNS, Result, calibrate, judge, poses_of
from .load import STREAM_BYTES, Loaded, load_logs, streamable
from .settings import ALIGNMENTS, METHODS, SENSORS, EarthField, Settings

__all__ = [
    "Settings",
    "EarthField",
    "Result",
    "Loaded",
    "calibrate",
    "judge",
    "load_logs",
    "streamable",
    "poses_of",
    "METHODS",
    "SENSORS",
    "ALIGNMENTS",
    "POSE_COLUMNS",
    "STREAM_BYTES",
    "ADVICE_MIN_SAMPLES",
]
