"""The one way from a log to a trusted calibration, and from a log to its orientation,
used by every command.

:func:`load_logs` reads (or streams) the logs, :func:`calibrate` chooses, fits, assesses,
advises and aligns, :func:`judge` assesses an earlier calibration on a new log,
:func:`orient` turns a log and its calibration into orientations (fused or per sample),
:func:`deviation_card` fits a 2-D compass's deviation card; each returns what the next
needs: :class:`Result` carries a calibration's outcome to the CLI, the report, the demo
and the exports, :class:`OrientationResult` a log's orientation.
"""

from .calibrate import calibrate, judge
from .deviation import CardResult, deviation_card
from .flight_log import POSE_COLUMNS
from .load import STREAM_BYTES, Loaded, load_logs, streamable
from .orient import MotionComparison, OrientationResult, OrientationSettings, compare_in_motion, orient
from .result import Result
from .settings import ALIGNMENTS, HEADING_REFERENCES, METHODS, SENSORS, EarthField, Settings
from .steps import ADVICE_MIN_SAMPLES, poses_of

__all__ = [
    "Settings",
    "EarthField",
    "Result",
    "CardResult",
    "Loaded",
    "OrientationSettings",
    "OrientationResult",
    "MotionComparison",
    "calibrate",
    "deviation_card",
    "judge",
    "orient",
    "compare_in_motion",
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
