"""The live app's engine, apart from the web: a source feeding a session, and the refits.

A :class:`Controller` runs two threads: the source's (samples into the
:class:`~rumbo.live.session.Session`, hence into its CSV) and the refit loop (at least
every :data:`REFIT_S` while samples arrive: :func:`rumbo.live.livefit.refit`, and the
alignment status with an accelerometer). The web server only reads its state and calls
its actions: save, export, send to the board, stop, reset.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Sequence
from typing import Any

from ..assess.coverage import DEFAULT_CELLS, SphereCells
from ..errors import InputError, RumboError, whole_line
from ..export import EXPORTERS
from ..export.nxp import motioncal_packet
from ..fit.select import MethodChoice
from ..pipeline import Settings
from .livefit import ADVICE_EVERY_S, ALIGN_EVERY_S, align, fit_message, refit
from .saving import Saved, export_calibration, fit_command, reading_options, save_calibration
from .session import Session
from .sources import SerialSource, Source

__all__ = ["Controller", "REFIT_S"]

#: Time between two refits while samples arrive, in seconds (at least twice a second; longer
#: only when a refit itself takes longer).
REFIT_S = 0.5


class Controller:
    """A source, a session and the live fit (see the module notes).

    Parameters
    ----------
    session : Session
    source : Source
    settings : Settings
        What ``rumbo fit`` would be asked (``fit_arguments``: the same, as its options).
    fit_arguments : sequence of str
        The ``rumbo fit`` options equal to ``settings``, for the command the page shows.
    refit_s : float
        Longest time between refits.
    """

    def __init__(
        self,
        session: Session,
        source: Source,
        settings: Settings,
        fit_arguments: Sequence[str] = (),
        *,
        refit_s: float = REFIT_S,
    ) -> None:
        settings.check()
        self.session, self.source, self.settings = session, source, settings
        self.fit_arguments = list(fit_arguments)
        self.refit_s = float(refit_s)
        self.cells = SphereCells(DEFAULT_CELLS)
        self.fit: dict[str, Any] = {"type": "fit", "count": 0, "error": "waiting for samples", "segment": 1}
        self.fit_version = 0
        self.alignment: dict[str, Any] | None = None
        self.saved: Saved | None = None
        self.files: dict[str, Any] = {}  # name → path, of what this session wrote (the only downloads)
        self.log: deque[str] = deque(maxlen=20)
        self.started = time.monotonic()
        self._arrivals: deque[tuple[float, int]] = deque(maxlen=64)
        self._stop = threading.Event()
        self._source_stop = threading.Event()
        self._source_thread: threading.Thread | None = None
        self._refit_thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self._aligned_at = -ALIGN_EVERY_S
        self._advice: tuple[int, float, MethodChoice | None] = (0, -ADVICE_EVERY_S, None)  # segment, when, what

    # ---- threads -------------------------------------------------------------------------------
    def start(self) -> Controller:
        """Start the source and the refit loop; returns ``self``."""
        self._start_source()
        self._refit_thread = threading.Thread(target=self._refit_loop, name="rumbo-live-refit", daemon=True)
        self._refit_thread.start()
        return self

    def _start_source(self) -> None:
        self._source_stop = threading.Event()
        stop, source = self._source_stop, self.source

        def pump() -> None:
            try:
                source.run(self.session.add, stop)
            except RumboError as exc:
                source.state, source.message = "failed", whole_line(exc)
            except Exception as exc:  # a bug must not kill the page silently: say it there
                source.state, source.message = "failed", f"internal error: {type(exc).__name__}: {exc}"

        self._source_thread = threading.Thread(target=pump, name="rumbo-live-source", daemon=True)
        self._source_thread.start()

    def _stop_source(self) -> None:
        self._source_stop.set()
        if self._source_thread is not None:
            self._source_thread.join(timeout=5.0)

    def _refit_loop(self) -> None:
        fitted = (0, 0)  # (segment, count) of the last refit
        due = time.monotonic()
        while not self._stop.wait(max(0.0, due - time.monotonic())):
            due = time.monotonic() + self.refit_s  # a refit starts every refit_s (or as soon as the last ends)
            session = self.session
            with session.lock:
                now = (session.segment, session.count)
                self._arrivals.append((time.monotonic(), session.count))
            if now == fitted:
                continue
            fitted = now
            try:
                self._refit()
            except Exception as exc:  # shown on the page rather than lost in a thread
                self.fit = {**self.fit, "error": f"internal error: {type(exc).__name__}: {exc}"}
                self.fit_version += 1

    def _refit(self) -> None:
        snapshot = self.session.snapshot()
        segment, advised_at, advice = self._advice
        weigh = segment != snapshot.segment or time.monotonic() - advised_at >= ADVICE_EVERY_S
        fit = refit(snapshot, self.settings, True if weigh else advice or False)
        if weigh and fit.result is not None:
            trust = fit.result.quality.trust
            self._advice = (snapshot.segment, time.monotonic(), None if trust is None else trust.safer_method)
        message = fit_message(fit)
        if self.settings.align == "gravity":
            alignment = None if fit.result is None else fit.result.alignment
            if alignment is not None:
                self.alignment = {"ok": True, "message": "aligned by --align gravity", **alignment.to_dict()}
        elif snapshot.log.accelerometer is not None and fit.result is not None:
            if time.monotonic() - self._aligned_at >= ALIGN_EVERY_S:
                self._aligned_at = time.monotonic()
                self.alignment = align(snapshot, self.settings)
        message["alignment"] = self.alignment
        self.fit = message
        self.fit_version += 1

    def close(self) -> None:
        """Stop everything and close the CSV."""
        self._stop.set()
        self._stop_source()
        if self._refit_thread is not None:
            self._refit_thread.join(timeout=10.0)
        self.session.close()

    # ---- what the page reads -------------------------------------------------------------------
    @property
    def rate_hz(self) -> float:
        """Samples per second over the last few seconds."""
        if len(self._arrivals) < 2:
            return 0.0
        (t0, n0), (t1, n1) = self._arrivals[max(0, len(self._arrivals) - 8)], self._arrivals[-1]
        return (n1 - n0) / (t1 - t0) if t1 > t0 else 0.0

    def status(self) -> dict[str, Any]:
        """The source's state, the counts and the session's files."""
        session = self.session
        return {
            "type": "status",
            "source": self.source.status,
            "count": session.count,
            "rejected": session.rejected,
            "segment": session.segment,
            "csv": str(session.csv_path),
            "rate_hz": round(self.rate_hz, 1),
            "elapsed_s": round(time.monotonic() - self.started, 1),
            "files": sorted(self.files),
            "log": list(self.log),
            "saved": None if self.saved is None else self._saved_view(self.saved),
        }

    def hello(self) -> dict[str, Any]:
        """What does not change within a run: the cells' geometry, the exports, the units."""
        return {
            "type": "hello",
            "cells": {"boundaries": self.cells.boundaries.tolist(), "counts": list(self.cells.counts)},
            "exports": [name for name in EXPORTERS if name != "json"],
            "units": list(self.session.units),
            "folder": str(self.session.folder),
            "can_send": isinstance(self.source, SerialSource) and self.source.line_format == "motioncal",
            "description": self.source.description,
            "command": fit_command(self.session.csv_path, self.fit_arguments, reading_options(self.session)),
        }

    def _saved_view(self, saved: Saved) -> dict[str, Any]:
        return {
            "file": saved.path.name,
            "command": saved.command,
            "rows": saved.rows,
            "verdict": saved.result.verdict,
        }

    # ---- actions -------------------------------------------------------------------------------
    def _note(self, text: str) -> None:
        self.log.append(f"{time.strftime('%H:%M:%S')} {text}")

    def save(self, *, aligned: bool = False) -> dict[str, Any]:
        """Save the calibration of the segment's CSV as it is now (:func:`~rumbo.live.saving.save_calibration`)."""
        with self._lock:
            saved = save_calibration(self.session, self.settings, self.fit_arguments, aligned=aligned)
            self.saved = saved
            self.files[saved.path.name] = saved.path
            self._note(f"saved {saved.path.name} ({saved.rows} samples, {saved.result.verdict})")
            return {"ok": True, **self._saved_view(saved), "document": saved.document}

    def export(self, format: str) -> dict[str, Any]:
        """Write the saved calibration (saving first if needed) in ``format``."""
        if format not in EXPORTERS:
            raise InputError(f"unknown export format {format!r}; use one of {', '.join(EXPORTERS)}")
        if self.saved is None or self.saved.path.name.split("-calibration")[0] != self.session.stem:
            self.save()
        with self._lock:
            path, text = export_calibration(self.session, self.saved, format)
            self.files[path.name] = path
            self._note(f"exported {path.name}")
            return {"ok": True, "file": path.name, "text": text}

    def send(self) -> dict[str, Any]:
        """Send the saved calibration to the board as MotionCal's packet (MotionCal's "send")."""
        if not isinstance(self.source, SerialSource):
            raise InputError("sending to the board needs a serial source (rumbo live --port ... --format motioncal)")
        if self.saved is None or self.saved.path.name.split("-calibration")[0] != self.session.stem:
            self.save()
        packet = motioncal_packet(self.saved.result.calibration)
        self.source.send(packet)
        self._note(f"sent the calibration to {self.source.port} ({len(packet)} bytes)")
        return {"ok": True, "bytes": len(packet)}

    def stop(self) -> dict[str, Any]:
        """Stop the source (the session's CSV stays open for saving)."""
        self._stop_source()
        self._note("stopped the source")
        return {"ok": True}

    def reset(self) -> dict[str, Any]:
        """Keep this segment's CSV and start afresh: a new segment and the source from its start."""
        self._stop_source()
        self.source = self.source.fresh()
        path = self.session.reset()
        self.alignment, self._aligned_at = None, -ALIGN_EVERY_S
        self.fit = {"type": "fit", "count": 0, "error": "waiting for samples", "segment": self.session.segment}
        self.fit_version += 1
        self._note(f"reset: recording to {path.name}")
        self._start_source()
        return {"ok": True, "csv": str(path)}
