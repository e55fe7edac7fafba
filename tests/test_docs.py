"""Every page of the documentation (README.md and docs/*.md) as a user reads it: its Python
examples run, its ``$ rumbo ...`` command lines are ones rumbo accepts, and its links lead
somewhere."""

from __future__ import annotations

import contextlib
import doctest
import io
import re
import shlex
from pathlib import Path

import pytest

from rumbo.cli import build_parser, command_of

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
IDS = [str(page.relative_to(ROOT)) for page in PAGES]
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def command_lines(text: str) -> list[str]:
    """The ``$ rumbo ...`` lines of a page, continuation lines joined and comments dropped.

    Examples
    --------
    >>> command_lines("$ rumbo fit a.csv \\\\\\n    -o b.json   # the fit\\n$ ls")
    ['rumbo fit a.csv -o b.json']
    """
    found, lines = [], iter(text.splitlines())
    for line in lines:
        if not line.startswith("$ rumbo "):
            continue
        command = line[2:]
        while command.rstrip().endswith("\\"):
            command = command.rstrip()[:-1] + " " + next(lines).strip()
        found.append(" ".join(shlex.split(command, comments=True)))
    return found


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_the_pages_python_examples_run(page):
    text = page.read_text()
    if ">>>" not in text:
        pytest.skip(f"{page.name} has no Python examples")
    if "pyproj" in text or page.name == "heading.md":
        pytest.importorskip("pyproj")
    result = doctest.testfile(
        str(page), module_relative=False, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS
    )
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_the_pages_command_lines_are_accepted(page):
    lines = command_lines(page.read_text())
    if not lines:
        pytest.skip(f"{page.name} shows no rumbo command")
    refused = []
    for line in lines:
        words = shlex.split(line)[1:]
        errors = io.StringIO()
        try:
            with contextlib.redirect_stderr(errors):
                build_parser(command_of(words) or "").parse_args(words)
        except SystemExit:
            refused.append(f"{line}\n    {errors.getvalue().strip().splitlines()[-1]}")
    assert not refused, "\n".join(refused)


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_the_pages_links_lead_somewhere(page):
    broken = [
        target
        for target in LINK.findall(page.read_text())
        if "://" not in target and not target.startswith("mailto:") and not (page.parent / target).exists()
    ]
    assert not broken, f"{page.name} links to missing files: {broken}"


def test_conventions_page_states_the_numbers_the_code_uses():
    from rumbo.orientation.heading import MAX_ELEVATION_DEG
    from rumbo.orientation.level_frame import DEFAULT_GRAVITY_TOLERANCE, DEFAULT_MIN_FIELD_ANGLE_DEG

    text = (ROOT / "docs" / "conventions.md").read_text()
    assert f"|pitch| > {MAX_ELEVATION_DEG:g}°" in text
    assert f"{DEFAULT_GRAVITY_TOLERANCE:.0%} from 1 g".replace("%", " %") in text
    assert f"within {DEFAULT_MIN_FIELD_ANGLE_DEG:g}° of gravity" in text
