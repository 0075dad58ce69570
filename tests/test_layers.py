"""The package's layers (docs/ARCHITECTURE.md), checked on its source: every internal import,
inside functions too, goes to a layer the importer may use, and the module graph has no cycle."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "ski_ocp"

# component -> the components it may import (besides itself). The root package (the public
# API facade) and ``__main__`` may import anything.
ALLOWED = {
    "version": set(),
    "errors": set(),
    "results": {"errors", "version"},
    "mechanics": {"errors"},
    "environment": {"errors"},
    "ocp": {"errors"},
    "problems": {"errors"},
    "jumper": {"errors", "version", "results", "mechanics", "environment", "ocp", "problems"},
    "skier": {"errors", "version", "results", "mechanics", "environment", "ocp", "problems"},
    "app": {"errors", "version", "results", "mechanics", "environment", "ocp", "problems",
            "jumper", "skier"},
}
# third-party modules that may be imported inside a function: optional (dask, ezc3d,
# imageio_ffmpeg) or heavy and needed by few callers (matplotlib, rich, scipy)
LAZY_OK = {"dask", "ezc3d", "imageio_ffmpeg", "matplotlib", "rich", "scipy"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _component(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _is_package(module: str) -> bool:
    return MODULES[module].name == "__init__.py"


def _resolve(importer: str, node: ast.ImportFrom | ast.Import) -> list[str]:
    """The internal modules an import statement loads (``from pkg import submodule`` resolves
    to the submodule)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] == "ski_ocp"]
    if node.level:
        base = importer.split(".")
        if not _is_package(importer):
            base = base[:-1]
        base = base[:len(base) - node.level + 1]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    if target.split(".")[0] != "ski_ocp":
        return []
    out = []
    for alias in node.names:
        sub = f"{target}.{alias.name}"
        out.append(sub if sub in MODULES else target)
    return out


def _imports(module: str):
    """(imported module, line, inside a function?) for every internal import; and the external
    imports made inside functions."""
    tree = ast.parse(MODULES[module].read_text())
    internal, lazy_external = [], []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                      ast.Lambda))
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                targets = _resolve(module, child)
                for t in targets:
                    internal.append((t, child.lineno, in_function))
                if not targets and in_function:
                    name = (child.names[0].name if isinstance(child, ast.Import)
                            else child.module or "")
                    if name != "__future__":
                        lazy_external.append((name.split(".")[0], child.lineno))
            visit(child, inner)
    visit(tree, False)
    return internal, lazy_external


GRAPH = {m: _imports(m) for m in MODULES}

# ``"ski_ocp.pkg.module:attribute"`` strings: the lazy references of the registries (the sports
# in app/sports.py, the commands in app/cli.py, the package faces' name tables), imported on
# first use by importlib
REFERENCE = re.compile(r"^(ski_ocp(?:\.\w+)+)(?::(\w+))?$")


def _references(module: str) -> list[tuple[str, str | None, int]]:
    """(module, attribute or None, line) of every string constant naming an internal module."""
    out = []
    for node in ast.walk(ast.parse(MODULES[module].read_text())):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            m = REFERENCE.match(node.value)
            if m and m.group(1) in MODULES:
                out.append((m.group(1), m.group(2), node.lineno))
    return out


REFERENCES = {m: _references(m) for m in MODULES}


def test_every_module_belongs_to_a_declared_layer():
    unknown = sorted({_component(m) for m in MODULES} - set(ALLOWED) - {"", "__main__"})
    assert not unknown, f"components without a declared layer: {unknown}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_go_down_the_layers_only(module):
    comp = _component(module)
    if comp in ("", "__main__"):
        return
    bad = [(t, line) for t, line, _ in GRAPH[module][0]
           if _component(t) != comp and _component(t) not in ALLOWED[comp]]
    assert not bad, f"{module} imports against the layers: {bad}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_lazy_references_go_down_the_layers_and_name_what_exists(module):
    """A registry's "module:attribute" strings obey the import table, and resolve."""
    comp = _component(module)
    refs = REFERENCES[module]
    if comp not in ("", "__main__"):
        bad = [(t, line) for t, _, line in refs
               if _component(t) != comp and _component(t) not in ALLOWED[comp]]
        assert not bad, f"{module} refers against the layers: {bad}"
    missing = [(t, a, line) for t, a, line in refs
               if a is not None and not hasattr(importlib.import_module(t), a)]
    assert not missing, f"{module} refers to what does not exist: {missing}"


def test_the_registries_are_seen_by_the_reference_check():
    """The check above can fail: it sees the sports' and the commands' references."""
    sports = {t for t, _, _ in REFERENCES["ski_ocp.app.sports"]}
    assert {"ski_ocp.jumper.tasks", "ski_ocp.skier.tasks", "ski_ocp.jumper.plots"} <= sports
    assert ("ski_ocp.app.cli_results", "cmd_run") in {
        (t, a) for t, a, _ in REFERENCES["ski_ocp.app.cli"]}
    assert _component("ski_ocp.app.cli") not in ALLOWED["jumper"]


@pytest.mark.parametrize("module", sorted(MODULES))
def test_internal_imports_are_at_the_top_of_the_module(module):
    inside = [(t, line) for t, line, in_function in GRAPH[module][0] if in_function]
    assert not inside, f"{module} imports inside functions: {inside}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_lazy_imports_are_only_of_optional_or_heavy_libraries(module):
    bad = [(n, line) for n, line in GRAPH[module][1] if n not in LAZY_OK]
    assert not bad, f"{module} imports inside functions: {bad}"


def test_the_module_graph_has_no_cycle():
    edges = {m: {t for t, _, _ in GRAPH[m][0] if t != m and t in MODULES} for m in MODULES}
    # a package's __init__ re-exporting its own submodules is not a cycle through them
    for m in MODULES:
        if _is_package(m):
            edges[m] = {t for t in edges[m] if not t.startswith(m + ".")}
    state, cycles = {}, []

    def dfs(node, stack):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(edges[node]):
            if state.get(nxt) == "open":
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                dfs(nxt, stack)
        stack.pop()
        state[node] = "done"
    for m in sorted(MODULES):
        if m not in state:
            dfs(m, [])
    assert not cycles, f"import cycles: {cycles}"


def test_the_layer_check_finds_a_planted_violation(tmp_path):
    """The checks above can fail: a jumper module importing the app is caught."""
    planted = ast.parse("from ski_ocp.app.cli import main\n").body[0]
    targets = _resolve("ski_ocp.jumper.model", planted)
    assert targets == ["ski_ocp.app.cli"]
    assert _component(targets[0]) not in ALLOWED["jumper"]
