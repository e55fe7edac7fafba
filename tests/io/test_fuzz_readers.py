"""Fuzzing of every reader (text/CSV, Mongoose, uQuad, ULog, DataFlash .bin/.log, HDF5,
ROS 2 MCAP, MATLAB v5 and v7.3) through ``rumbo.io.read_log`` and ``rumbo fit``.

Inputs are small valid logs of each format (``fuzz_corpus.build_seeds``) damaged by
``fuzz_corpus.mutate`` — truncated, bit-flipped, spliced, overwritten with special values,
extended with random bytes, so most still start with their format's magic header — plus
random bytes after each magic header, wrong topics and compass instances, and the format
given or left to detection.

Properties: ``read_log`` returns a SensorLog with finite (N, 3) magnetometer samples, or
raises a RumboError whose message is one line; nothing else escapes, and no read runs
past the time limit of :mod:`rumbo.io.bounded` (lowered here to keep a looping parser
from costing CI seconds). ``rumbo fit`` exits 0 with its output written, or 2 with one
``rumbo: error:`` line and no output file.

Hypothesis settings are deterministic (``derandomize``, no database). Each example checks
a batch of damaged files drawn from a seeded generator, since the binary parsers cost
1–3 ms per file. By default each reader gets 250 files, ``rumbo fit`` 40 per format and
each line parser 10⁴ lines (about 10 s in all); ``make fuzz`` (``RUMBO_FUZZ_CASES=10000``)
runs 10⁴ of each (times in docs/robustness.md).
"""

from __future__ import annotations

import random
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rumbo.io.bounded
from rumbo.errors import FileFormatError, RumboError
from rumbo.io import SensorLog, read_log
from rumbo.io.formats.mongoose import parse_mongoose_line
from rumbo.io.formats.uquad import parse_uquad_line

from support.fuzz_corpus import SUFFIXES, build_seeds, legacy_dataflash_seed, mutate
from support.fuzz_support import FAST, cases, check_signals_shape, run_fit

#: Damaged files per reader, and ``rumbo fit`` runs per format (``make fuzz``: 10⁴ each).
FILE_CASES = cases(250)
CLI_CASES = cases(40)
LINE_CASES = cases(10_000)
BATCH = 25
#: The time limit in these tests: a healthy seed is read in under 30 ms here.
LIMIT_SECONDS = 0.5

SEEDS = build_seeds()
FORMAT_OF = {"dataflash-text": "dataflash", "matlab-v73": "matlab"}
MAGIC = {
    "ulog": b"ULog\x01\x12\x35\x01",
    "dataflash": b"\xa3\x95\x80",
    "dataflash-text": b"FMT, ",
    "hdf5": b"\x89HDF\r\n\x1a\n",
    "ros2": b"\x89MCAP0\r\n",
    "mongoose": b"!ANG:",
    "uquad": b"A\t",
    "csv": b"mx,my,mz\n",
    "matlab": b"MATLAB 5.0 MAT-file, Platform: GLNXA64".ljust(116) + bytes(8) + b"\x00\x01IM",
    "matlab-v73": b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(116) + bytes(8) + b"\x00\x02IM",
}
TOPICS = ["sensor_mag", "vehicle_magnetometer", "/imu/mag", "/nope", ""]


@pytest.fixture(autouse=True)
def short_time_limit(monkeypatch):
    monkeypatch.setattr(rumbo.io.bounded, "BASE_SECONDS", LIMIT_SECONDS)


def damaged(name: str, rng: random.Random) -> bytes:
    if rng.random() < 0.15:
        return MAGIC[name] + bytes(rng.randrange(256) for _ in range(rng.randrange(200)))
    return mutate(SEEDS[name], rng)


def reading_options(name: str, rng: random.Random) -> dict:
    options: dict = {"format": FORMAT_OF.get(name, name) if rng.random() < 0.7 else None}
    if name in ("ulog", "ros2") and rng.random() < 0.1:
        options["topic"] = rng.choice(TOPICS)
    if name.startswith(("ulog", "dataflash")) and rng.random() < 0.1:
        options["instance"] = rng.choice([0, 1, 2, -1, 99])
    return options


def check_read(path: Path, options: dict) -> None:
    start = time.monotonic()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # numpy's would reach the user's terminal
            log = read_log(path, **options)
    except RumboError as exc:
        assert str(exc) and "\n" not in str(exc), str(exc)
    else:
        assert isinstance(log, SensorLog)
        assert log.magnetometer.ndim == 2 and log.magnetometer.shape[1] == 3
        assert np.isfinite(log.magnetometer).all()
        check_signals_shape(log)
    # Bounded: the limit plus the slack of one parser step (not a speed assertion).
    assert time.monotonic() - start < LIMIT_SECONDS + 5.0


