"""The suite's own rules: helpers shared by test modules live in ``*_support.py`` modules, and no
test module redefines a fixture of conftest.py (a redefinition silently shadows it)."""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).parent


def fixtures(tree: ast.Module) -> set[str]:
    """Names of the module-level functions decorated with ``pytest.fixture`` (called or not)."""
    out = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            for deco in node.decorator_list:
                target = deco.func if isinstance(deco, ast.Call) else deco
                if ast.unparse(target) in ("pytest.fixture", "fixture"):
                    out.add(node.name)
    return out


def imported_modules(tree: ast.Module) -> set[str]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and not node.level:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
    return out


MODULES = {p: ast.parse(p.read_text(encoding="utf-8")) for p in sorted(TESTS.glob("*.py"))}


def test_no_test_module_imports_another():
    found = [f"{p.name} imports {m}" for p, tree in MODULES.items() for m in sorted(imported_modules(tree))
             if m.split(".")[0].startswith("test_")]
    assert not found, "move shared helpers to a *_support.py module:\n" + "\n".join(found)


def test_no_fixture_of_conftest_is_redefined():
    shared = fixtures(MODULES[TESTS / "conftest.py"])
    assert {"tea", "tiny_activity", "study"} <= shared  # what the check below is about
    found = [f"{p.name}: {name}" for p, tree in MODULES.items() if p.name != "conftest.py"
             for name in sorted(fixtures(tree) & shared)]
    assert not found, "fixtures that shadow conftest.py's (use conftest's, or another name):\n" + "\n".join(found)


def test_the_checks_see_imports_and_fixtures():
    tree = ast.parse("import pytest\nfrom test_robot import demo\n@pytest.fixture(scope='module')\ndef tea():\n"
                     "    pass\n@pytest.fixture\ndef other():\n    pass\n")
    assert "test_robot" in imported_modules(tree)
    assert fixtures(tree) == {"tea", "other"}
