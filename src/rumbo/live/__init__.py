"""Live calibration in the browser (``rumbo live``; ``pip install 'rumbo[live]'``).

A source (:mod:`rumbo.live.sources`: a board's serial port, a log replayed in real time,
the simulator's hand tumble) feeds a :class:`~rumbo.live.session.Session`, which writes
every sample to the session's CSV as it arrives and accumulates their moments; the
:class:`~rumbo.live.controller.Controller` refits them through the pipeline at least twice
a second (:mod:`rumbo.live.livefit`) and says which way to turn next
(:mod:`rumbo.live.guidance`); :mod:`rumbo.live.server` serves the page (``static/``, with
three.js inside the package) and its WebSocket stream; "save" and the exports
(:mod:`rumbo.live.saving`) write into the session folder only, and "save" gives what
``rumbo fit`` gives on the session's CSV.
"""

from __future__ import annotations

from .controller import Controller
from .session import Session

__all__ = ["Controller", "Session"]
