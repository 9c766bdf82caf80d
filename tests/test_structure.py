"""The house rules of the package, checked on its source (issue 9).

* no import circle between polypus modules (module-level imports);
* no module longer than about 500 lines;
* no import inside a function, except of a heavy optional dependency (or of
  a polypus module that exists to wrap one), so that the import graph is the
  one a reader sees at the top of each file.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "polypus"
MAX_LINES = 500

#: Third-party packages that may be imported lazily (heavy, or needed by one command only).
HEAVY = {"trimesh", "scipy", "cvxpy", "clarabel", "matplotlib", "mpl_toolkits", "distributed", "dask", "pandas",
         "pyarrow", "numba", "mujoco", "pinocchio", "pin", "toppra", "dash", "plotly", "playwright", "rich",
         "tempfile", "tomli_w", "coacd"}
#: polypus modules that wrap such a dependency and may be imported lazily for that reason.
LAZY_POLYPUS = ("polypus.viz", "polypus.mvf.reference", "polypus.mvf.clarabel", "polypus.mvf.fast", "polypus.bench",
                "polypus.studies.reproduce", "polypus.studies.retime",
                "polypus.studies.retime_report", "polypus.sim", "polypus.app", "polypus.robot", "polypus.contact")


def _modules() -> dict[str, Path]:
    out = {}
    for f in SRC.rglob("*.py"):
        rel = f.relative_to(SRC.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def _resolve(module: str, node: ast.ImportFrom | ast.Import, is_package: bool) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if node.level == 0:
        return [node.module or ""]
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    target = ".".join(base + ([node.module] if node.module else []))
    # "from . import x" imports the submodule x (or a name of the package itself)
    return [f"{target}.{a.name}" for a in node.names] if not node.module else [target]


def _imports(module: str, path: Path, top_level: bool):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    nodes = []
    if top_level:
        nodes = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    else:
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                nodes += [(fn.name, n) for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom))]
        return [(name, n.lineno, t) for name, n in nodes for t in _resolve(module, n, is_package)]
    return [t for n in nodes for t in _resolve(module, n, is_package)]


def test_no_import_circle():
    modules = _modules()
    graph = {m: {t for t in _imports(m, f, True) if t in modules and t != m} for m, f in modules.items()}
    # A package's __init__ importing its own submodules is not a circle back into it.
    for m in graph:
        graph[m] = {t for t in graph[m] if not (t.startswith(m + ".") and modules[m].name == "__init__.py")}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                cycle = stack[stack.index(t):] + [t]
                pytest.fail("import circle: " + " -> ".join(cycle))
            if t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


@pytest.mark.parametrize("module", sorted(_modules()))
def test_module_is_short(module):
    lines = len(_modules()[module].read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_LINES, f"{module} has {lines} lines (split it along its sections)"


def test_imports_inside_functions_are_only_heavy_optional_dependencies():
    bad = []
    for m, f in _modules().items():
        for fn, line, target in _imports(m, f, False):
            root = target.split(".")[0]
            if root == "polypus":
                if not target.startswith(LAZY_POLYPUS):
                    bad.append(f"{f.relative_to(SRC.parent)}:{line} ({fn}) imports {target}")
            elif root not in HEAVY:
                bad.append(f"{f.relative_to(SRC.parent)}:{line} ({fn}) imports {target}")
    assert not bad, "move these imports to the top of their module:\n" + "\n".join(bad)


def test_test_files_have_unique_names():
    """pytest imports test modules by their base name (no __init__.py here): two alike would clash."""
    names = [f.name for f in SRC.parents[1].joinpath("tests").rglob("test_*.py")]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)


def _script_imports() -> list[tuple[str, str, str]]:
    """``(script, module, name)`` for every ``from polypus... import name`` in benchmarks/, scripts/, examples/."""
    root = SRC.parents[1]
    out = []
    for folder in ("benchmarks", "scripts", "examples"):
        for f in sorted((root / folder).glob("*.py")):
            for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
                if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("polypus"):
                    out += [(f"{folder}/{f.name}", node.module, a.name) for a in node.names]
    return out


@pytest.mark.parametrize("script, module, name", _script_imports())
def test_scripts_import_what_the_package_has(script, module, name):
    """The benchmarks, scripts and examples are not run by every test: their imports must still resolve."""
    mod = importlib.import_module(module)
    assert hasattr(mod, name) or importlib.util.find_spec(f"{module}.{name}") is not None, \
        f"{script}: from {module} import {name}"
