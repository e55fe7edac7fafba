"""The one way from a log to a trusted calibration, used by every command.

:func:`load_logs` reads (or streams) the logs, :func:`calibrate` chooses, fits, assesses,
advises and aligns, :func:`judge` assesses an earlier calibration on a new log,
:func:`deviation_card` fits a 2-D compass's deviation card; each
returns what the next needs, and :class:`Result` carries the outcome to the CLI, the
report, the demo and the exports.
"""

from .calibrate import ADVICE_MIN_SAMPLES, POSE_COLUMNS, Result, calibrate, judge, poses_of
from .deviation import CardResult, deviation_card
from .load import STREAM_BYTES, Loaded, load_logs, streamable
from .settings import ALIGNMENTS, HEADING_REFERENCES, METHODS, SENSORS, EarthField, Settings

__all__ = [
    "Settings",
    "EarthField",
    "Result",
    "CardResult",
    "Loaded",
    "calibrate",
    "deviation_card",
    "judge",
    "load_logs",
    "streamable",
    "poses_of",
    "METHODS",
    "SENSORS",
    "ALIGNMENTS",
    "HEADING_REFERENCES",
    "POSE_COLUMNS",
    "STREAM_BYTES",
    "ADVICE_MIN_SAMPLES",
]
