"""The package layout follows the data flow (docs/DESIGN.md): no module imports from a
later stage, no import circle, no source file over 600 lines, and the 0.1 module paths
still import with a DeprecationWarning."""
from __future__ import annotations

import ast
import importlib
import warnings
from pathlib import Path

import pytest

import organoid_cli

PKG = Path(organoid_cli.__file__).resolve().parent

#: the stages of the flow, in order; a module belongs to the first prefix it matches
#: (``organoid_cli.<prefix>``), the package root being the public API on top
STAGES = (
    ("_version", 0), ("atomic", 0),
    ("kernels", 1),
    ("model", 2),
    ("simulate", 3), ("warm_runs", 3), ("bench", 3),
    ("store", 4),
    ("analysis", 5),
    ("campaign", 6),
    ("plot", 7), ("export", 7),
    ("report", 8),
    ("cli", 9),
    ("", 10),  # organoid_cli/__init__.py: the public API
)
STAGE_NAMES = {0: "_version", 1: "kernels", 2: "model", 3: "simulate", 4: "store", 5: "analysis",
               6: "campaign", 7: "plot", 8: "report", 9: "cli", 10: "the package root"}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def stage_of(module: str) -> int:
    for prefix, stage in STAGES:
        if module == prefix or module.startswith(prefix + ".") or prefix == "":
            return stage
    raise AssertionError(module)


def package_imports() -> dict[str, set[str]]:
    """Every module of the package (relative name) -> the package modules it imports,
    at the top or inside functions (deferred imports count)."""
    modules = {module_name(p): p for p in PKG.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        is_pkg = path.name == "__init__.py"
        base = name.split(".") if name else []
        if not is_pkg:
            base = base[:-1]
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    root = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                    mod = ".".join(root + ([node.module] if node.module else []))
                elif node.module and node.module.split(".")[0] == "organoid_cli":
                    mod = node.module.partition(".")[2]
                else:
                    continue
                targets.append(mod)
                targets += [f"{mod}.{a.name}" if mod else a.name for a in node.names]
            elif isinstance(node, ast.Import):
                targets += [a.name.partition(".")[2] for a in node.names if a.name.split(".")[0] == "organoid_cli"]
            for t in targets:
                while t and t not in modules:
                    t = t.rpartition(".")[0]
                if t in modules and t != name:
                    deps.add(t)
        graph[name] = deps
    return graph


def test_no_module_imports_from_a_later_stage():
    graph = package_imports()
    upward = []
    for mod, deps in graph.items():
        for dep in deps:
            # a package's __init__ may import its own submodules; a submodule its package
            if dep.startswith(mod + ".") and (PKG / mod.replace(".", "/") / "__init__.py").exists():
                continue
            if stage_of(dep) > stage_of(mod):
                upward.append(f"{mod or 'organoid_cli'} ({STAGE_NAMES[stage_of(mod)]}) imports {dep} "
                              f"({STAGE_NAMES[stage_of(dep)]})")
    assert not upward, "imports up the flow:\n" + "\n".join(sorted(upward))


def test_no_import_circle():
    graph = package_imports()
    # a package importing its own submodules (re-exports) is not a circle of modules
    edges = {m: {d for d in deps if not d.startswith(m + ".") and not m.startswith(d + ".") and d != ""}
             for m, deps in graph.items()}
    circles = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for d in sorted(edges.get(m, ())):
            if state.get(d) == 1:
                circles.append(" -> ".join(stack[stack.index(d):] + [d]))
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m)
    assert not circles, "import circles:\n" + "\n".join(circles)


def test_no_source_file_over_600_lines():
    long = {str(p.relative_to(PKG)): n for p in PKG.rglob("*.py") if (n := len(p.read_text().splitlines())) > 600}
    assert not long, long


def test_the_stage_table_knows_every_module():
    unknown = [m for m in package_imports() if m and stage_of(m) == 10]
    assert not unknown, f"modules outside every stage of STAGES: {unknown}"


@pytest.mark.parametrize("old", sorted(organoid_cli.MOVED_MODULES))
def test_old_module_paths_import_with_a_deprecation_warning(old):
    new = importlib.import_module(f"organoid_cli.{organoid_cli.MOVED_MODULES[old]}")
    import sys

    sys.modules.pop(f"organoid_cli.{old}", None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        moved = importlib.import_module(f"organoid_cli.{old}")
    assert moved is new
    assert any(issubclass(w.category, DeprecationWarning) and organoid_cli.MOVED_MODULES[old] in str(w.message)
               for w in caught)


def test_the_public_api_imports_from_the_package():
    from organoid_cli import Tissue, check_invariants, energy_and_gradient, load_spec, read_run, write_run  # noqa: F401
    from organoid_cli.simulate import simulate  # noqa: F401

    assert callable(read_run) and callable(load_spec)
