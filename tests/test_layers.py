"""The package's layers: data flows one way, read → fit → assess → uses (issue 12).

Read from the source's imports (runtime imports; ``if TYPE_CHECKING:`` blocks are types only).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "rumbo"

#: Layer → the layers (top-level modules or folders of rumbo) it may import.
CORE = {"errors", "conventions", "_validate", "_optional", "model", "rumbo"}
ALLOWED = {
    "io": CORE,
    "fit": CORE,
    # models only through the table, and a fit's covariance where the fits are
    "assess": CORE | {"fit.models", "fit.uncertainty", "io", "orientation"},
    "orientation": CORE,
    "earth": CORE | {"orientation"},
    "sim": CORE,
    "export": CORE | {"io"},
    "pipeline": CORE | {"io", "fit", "assess", "earth", "orientation"},
    "live": CORE | {"io", "fit", "assess", "pipeline", "sim", "export"},  # a use of the pipeline, fed live
    "batch": CORE | {"io", "fit", "assess", "earth", "pipeline"},
}


def _imports(path: Path) -> set[str]:
    """rumbo modules ``path`` imports at run time, as dotted names without ``rumbo.``."""
    tree = ast.parse(path.read_text())
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    package = list(parts[:-1]) if parts[-1] != "__init__" else list(parts[:-1])
    typed: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            typed |= {id(child) for child in ast.walk(node)}
    found = set()
    for node in ast.walk(tree):
        if id(node) in typed or not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            base = package[: len(package) - (node.level - 1)]
            name = ".".join(base + ([node.module] if node.module else []))
        elif node.module and node.module.startswith("rumbo"):
            name = node.module
        else:
            continue
        found.add(name.removeprefix("rumbo.") if name != "rumbo" else "rumbo")
    return found


def _permitted(target: str, allowed: set[str]) -> bool:
    return any(target == a or target.startswith(a + ".") for a in allowed)


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_each_layer_imports_only_what_comes_before_it(layer):
    wrong = []
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        for target in _imports(path):
            if not (target.startswith(layer + ".") or target == layer or _permitted(target, ALLOWED[layer])):
                wrong.append(f"{path.relative_to(PACKAGE)} imports rumbo.{target}")
    assert not wrong, "\n".join(wrong)


def test_nothing_but_the_cli_imports_the_cli():
    wrong = [
        f"{path.relative_to(PACKAGE)} imports rumbo.{target}"
        for path in sorted(PACKAGE.rglob("*.py"))
        if "cli" not in path.relative_to(PACKAGE).parts
        for target in _imports(path)
        if target == "cli" or target.startswith("cli.")
    ]
    assert not wrong, "\n".join(wrong)
