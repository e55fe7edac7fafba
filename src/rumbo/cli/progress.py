"""Progress bars for long commands: drawn on a terminal, silent otherwise.

A bar appears only when standard error is a terminal, ``--quiet`` (every command's:
:func:`rumbo.cli.commands.add_command`) is not given and tqdm
is installed (``pip install 'rumbo[progress]'``); progress is never required, so without
tqdm the commands simply run quietly.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """``bar(done, total, what)`` moves a tqdm bar; a no-op when disabled.

    ``unit`` names what ``done`` counts (``"B"``: bytes, shown scaled).

    Examples
    --------
    >>> import io
    >>> with ProgressBar("report", stream=io.StringIO()) as bar:  # not a terminal: silent
    ...     bar(1, 3, "figures")
    >>> bar.enabled
    False
    """

    def __init__(
        self, description: str, *, quiet: bool = False, stream: TextIO | None = None, unit: str = "step"
    ) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.description = description
        self._bar: Any = None
        self.enabled = not quiet and bool(getattr(self.stream, "isatty", lambda: False)())
        if self.enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                self.enabled = False
            else:
                scaled = unit == "B"  # bytes: shown as kB, MB, ...
                self._bar = tqdm(
                    total=None, desc=description, file=self.stream, leave=False, unit=unit, unit_scale=scaled,
                    unit_divisor=1024 if scaled else 1000,
                )  # fmt: skip

    def __call__(self, done: int, total: int, what: str) -> None:
        if self._bar is None:
            return
        if total and self._bar.total != total:
            self._bar.total = total
        self._bar.n = done
        self._bar.set_postfix_str(what, refresh=False)
        self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
