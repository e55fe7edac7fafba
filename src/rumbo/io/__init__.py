"""Reading logs and writing outputs. Every reader returns a :class:`SensorLog`."""

from .delimited import format_delimited, read_delimited, write_delimited
from .log import SensorLog

__all__ = ["SensorLog", "read_delimited", "format_delimited", "write_delimited", "read_log"]


def read_log(path, columns=None, **options) -> SensorLog:
    """Read a log of raw samples, choosing the reader from the file name.

    Only delimited text (CSV, TSV, whitespace) is read today; every reader returns the
    same :class:`SensorLog`.
    """
    return read_delimited(path, columns, **options)