#: The signals each seed carries besides the magnetometer (what the damage reaches into).
SEED_SIGNALS = {
    "ulog": {"accelerometer", "gyroscope", "attitude", "position", "current", "throttle"},
    "dataflash": {"accelerometer", "gyroscope", "attitude", "position", "current", "throttle"},
    "dataflash-text": {"accelerometer", "gyroscope", "attitude", "position", "current", "throttle"},
    "ros2": {"accelerometer", "gyroscope", "attitude", "position", "current"},
    "hdf5": {"accelerometer", "gyroscope", "attitude"},
    "uquad": {"accelerometer", "gyroscope"},
    "matlab": {"accelerometer", "gyroscope"},
    "matlab-v73": {"accelerometer", "gyroscope"},
}


@pytest.mark.parametrize("name", sorted(SEEDS))
def test_every_seed_is_readable(name, tmp_path):
    """The corpus is valid to begin with, so the damage is what the fuzzers test."""
    path = tmp_path / f"seed{SUFFIXES[name]}"
    path.write_bytes(SEEDS[name])
    log = read_log(path)
    assert log.magnetometer.shape == (12, 3)
    present = {field for field in SEED_SIGNALS.get(name, ()) if getattr(log, field) is not None}
    assert present == SEED_SIGNALS.get(name, set()), log.notes
    check_signals_shape(log)


@pytest.mark.parametrize("name", sorted(SEEDS))
def test_reader_on_damaged_files(name, tmp_path):
    path = tmp_path / f"log{SUFFIXES[name]}"

    @settings(max_examples=max(1, FILE_CASES // BATCH), **FAST)
    @given(st.integers(0, 2**32 - 1))
    def batch(seed):
        rng = random.Random(seed)
        for _ in range(BATCH):
            path.write_bytes(damaged(name, rng))
            check_read(path, reading_options(name, rng))

    batch()


LINE_PARSERS = {"mongoose": parse_mongoose_line, "uquad": parse_uquad_line}


@pytest.mark.parametrize("name", sorted(LINE_PARSERS))
def test_line_parser_on_damaged_lines(name):
    """10⁴ damaged lines: a Sample of three numbers or ValueError (the line is skipped)."""
    parse = LINE_PARSERS[name]
    lines = SEEDS[name].decode().splitlines()

    @settings(max_examples=LINE_CASES // 100, **FAST)
    @given(st.integers(0, 2**32 - 1))
    def batch(seed):
        rng = random.Random(seed)
        for _ in range(100):
            line = mutate(rng.choice(lines).encode(), rng, keep_header=0).decode("utf-8", "replace")
            try:
                sample = parse(line)
            except ValueError:
                continue
            assert len(sample.magnetometer) == 3

    batch()


@pytest.mark.parametrize("name", sorted(SEEDS))
def test_fit_on_damaged_files(name, tmp_path):
    @settings(max_examples=max(1, CLI_CASES // 10), **FAST)
    @given(st.integers(0, 2**32 - 1))
    def batch(seed):
        rng = random.Random(seed)
        for _ in range(10):
            options = rng.choice([[], ["--robust"], ["--method", "sphere"], ["--units", "uT", "--fix-radius", "23uT"]])
            if name in ("ulog", "ros2") and rng.random() < 0.2:
                options = [*options, "--topic", rng.choice(TOPICS)]
            run_fit(tmp_path, damaged(name, rng), options, SUFFIXES[name])

    batch()


def test_a_looping_parser_is_stopped(tmp_path):
    """A DataFlash file fuzzing found (the seed of the time with 47 of its own bytes spliced
    into the IMU format's length field) on which pymavlink never returns: the read stops at
    the limit."""
    legacy_dataflash_seed(tmp_path / "legacy.bin")
    seed = (tmp_path / "legacy.bin").read_bytes()
    path = tmp_path / "loops.bin"
    path.write_bytes(seed[:271] + seed[491:538] + seed[271:])
    with pytest.raises(FileFormatError, match="did not finish within"):
        read_log(path)


def test_time_limit_leaves_no_alarm_behind(tmp_path):
    import signal

    path = tmp_path / "log.csv"
    path.write_bytes(SEEDS["csv"])
    read_log(path)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert signal.getsignal(signal.SIGALRM) in (signal.SIG_DFL, None, signal.default_int_handler)


def test_a_text_field_where_a_number_belongs_is_a_note(tmp_path):
    """Found by ``make fuzz``: one byte of the IMU format turned AccZ's 'f' (float) into 'n'
    (a 4-character string), which pymavlink reads as text; it raised ValueError in numpy.
    The compass is still read; the IMU's signals are left out with a note."""
    seed = SEEDS["dataflash"]
    path = tmp_path / "text-field.bin"
    path.write_bytes(seed.replace(b"QBffffffIIfBBHH", b"QBfffffnIIfBBHH"))
    log = read_log(path)
    assert log.accelerometer is None and log.gyroscope is None and len(log) == 12
    assert any("IMU fields that should be numbers are not" in note for note in log.notes)
