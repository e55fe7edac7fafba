"""Exceptions raised by rumbo.

Every error a user can cause derives from :class:`RumboError`. Its message is one
sentence that names what is wrong and what to do; the command line prints all of it
(:func:`whole_line`: never cut, wrapped only on a terminal) and exits with status 2.
A third-party parser's text embedded in such a message is cut (:func:`one_line`). What the data make doubtful without being an error
is a :class:`DataWarning` (a Python warning, printed by the command line as
``rumbo: warning: ...``).
"""

from __future__ import annotations

__all__ = [
    "whole_line",
    "one_line",
    "RumboError",
    "InputError",
    "DegenerateDataError",
    "NotAnEllipsoidError",
    "NotFittedError",
    "FileFormatError",
    "OutputError",
    "ImplausibleResultError",
    "MirrorImageError",
    "FieldStrengthError",
    "DataWarning",
]


class RumboError(Exception):
    """Base class of every error rumbo raises on purpose."""


class InputError(RumboError, ValueError):
    """An argument has the wrong shape, type or value (NaN, too few samples, ...)."""


class DegenerateDataError(InputError):
    """The samples cannot determine the requested model (a plane, a line, a point)."""


class NotAnEllipsoidError(DegenerateDataError):
    """The fitted quadric is not an ellipsoid (indefinite or degenerate shape matrix)."""


class NotFittedError(RumboError, ValueError, AttributeError):
    """A calibrator was used before ``fit`` (a ``ValueError`` and an ``AttributeError``,
    as in scikit-learn)."""


class FileFormatError(InputError):
    """A log or calibration file cannot be read: empty, binary, malformed, missing columns."""


class OutputError(RumboError, OSError):
    """An output file cannot be written safely (e.g. it would overwrite an input)."""


class ImplausibleResultError(InputError):
    """A fit finished but its result cannot be right (not finite, absurd axis ratio, ...);
    rumbo refuses it rather than return a wrong answer in silence."""


class MirrorImageError(ImplausibleResultError):
    """The soft-iron matrix has a negative determinant: it would mirror the sensor frame."""


class FieldStrengthError(ImplausibleResultError):
    """The fitted field strength is far outside the Earth's (wrong unit, or not the Earth's field)."""


class DataWarning(UserWarning):
    """Something in the data the user should check: an accelerometer that contradicts the
    declared body frame, gyroscope numbers that look like another unit, ..."""


def whole_line(error: BaseException | str) -> str:
    """``error``'s text on one printable line, whole: runs of whitespace made one space and
    control bytes escaped, never cut (rumbo's own messages end with their advice).

    Examples
    --------
    >>> print(whole_line(ValueError("tilt the board" + chr(10) + "  or align to known poses" + chr(7))))
    tilt the board or align to known poses\\x07
    """
    text = " ".join(str(error).split())
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def one_line(error: BaseException | str, limit: int = 300) -> str:
    """A third-party parser's text (pyulog's, pymavlink's, h5py's, Dask's ...) on one
    printable line, cut to ``limit`` characters: it may hold newlines, control bytes from the
    damaged file, or a dump of it. Not for rumbo's own messages (:func:`whole_line`).

    Examples
    --------
    >>> print(one_line(ValueError("bad format char in" + chr(10) + "message FMT" + chr(0))))
    bad format char in message FMT\\x00
    >>> len(one_line("x" * 1000))
    300
    """
    text = whole_line(error)
    return text if len(text) <= limit else text[: limit - 1] + "…"
