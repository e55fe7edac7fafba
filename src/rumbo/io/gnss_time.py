"""GPS time (week and milliseconds of the week) as UTC, with the leap seconds of the date.

GPS time started at 1980-01-06 00:00:00 UTC and has no leap seconds, so it runs ahead of
UTC by the leap seconds inserted since then: 15 s in the first half of 2012, 16 s from
2012-07-01, 17 s from 2015-07-01 and 18 s from 2017-01-01 (IERS Bulletin C; no leap
second has been announced since). :data:`LEAP_SECONDS` is that table; a date past its
last entry uses the last offset.
"""

from __future__ import annotations

import bisect
import datetime

__all__ = ["LEAP_SECONDS", "GPS_EPOCH", "gps_to_utc", "gps_minus_utc"]

#: The start of GPS time (UTC).
GPS_EPOCH = datetime.datetime(1980, 1, 6, tzinfo=datetime.timezone.utc)

#: (UTC date from which the offset holds, GPS − UTC in seconds), from IERS Bulletin C.
LEAP_SECONDS = (
    (datetime.date(1980, 1, 6), 0),
    (datetime.date(1981, 7, 1), 1),
    (datetime.date(1982, 7, 1), 2),
    (datetime.date(1983, 7, 1), 3),
    (datetime.date(1985, 7, 1), 4),
    (datetime.date(1988, 1, 1), 5),
    (datetime.date(1990, 1, 1), 6),
    (datetime.date(1991, 1, 1), 7),
    (datetime.date(1992, 7, 1), 8),
    (datetime.date(1993, 7, 1), 9),
    (datetime.date(1994, 7, 1), 10),
    (datetime.date(1996, 1, 1), 11),
    (datetime.date(1997, 7, 1), 12),
    (datetime.date(1999, 1, 1), 13),
    (datetime.date(2006, 1, 1), 14),
    (datetime.date(2009, 1, 1), 15),
    (datetime.date(2012, 7, 1), 16),
    (datetime.date(2015, 7, 1), 17),
    (datetime.date(2017, 1, 1), 18),
)

#: Each table entry's start on the GPS time scale (the UTC midnight plus the new offset).
_GPS_STARTS = [
    datetime.datetime.combine(day, datetime.time(), datetime.timezone.utc) + datetime.timedelta(seconds=offset)
    for day, offset in LEAP_SECONDS
]


def gps_minus_utc(gps_time: datetime.datetime) -> int:
    """GPS − UTC in seconds at ``gps_time`` (a GPS-scale time, timezone-aware).

    Examples
    --------
    >>> utc = datetime.timezone.utc
    >>> gps_minus_utc(datetime.datetime(2016, 12, 31, 23, 59, 59, tzinfo=utc))
    17
    >>> gps_minus_utc(datetime.datetime(2017, 1, 1, 0, 0, 18, tzinfo=utc))
    18
    """
    index = bisect.bisect_right(_GPS_STARTS, gps_time) - 1
    return LEAP_SECONDS[max(index, 0)][1]


def gps_to_utc(week: int, milliseconds: float) -> datetime.datetime | None:
    """UTC of GPS ``week`` (since 1980-01-06) and ``milliseconds`` of that week, or None
    when they are not a GPS time (negative, a week of 0, milliseconds past the week's end).

    Examples
    --------
    GPS week 1930 began at 2017-01-01 00:00:00 GPS time, before that date's leap second
    (at 00:00:18 GPS time): GPS was then 17 s ahead.

    >>> gps_to_utc(1930, 0.0).isoformat()
    '2016-12-31T23:59:43+00:00'
    >>> gps_to_utc(2000, 3_600_000.0).isoformat()
    '2018-05-06T00:59:42+00:00'
    """
    try:
        week, milliseconds = int(week), float(milliseconds)
    except (TypeError, ValueError, OverflowError):
        return None
    if week <= 0 or not 0.0 <= milliseconds < 7 * 86400 * 1000.0 or week > 10_000:
        return None
    gps_time = GPS_EPOCH + datetime.timedelta(weeks=week, milliseconds=milliseconds)
    return gps_time - datetime.timedelta(seconds=gps_minus_utc(gps_time))
