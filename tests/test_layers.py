"""Imports flow down the data flow, and no import works around a cycle.

Every module of the package is parsed (not imported) and every ``import`` in it is
checked, at the top, inside a function, or under ``TYPE_CHECKING``: a module may
import its own layer and the layers below it, never one above. The modules at
the top of the package (``states``, ``errors``, ``casper``, ``_files``, ...) are
the bottom layer, below every subpackage.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import assistlearn

PACKAGE = Path(assistlearn.__file__).parent
LAYERS = ("activities", "demonstrations", "ingest", "repository", "labeling", "lfd", "users", "agents",
          "experiments", "robot", "web", "cli")
"""The subpackages in data-flow order (README.md, "Package layout")."""
BOTTOM, TOP = -1, len(LAYERS)

# Known exceptions, each with its way out: remove an entry once it is mended. Anything not
# listed here fails.
KNOWN_UPWARD: set[tuple[str, str]] = set()
"""``(importer, imported)`` prefixes of upward imports that are known and not yet mended."""
KNOWN_CYCLES: tuple[str, ...] = ()
"""Packages whose modules import each other in a ring, known and not yet mended."""


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer(module: str) -> int:
    """The rank of the module's layer: its subpackage's position, BOTTOM for the top-level modules."""
    parts = module.split(".")
    if len(parts) == 1 or (len(parts) == 2 and (PACKAGE / f"{parts[1]}.py").exists()):
        return TOP if parts[-1] == "__main__" else BOTTOM
    if parts[1] not in LAYERS:
        raise AssertionError(f"subpackage {parts[1]!r} has no place in LAYERS: add it where the data flow puts it")
    return LAYERS.index(parts[1])


def type_checking_lines(tree: ast.Module) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, child.end_lineno + 1))
    return lines


def imports(path: Path, text: str | None = None) -> list[tuple[int, str, bool]]:
    """``(line, imported module, only for type checking)`` for every import of ``assistlearn`` in the
    file (or in ``text``, read as if it were the file).

    ``from package import name`` names the submodule ``package.name`` where there is one.
    """
    tree = ast.parse(path.read_text(encoding="utf-8") if text is None else text)
    typing_only = type_checking_lines(tree)
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            targets = [f"{target}.{a.name}" if _is_module(f"{target}.{a.name}") else target for a in node.names]
        else:
            continue
        out += [(node.lineno, t, node.lineno in typing_only) for t in targets if t.split(".")[0] == "assistlearn"]
    return out


def _is_module(name: str) -> bool:
    path = PACKAGE.parent.joinpath(*name.split("."))
    return path.with_suffix(".py").exists() or (path / "__init__.py").exists()


SOURCES = sorted(PACKAGE.rglob("*.py"))


def test_the_package_has_modules_to_check():
    names = {module_name(p) for p in SOURCES}
    assert {"assistlearn.casper", "assistlearn.labeling.store", "assistlearn.cli"} <= names
    assert any(t == "assistlearn.labeling.label" for p in SOURCES for _, t, _ in imports(p))


def _known(importer: str, target: str) -> tuple[str, str] | None:
    return next((k for k in KNOWN_UPWARD if importer.startswith(k[0]) and target.startswith(k[1])), None)


def test_imports_flow_down():
    upward = {
        (p, line, module_name(p), target)
        for p in SOURCES for line, target, _ in imports(p) if layer(target) > layer(module_name(p))
    }
    new = sorted(f"{p.relative_to(PACKAGE.parent)}:{line}: {me} imports {target}"
                 for p, line, me, target in upward if _known(me, target) is None)
    assert not new, "imports against the data flow:\n" + "\n".join(new)


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The modules that import each other in a ring, one sorted list per ring (Tarjan's strongly
    connected components of more than one module, or a module that imports itself)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            ring = []
            while not ring or ring[-1] != node:
                ring.append(stack.pop())
            if len(ring) > 1 or node in graph.get(node, ()):
                out.append(sorted(ring))

    for module in sorted(graph):
        if module not in index:
            visit(module)
    return out


def test_no_import_cycle():
    # Function-local imports count: a late import does not make a cycle go away.
    # Imports only for type checking never run and cannot make one.
    graph = {module_name(p): {t for _, t, typing in imports(p) if not typing} for p in SOURCES}
    new = [" <-> ".join(ring) for ring in cycles(graph)
           if not any(all(m.startswith(k) for m in ring) for k in KNOWN_CYCLES)]
    assert not new, "modules that import each other:\n" + "\n".join(new)


def test_a_ring_of_imports_is_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"a"}, "b": set()}) == [["a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize("source, expected", [
    ("from ..agents.base import TabularAgent\n", "assistlearn.agents.base"),
    ("def f():\n    from ..agents import stored\n", "assistlearn.agents.stored"),
    ("if TYPE_CHECKING:\n    import assistlearn.web.app\n", "assistlearn.web.app"),
])
def test_an_upward_import_anywhere_in_a_module_is_found(source, expected):
    probe = PACKAGE / "repository" / "probe.py"  # no such file: the source is given
    found = imports(probe, source)
    assert [t for _, t, _ in found] == [expected]
    assert layer(expected) > layer(module_name(probe))
