"""Every Python path the C sources cite (``rumbo.orientation.heading.tilt_compensated`` in
RumboHeading.h, ``rumbo.fit.als`` in RumboAls.c, ...) names something that exists: the
longest importable module, then attributes. Modules move; this keeps the citations of c/
and of the compiled kernel src/rumbo/_kernels.c from going stale."""

from __future__ import annotations

import importlib
import pathlib
import re
import types

import pytest

from rumbo.fit import accumulate

from support.kernel_support import require_kernel

ROOT = pathlib.Path(__file__).resolve().parents[2]
SOURCES = sorted(
    path for pattern in ("*.c", "*.h", "*.ino") for path in (ROOT / "c").rglob(pattern) if "build" not in path.parts
) + [ROOT / "src" / "rumbo" / "_kernels.c"]
CITATION = re.compile(r"\brumbo(?:\.[A-Za-z_][A-Za-z0-9_]*)+")


def _citations() -> dict[str, list[str]]:
    cited: dict[str, list[str]] = {}
    for path in SOURCES:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            for match in CITATION.finditer(line):
                cited.setdefault(match.group(0).rstrip("."), []).append(f"{path.relative_to(ROOT)}:{number}")
    return cited


CITED = _citations()


def _resolve(dotted: str) -> object:
    """What a dotted path names, step by step from ``rumbo``: a submodule is imported, any
    other step is an attribute. A step that is a module must be cited by its own name, so an
    alias (``rumbo.heading`` for ``rumbo.orientation.heading``) does not count."""
    parts = dotted.split(".")
    target = importlib.import_module(parts[0])
    for index in range(1, len(parts)):
        path = ".".join(parts[: index + 1])
        try:
            target = importlib.import_module(path)
        except ModuleNotFoundError:
            target = getattr(target, parts[index])
        if isinstance(target, types.ModuleType) and target.__name__ != path:
            raise AttributeError(f"{path} is an alias of the module {target.__name__}")
    return target


def test_the_sources_cite_python_paths():
    assert len(SOURCES) > 10
    assert "rumbo.orientation.heading.tilt_compensated" in CITED  # the scan finds the citations


@pytest.mark.parametrize("dotted", sorted(CITED))
def test_cited_path_resolves(dotted):
    if dotted.startswith("rumbo._kernels"):  # compiled at install time, when a C compiler was there
        require_kernel(accumulate._kernels)
    try:
        _resolve(dotted)
    except (ImportError, AttributeError) as error:
        pytest.fail(f"{dotted} (cited at {', '.join(CITED[dotted])}) does not resolve: {error}")
