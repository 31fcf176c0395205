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


def _type_checking_blocks(tree: ast.Module) -> list[ast.If]:
    return [n for n in tree.body if isinstance(n, ast.If) and isinstance(n.test, ast.Name) and n.test.id == "TYPE_CHECKING"]


def _imported(nodes: list[ast.stmt], package: str) -> dict[str, str]:
    """name bound -> module it is (or is from), for the imports among `nodes`."""
    out = {}
    for n in nodes:
        if isinstance(n, ast.Import):
            for a in n.names:
                out[a.asname or a.name] = a.name
        elif isinstance(n, ast.ImportFrom):
            base = package.split(".")[: len(package.split(".")) - n.level + 1] if n.level else []
            target = ".".join(base + ([n.module] if n.module else []))
            for a in n.names:
                out[a.asname or a.name] = f"{target}.{a.name}"
    return out


def test_a_lazily_loaded_module_is_named_for_the_type_checker_too():
    """flbbinn._lazy's rule: `name = lazy_import("m")` in the else branch of
    `if TYPE_CHECKING:` binds the same names to the same modules as the imports above it,
    so that the type checker and the one-way rule see what runs."""
    checked = 0
    for name, path in modules().items():
        tree = ast.parse(path.read_text())
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for block in _type_checking_blocks(tree):
            lazy = {}
            for n in block.orelse:
                assert isinstance(n, ast.Assign) and isinstance(n.value, ast.Call), f"{path.name}:{n.lineno}: only lazy_import here"
                assert getattr(n.value.func, "id", None) == "lazy_import", f"{path.name}:{n.lineno}: only lazy_import here"
                lazy[n.targets[0].id] = n.value.args[0].value  # type: ignore[attr-defined]
            if not block.orelse:
                continue
            typed = _imported(block.body, package)
            assert lazy == typed, f"{path.name}: lazy {sorted(lazy.items())} != typed {sorted(typed.items())}"
            checked += 1
    assert checked >= 1


def test_the_packages_lazy_names_are_its_typed_names_and_all_resolve():
    import flbbinn

    tree = ast.parse((ROOT / "__init__.py").read_text())
    (block,) = _type_checking_blocks(tree)
    typed = {n: m.rsplit(".", 1)[0] for n, m in _imported(block.body, "flbbinn").items()}
    assert {n: f"flbbinn.{m}" for n, m in flbbinn._LAZY.items()} == typed
    for n in flbbinn.__all__:
        assert getattr(flbbinn, n) is not None
    assert set(flbbinn._LAZY) <= set(flbbinn.__all__) and set(flbbinn._LAZY) <= set(dir(flbbinn))


def test_the_command_line_starts_without_the_compute():
    """`flbbinn --help` loads neither numpy nor pydantic nor the compute modules (startup
    time itself is measured by benchmarks/startup.py, not here)."""
    import subprocess
    import sys

    code = (
        "import sys, flbbinn.cli\n"
        "from typer.testing import CliRunner\n"
        "r = CliRunner().invoke(flbbinn.cli.app, ['--help'])\n"
        "assert r.exit_code == 0 and 'plan' in r.output, r.output\n"
        "heavy = [m for m in ('numpy', 'pydantic', 'matplotlib', 'flbbinn.api', 'flbbinn.scenario', 'flbbinn.sim')\n"
        "         if m in sys.modules and type(sys.modules[m]).__name__ == 'module']\n"
        "print(heavy)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", r.stdout
