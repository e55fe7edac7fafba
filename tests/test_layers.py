"""The package's layers: data flows one way, read → fit → assess → uses (issue 12), with no
import loop between modules or packages (issue 24).

Read from the source's imports (runtime imports; ``if TYPE_CHECKING:`` blocks are types only).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "rumbo"

#: Layer → the layers (top-level modules or folders of rumbo) it may import.
CORE = {"errors", "conventions", "_validate", "_optional", "model", "mounting", "rumbo"}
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


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_graph() -> dict[str, set[str]]:
    """Module → the rumbo modules it imports at run time, anywhere in the file (inside
    functions too: a deferred import still closes a loop); ``from package import module``
    is an edge to the module."""
    modules = {_module_name(path): path for path in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        typed = {
            id(child)
            for node in ast.walk(tree)
            if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING"
            for child in ast.walk(node)
        }
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        targets: set[str] = set()
        for node in ast.walk(tree):
            if id(node) in typed:
                continue
            if isinstance(node, ast.ImportFrom):
                base = package[: len(package) - (node.level - 1)] if node.level else []
                target = ".".join(base + ([node.module] if node.module else []))
                submodules = [f"{target}.{alias.name}" for alias in node.names if f"{target}.{alias.name}" in modules]
                targets.update(submodules if len(submodules) == len(node.names) else [target, *submodules])
            elif isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
        graph[name] = {target for target in targets if target in modules and target != name}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_no_module_imports_itself_through_others():
    assert _cycles(_import_graph()) == []


def test_no_package_imports_itself_through_others():
    def layer(module: str) -> str:
        return module.split(".")[1] if "." in module else module

    packages: dict[str, set[str]] = {}
    for module, targets in _import_graph().items():
        # rumbo/__init__ re-exports the public surface lazily; importing it is not a layer's edge
        edges = {layer(target) for target in targets if target != "rumbo"}
        packages.setdefault(layer(module), set()).update(edges - {layer(module)})
    assert _cycles(packages) == []


def test_a_loop_is_found():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
