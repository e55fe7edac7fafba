"""Start-up cost (issue 14, item 9): what ``rumbo --version`` and a small ``rumbo fit`` import.

Timings are in ``benchmarks/startup.py`` (BENCHMARKS.md); these tests only check what is
imported, which is what the timings follow from.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from rumbo.cli import build_parser, command_of
from rumbo.cli.commands import COMMANDS
from rumbo.io import write_delimited


def _modules_after(code: str) -> dict[str, bool]:
    probe = (
        f"{code}\nimport json, sys\n"
        "print(json.dumps({name: name in sys.modules for name in ('numpy', 'scipy', 'pyarrow', 'matplotlib')}))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_command_line_imports_no_numpy_until_a_command_runs():
    assert _modules_after("import rumbo.cli") == dict.fromkeys(("numpy", "scipy", "pyarrow", "matplotlib"), False)
    version = "import contextlib, io, rumbo.cli\nwith contextlib.suppress(SystemExit), contextlib.redirect_stdout(io.StringIO()):\n    rumbo.cli.main(['--version'])"
    assert not _modules_after(version)["numpy"]


def test_a_plain_fit_imports_no_scipy(tmp_path):
    x = np.random.default_rng(3).normal(size=(300, 3))
    x = 200.0 * x / np.linalg.norm(x, axis=1, keepdims=True) + [30.0, -12.0, 4.0]
    path = tmp_path / "log.csv"
    write_delimited(path, {"mx": x[:, 0], "my": x[:, 1], "mz": x[:, 2]})
    fit = f"import contextlib, io, rumbo.cli\nwith contextlib.redirect_stdout(io.StringIO()):\n    assert rumbo.cli.main(['fit', {str(path)!r}]) == 0"
    found = _modules_after(fit)
    assert found["numpy"] and not found["scipy"] and not found["pyarrow"] and not found["matplotlib"]


def test_every_command_is_listed_and_registers_under_its_name():
    assert command_of(["report", "--strict", "log.csv"]) == "report"
    assert command_of(["-h"]) is None and command_of(["nosuch"]) is None
    parser = build_parser()  # every command in full
    choices = parser._subparsers._group_actions[0].choices
    assert list(choices) == list(COMMANDS)
    for name in COMMANDS:
        assert build_parser(name)._subparsers._group_actions[0].choices[name].get_default("run") is not None


def test_the_export_command_names_every_exporter():
    from rumbo.cli.export import _CARD_FORMATS, _FORMATS
    from rumbo.export import EXPORTERS
    from rumbo.export.deviation_card import CARD_EXPORTERS

    assert _FORMATS == tuple(EXPORTERS)  # named in the command so that its parser imports no exporter
    assert _CARD_FORMATS == tuple(CARD_EXPORTERS)
