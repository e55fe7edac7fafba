"""GPS week and milliseconds to UTC, at the leap seconds' boundaries (IERS Bulletin C)."""

from __future__ import annotations

import datetime

import pytest

from rumbo.io.gnss_time import LEAP_SECONDS, gps_minus_utc, gps_to_utc

UTC = datetime.timezone.utc
GPS_EPOCH = datetime.datetime(1980, 1, 6, tzinfo=UTC)


def _week_ms(gps_time: datetime.datetime) -> tuple[int, float]:
    week, rest = divmod(gps_time - GPS_EPOCH, datetime.timedelta(weeks=1))
    return week, rest / datetime.timedelta(milliseconds=1)


@pytest.mark.parametrize(
    ("utc", "offset"),
    [
        (datetime.datetime(2012, 3, 1, 12, 0, tzinfo=UTC), 15),  # before the leap second of 2012-06-30
        (datetime.datetime(2012, 6, 30, 23, 59, 59, tzinfo=UTC), 15),
        (datetime.datetime(2012, 7, 1, 0, 0, 0, tzinfo=UTC), 16),
        (datetime.datetime(2015, 6, 30, 23, 59, 59, tzinfo=UTC), 16),
        (datetime.datetime(2015, 7, 1, 0, 0, 0, tzinfo=UTC), 17),
        (datetime.datetime(2016, 12, 31, 23, 59, 59, tzinfo=UTC), 17),
        (datetime.datetime(2017, 1, 1, 0, 0, 0, tzinfo=UTC), 18),
        (datetime.datetime(2025, 6, 1, 8, 30, 15, 250_000, tzinfo=UTC), 18),
    ],
)
def test_utc_at_each_side_of_a_leap_second(utc, offset):
    # A receiver's GPS time at that UTC instant is UTC + offset (GPS has no leap seconds).
    week, milliseconds = _week_ms(utc + datetime.timedelta(seconds=offset))
    assert gps_to_utc(week, milliseconds) == utc
    assert gps_minus_utc(utc + datetime.timedelta(seconds=offset)) == offset


def test_the_table_is_the_iers_one():
    # 18 leap seconds since 1980 and the dates they took effect (UTC midnight, start of the day)
    assert LEAP_SECONDS[-1] == (datetime.date(2017, 1, 1), 18)
    assert [offset for _, offset in LEAP_SECONDS] == list(range(19))
    assert [day.month for day, _ in LEAP_SECONDS[1:]] == [7, 7, 7, 7, 1, 1, 1, 7, 7, 7, 1, 7, 1, 1, 1, 7, 7, 1]


@pytest.mark.parametrize(("week", "milliseconds"), [(0, 0.0), (-3, 10.0), (2000, -1.0), (2000, 7 * 86400e3), ("x", 0)])
def test_no_time_is_none(week, milliseconds):
    assert gps_to_utc(week, milliseconds) is None
