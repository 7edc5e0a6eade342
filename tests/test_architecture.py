"""The import rules of docs/architecture.md, checked on the source tree (no import is executed).

* no cycle among the modules' top-level imports (imports inside functions, the lazy
  convenience methods such as ``FitReport.plot``, are allowed to point upwards);
* no private name (``_x``) imported from another module: a module that others use
  gives the names they use public spellings (private *modules*, such as the numba
  ``_kernels``, are fine);
* the core never imports a plugin; ``special`` imports only ``errors`` and itself;
  ``models`` only ``special``, ``errors`` and the plugin loader.
"""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLUGINS = ("granstat_dem", "granstat_lammps", "granstat_csv", "granstat_mercurydpm")
PACKAGES = ("granstat", *PLUGINS)


def _modules() -> dict[str, pathlib.Path]:
    out = {}
    for package in PACKAGES:
        base = ROOT if package == "granstat" else ROOT / "plugins"
        for path in (base / package).rglob("*.py"):
            parts = list(path.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _top_level(tree: ast.Module):
    """Nodes outside function and class bodies and outside ``if TYPE_CHECKING:``."""
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            continue
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            continue
        yield from ast.walk(node)


def _imports(module: str, path: pathlib.Path, top_level_only: bool):
    """(imported module, imported name or None) of ``module``'s granstat/plugin imports."""
    # (a submodule imported by name, ``from granstat_dem import _kernels``, comes as (module, None))
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = _top_level(tree) if top_level_only else ast.walk(tree)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - node.level + 1]
                target = ".".join(parts + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] not in PACKAGES:
                continue
            for alias in node.names:
                module_named = f"{target}.{alias.name}"
                if module_named in MODULES:  # a submodule: ``from granstat import special``
                    yield module_named, None
                else:
                    yield target, alias.name
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in PACKAGES:
                    yield alias.name, None


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for module, path in MODULES.items():
        for target, _ in _imports(module, path, top_level_only=True):
            graph[module].add(target)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next((c for c in children if c in graph), None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    out.append(sorted(component))
    return out


def test_the_scan_sees_the_packages():
    assert {"granstat.fitting.api", "granstat_dem.simulation", "granstat_lammps.source", "granstat_csv.source"} <= set(MODULES)
    assert any(_graph()[m] for m in MODULES), "no import found: the scan is broken"


def test_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_at_module_level():
    assert _cycles(_graph()) == []


def test_no_private_name_crosses_a_module():
    crossing = []
    for module, path in MODULES.items():
        for target, name in _imports(module, path, top_level_only=False):
            if name is None or not name.startswith("_") or name.startswith("__"):
                continue  # public names, and whole modules (private ones such as _kernels are fine)
            crossing.append(f"{module} imports {target}.{name}")
    assert crossing == []


@pytest.mark.parametrize("layer, allowed", [
    ("granstat.special", ("granstat.special", "granstat.errors")),
    ("granstat.models", ("granstat.models", "granstat.special", "granstat.errors", "granstat._plugins")),
])
def test_lower_layers_import_only_what_is_below_them(layer, allowed):
    wrong = []
    for module, path in MODULES.items():
        if module != layer and not module.startswith(layer + "."):
            continue
        for target, _ in _imports(module, path, top_level_only=False):
            if not any(target == a or target.startswith(a + ".") for a in allowed):
                wrong.append(f"{module} imports {target}")
    assert wrong == []


def test_the_core_never_imports_a_plugin():
    wrong = [f"{module} imports {target}" for module, path in MODULES.items() if module.split(".")[0] == "granstat"
             for target, _ in _imports(module, path, top_level_only=False) if target.split(".")[0] in PLUGINS]
    assert wrong == []
