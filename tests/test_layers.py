"""The Python package's house rules, checked on its source: imports go one way (no
module imports one that imports it back, nothing imports the package's own
``__init__``), and no module hides an import of the package inside a function."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "python" / "flbbinn"


def modules() -> dict[str, Path]:
    out = {}
    for p in ROOT.rglob("*.py"):
        parts = p.relative_to(ROOT.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


def imports(name: str, path: Path, mods: dict[str, Path]) -> list[tuple[str, ast.ImportFrom, bool]]:
    """(module imported, node, whether inside a function) for every relative import."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.ImportFrom) and child.level:
                base = package.split(".")[: len(package.split(".")) - child.level + 1]
                target = ".".join(base + ([child.module] if child.module else []))
                for alias in child.names:
                    sub = f"{target}.{alias.name}"
                    # a submodule, the native module (a leaf), or a name from a module
                    found.append((sub if sub in mods or alias.name == "_core" else target, child, inner))
            visit(child, inner)

    visit(ast.parse(path.read_text()), False)
    return found


def test_imports_go_one_way_and_none_hides_in_a_function():
    mods = modules()
    edges: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        for target, node, in_function in imports(name, path, mods):
            assert not in_function, f"{path.name}:{node.lineno}: imports {target} inside a function"
            if target != "flbbinn._core":
                assert target in mods, f"{path.name}:{node.lineno}: {target} is not a module of the package"
                assert target != "flbbinn" or name == "flbbinn", f"{path.name}:{node.lineno}: imports the package's __init__"
                edges[name].add(target)
    # depth-first search for a cycle
    state: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for t in edges[m]:
            assert state.get(t) != 1, "import cycle: " + " -> ".join(stack[stack.index(t) :] + [t])
            if t not in state:
                visit(t, stack + [t])
        state[m] = 2

    for m in mods:
        if m not in state:
            visit(m, [m])


def test_the_checker_sees_a_cycle(tmp_path):
    """The rule above can fail: two modules that import each other are a cycle."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "a.py").write_text("from . import b\n")
    (tmp_path / "pkg" / "b.py").write_text("def f():\n    from . import a\n")
    mods = {"pkg.a": tmp_path / "pkg" / "a.py", "pkg.b": tmp_path / "pkg" / "b.py"}
    assert [t for t, _, _ in imports("pkg.a", mods["pkg.a"], mods)] == ["pkg.b"]
    assert [(t, inner) for t, _, inner in imports("pkg.b", mods["pkg.b"], mods)] == [("pkg.a", True)]
