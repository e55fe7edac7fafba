"""The bundled demo recording: the seed's experiment, simulated (see
:func:`rumbo.sim.simulator.seed_experiment` and ``tools/make_demo_data.py``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["demo_path", "DEMO_FILES"]

#: Bundled files: the free-hand sweep (the seed's second method) and the table positions
#: (its first method), each with accelerometer readings and the true attitude.
DEMO_FILES = {"sweep": "montevideo_sweep.csv", "table": "montevideo_table.csv"}


def demo_path(name: str = "sweep") -> Path:
    """Path of a bundled demo file: ``"sweep"`` or ``"table"``."""
    return Path(str(resources.files(__package__) / DEMO_FILES[name]))
