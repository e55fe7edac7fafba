"""Where a live session's samples come from: a board's serial port, a log replayed in real
time, or the simulator's hand tumble.

A source's :meth:`~Source.run` delivers batches of ``(t, Sample)`` to a callback from its
own thread until it ends or ``stop`` is set, and returns how it ended. Its ``status``
(a small dict) says what it is doing, for the page.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._optional import require
from ..errors import InputError
from ..io import SensorLog
from ..io.capture import LINE_FORMATS, LINE_UNITS
from ..io.lines import Sample
from .session import TimedSample

__all__ = ["Source", "SerialSource", "ReplaySource", "SimulatedSource", "Deliver", "TICK_S"]

#: A batch of samples to the session; returns how many it kept.
Deliver = Callable[[Sequence[TimedSample]], int]
#: How often a timed source hands over what is due, in seconds.
TICK_S = 0.05


class Source:
    """The common part of the sources: a status, and ``run`` in a thread."""

    #: Units (magnetometer, accelerometer) of the samples it gives.
    units: tuple[str, str] = ("counts", "counts")
    #: What it is, in words.
    description = "source"

    def __init__(self) -> None:
        self.state = "starting"
        self.message = ""
        self.delivered = 0
        self.parse_errors = 0

    @property
    def status(self) -> dict[str, Any]:
        """``state`` (``starting``, ``streaming``, ``waiting``, ``ended``, ``stopped``), a message, counts."""
        return {
            "state": self.state,
            "message": self.message,
            "delivered": self.delivered,
            "parse_errors": self.parse_errors,
            "description": self.description,
        }

    def run(self, deliver: Deliver, stop: threading.Event) -> str:  # pragma: no cover - abstract
        raise NotImplementedError

    def fresh(self) -> Source:
        """The same source from its beginning (for a reset)."""
        return self


class _Timed(Source):
    """A source of samples with times, handed over when their time (divided by ``speed``) is due."""

    def __init__(self, speed: float) -> None:
        super().__init__()
        if not (np.isfinite(speed) and speed > 0):
            raise InputError(f"--speed must be a positive number; got {speed}")
        self.speed = float(speed)

    def blocks(self) -> Any:  # pragma: no cover - abstract
        """Successive (times, samples) blocks, times in seconds from the start, increasing."""
        raise NotImplementedError

    def run(self, deliver: Deliver, stop: threading.Event) -> str:
        self.state = "streaming"
        start = time.monotonic()
        for times, samples in self.blocks():
            sent = 0
            while sent < len(samples):
                if stop.is_set():
                    self.state = "stopped"
                    return self.state
                due = (time.monotonic() - start) * self.speed
                upto = int(np.searchsorted(times, due, side="right"))
                if upto > sent:
                    deliver(list(zip(times[sent:upto].tolist(), samples[sent:upto])))
                    self.delivered += upto - sent
                    sent = upto
                if sent < len(samples):
                    stop.wait(min(TICK_S, max(0.0, (times[sent] - due) / self.speed)))
        self.state = "ended"
        self.message = self.message or "the stream ended"
        return self.state


def _samples_of(log: SensorLog) -> list[Sample]:
    acc = log.accelerometer
    return [
        Sample(tuple(log.magnetometer[i]), None if acc is None else tuple(acc[i]))  # type: ignore[arg-type]
        for i in range(len(log))
    ]


class ReplaySource(_Timed):
    """A log (any format :func:`rumbo.io.read_log` reads) replayed at its own pace times ``speed``.

    Rows without a time column come at ``rate_hz``.
    """

    def __init__(self, log: SensorLog, *, speed: float = 1.0, rate_hz: float = 50.0) -> None:
        super().__init__(speed)
        self.log = log
        self.rate_hz = float(rate_hz)
        self.units = (log.magnetometer_units, log.accelerometer_units)
        self.description = f"replay of {log.source} at {speed:g}×"

    def blocks(self) -> Any:
        n = len(self.log)
        if self.log.time is not None and np.all(np.diff(self.log.time) >= 0):
            times = np.asarray(self.log.time, dtype=float) - float(self.log.time[0])
        else:
            times = np.arange(n) / self.rate_hz
        self.message = f"replaying {n} samples"
        yield times, _samples_of(self.log)
        self.message = f"replayed all {n} samples"

    def fresh(self) -> ReplaySource:
        return ReplaySource(self.log, speed=self.speed, rate_hz=self.rate_hz)


class SimulatedSource(_Timed):
    """The simulator's hand tumble (:func:`rumbo.sim.simulate_recording`) in real time.

    The seed's HMC5883 on a Mongoose board (:data:`rumbo.sim.SEED_MAGNETOMETER`, counts)
    with an accelerometer, turned by hand: a smooth tumble (``attitude="tumble"``) in
    blocks of a few seconds, each followed by a short pause held still (which a
    gravity alignment needs), continuing from where the last block ended.
    """

    #: Seconds of tumbling between pauses, and of each pause.
    TURN_S = 3.0
    PAUSE_S = 0.6

    def __init__(
        self,
        *,
        rate_hz: float = 100.0,
        speed: float = 1.0,
        seed: int = 0,
        duration_s: float | None = None,
    ) -> None:
        super().__init__(speed)
        if not (np.isfinite(rate_hz) and rate_hz > 0):
            raise InputError(f"--rate must be a positive number of samples per second; got {rate_hz}")
        if duration_s is not None and not duration_s > 0:
            raise InputError(f"--duration must be positive; got {duration_s}")
        self.rate_hz = float(rate_hz)
        self.seed = int(seed)
        self.duration_s = duration_s
        self.description = f"simulated hand tumble at {rate_hz:g} Hz ({speed:g}× real time)"

    def blocks(self) -> Any:
        from scipy.spatial.transform import Rotation

        from ..sim import SEED_MAGNETOMETER, Accelerometer, simulate_recording

        rng = np.random.default_rng(self.seed)
        accelerometer = Accelerometer(noise=0.004, gravity=1.0)
        turn, pause = int(self.TURN_S * self.rate_hz), int(self.PAUSE_S * self.rate_hz)
        attitude = Rotation.identity()
        done, block = 0, 0
        total = None if self.duration_s is None else int(self.duration_s * self.rate_hz)
        self.message = "tumbling the simulated board by hand"
        while total is None or done < total:
            moving = simulate_recording(
                SEED_MAGNETOMETER, n=turn, attitude="tumble", rate_hz=self.rate_hz, seed=int(rng.integers(2**31))
            ).attitude
            path = attitude * moving
            held = Rotation.concatenate([path, Rotation.concatenate([path[-1]] * pause)])
            attitude = path[-1]
            recording = simulate_recording(
                SEED_MAGNETOMETER,
                attitude=held,
                accelerometer=accelerometer,
                rate_hz=self.rate_hz,
                seed=int(rng.integers(2**31)),
            )
            n = len(recording.magnetometer) if total is None else min(len(recording.magnetometer), total - done)
            times = (done + np.arange(n)) / self.rate_hz
            samples = [
                Sample(tuple(recording.magnetometer[i]), tuple(recording.accelerometer[i]))  # type: ignore[arg-type]
                for i in range(n)
            ]
            yield times, samples
            done += n
            block += 1
        self.message = f"simulated {done} samples ({done / self.rate_hz:.0f} s)"

    def fresh(self) -> SimulatedSource:
        return SimulatedSource(rate_hz=self.rate_hz, speed=self.speed, seed=self.seed + 1, duration_s=self.duration_s)


class SerialSource(Source):
    """A board's serial port, one sample per line in a :data:`rumbo.io.capture.LINE_FORMATS` format.

    Times are the host's clock from the first byte. When the port disconnects (the board
    unplugged) the source waits and reopens it, and the session continues. ``send``
    writes bytes to the board (MotionCal's calibration packet).
    """

    #: Seconds between attempts to reopen a lost port.
    RETRY_S = 1.0

    def __init__(self, port: str, *, line_format: str = "mongoose", baud: int = 115200) -> None:
        super().__init__()
        self.serial = require("serial", "serial", "live calibration from a serial port (rumbo live --port)")
        if line_format not in LINE_FORMATS:
            raise InputError(f"unknown line format {line_format!r}; use one of {', '.join(LINE_FORMATS)}")
        if baud <= 0:
            raise InputError(f"baud rate must be positive; got {baud}")
        self.port, self.line_format, self.baud = port, line_format, int(baud)
        self.units = LINE_UNITS.get(line_format, ("counts", "counts"))
        self.description = f"{line_format} lines from {port} at {baud} baud"
        self.connection: Any = None
        self._write_lock = threading.Lock()
        self.connection = self._open()  # a wrong port name fails at once, not in the thread

    def _open(self) -> Any:
        try:
            return self.serial.Serial(self.port, self.baud, timeout=0.05)
        except (self.serial.SerialException, OSError, ValueError) as exc:
            raise InputError(
                f"cannot open serial port {self.port}: {exc}; check the port name and that nothing else uses it"
            ) from None

    def run(self, deliver: Deliver, stop: threading.Event) -> str:
        parse = LINE_FORMATS[self.line_format]
        start: float | None = None
        pending = b""
        while not stop.is_set():
            if self.connection is None:
                self.state, self.message = "waiting", f"{self.port} disconnected: waiting for the board"
                try:
                    self.connection = self._open()
                except InputError:
                    stop.wait(self.RETRY_S)
                    continue
                pending = b""
            self.state = "streaming"
            try:
                chunk = self.connection.read(max(1, self.connection.in_waiting))
            except (self.serial.SerialException, OSError, TypeError):
                self._close()
                continue
            if not chunk:
                continue
            now = time.monotonic()
            start = now if start is None else start
            *complete, pending = (pending + chunk).split(b"\n")
            batch: list[TimedSample] = []
            for raw in complete:
                text = raw.strip()
                if not text:
                    continue
                try:
                    batch.append((now - start, parse(text.decode("ascii"))))
                except (UnicodeDecodeError, ValueError):
                    self.parse_errors += 1
            if len(pending) > 4096:  # no newline in a long run of bytes: noise, not a line
                self.parse_errors += 1
                pending = b""
            if batch:
                self.delivered += deliver(batch)
                self.message = f"reading {self.port}"
        self._close()
        self.state = "stopped"
        return self.state

    def _close(self) -> None:
        with self._write_lock:
            if self.connection is not None:
                try:
                    self.connection.close()
                except Exception:  # a vanished device may fail to close; it is gone either way
                    pass
                self.connection = None

    def send(self, data: bytes) -> None:
        """Write ``data`` to the board."""
        with self._write_lock:
            if self.connection is None:
                raise InputError(f"{self.port} is not connected; plug the board in and try again")
            try:
                self.connection.write(data)
                self.connection.flush()
            except (self.serial.SerialException, OSError) as exc:
                raise InputError(f"cannot write to {self.port}: {exc}") from None

    def fresh(self) -> SerialSource:
        self._close()
        return SerialSource(self.port, line_format=self.line_format, baud=self.baud)
