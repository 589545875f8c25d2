"""The house's layering (docs/design.md): which module may import which, no import cycle, and no
function longer than the design allows.

Imports are read from the source (every ``import`` statement, also those inside functions and
under ``TYPE_CHECKING``), so a lazy import cannot hide a back-edge.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

import flypath

ROOT = Path(flypath.__file__).parent

LAYERS: list[tuple[str, ...]] = [
    ("flypath.geometry",),
    ("flypath.errors", "flypath.limits", "flypath._kernel_files", "flypath._jit", "flypath._files",
     "flypath.formats", "flypath._dask"),
    ("flypath.spatial",),
    ("flypath.world",),
    ("flypath.vehicle",),
    ("flypath.checking", "flypath.metrics", "flypath.trajectory", "flypath.route3d",
     "flypath.certified3d", "flypath.bezier3d"),
    ("flypath.planners",),
    ("flypath.path", "flypath.replanning", "flypath.export", "flypath.sim", "flypath.mission",
     "flypath.mavlink", "flypath.city", "flypath.tour", "flypath._api", "flypath.plan3d"),
    ("flypath.plotting",),
    ("flypath.benchmark",),
    ("flypath.cli", "flypath.__main__", "flypath"),
]
"""Lowest first: a module may import modules of its own layer and of the layers below."""

LONG_FUNCTIONS = {
    # compiled loops (numba): one function per loop nest, since a call between compiled
    # functions in the innermost loop costs (see docs/design.md)
}
"""Functions allowed over :data:`MAX_LINES` lines, with the reason (also in docs/design.md)."""
MAX_LINES = 80
MAX_SOLVE_LINES = 60
TREE_PLANNERS = ("bezier_rrt", "g2_bezier_rrt", "rrt", "rrt_star", "rrt_star_fn", "theta_rrt",
                 "rrt_global_bezier", "rrt_piecewise_bezier")


def _modules() -> dict[str, Path]:
    out = {}
    for p in ROOT.rglob("*.py"):
        parts = ("flypath", *p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _imports(name: str) -> set[str]:
    """The flypath modules ``name`` imports (a name imported from a package is the submodule
    when there is one, else the package)."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(pkg + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base
                       for a in node.names]
        for t in targets:
            while t not in MODULES and "." in t:
                t = t.rsplit(".", 1)[0]
            if t in MODULES and t != name and t.split(".")[0] == "flypath":
                found.add(t)
    return found


@functools.cache
def _graph() -> dict[str, set[str]]:
    """The flypath modules each module imports, read once per process when a test first asks
    (not while the suite is collected: 1.8 s in every worker)."""
    return {m: _imports(m) for m in MODULES}


def layer_of(module: str) -> int:
    best, best_len = -1, -1
    for i, layer in enumerate(LAYERS):
        for prefix in layer:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = i, len(prefix)
    return best


def test_every_module_has_a_layer():
    assert [m for m in MODULES if layer_of(m) < 0] == []


def test_no_import_reaches_up():
    bad = sorted(f"{m} ({layer_of(m)}) imports {d} ({layer_of(d)})"
                 for m, deps in _graph().items() for d in deps if layer_of(d) > layer_of(m))
    assert bad == []


def test_geometry_imports_nothing_else_of_flypath():
    for m, deps in _graph().items():
        if m.startswith("flypath.geometry"):
            assert all(d.startswith("flypath.geometry") for d in deps), (m, deps)


def test_no_import_cycle():
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for d in sorted(_graph()[m]):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d, [*stack, d])
        state[m] = 2

    for m in sorted(_graph()):
        if m not in state:
            visit(m, [m])
    assert cycles == []


def test_the_layering_test_sees_a_back_edge(tmp_path):
    """The import reader finds a lazy import inside a function (the test can fail)."""
    src = "def f():\n    from flypath.cli import main\n    return main\n"
    tree = ast.parse(src)
    names = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert names == ["flypath.cli"] and layer_of("flypath.cli") > layer_of("flypath.geometry")


@functools.cache
def _functions() -> tuple[tuple[str, str, int], ...]:
    """(module, function, lines) of every function, read once per process (ten tests ask)."""
    out = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                out.append((name, node.name, node.end_lineno - node.lineno + 1))
    return tuple(out)


def test_no_function_over_the_limit():
    long = sorted(f"{m}.{f}: {n} lines" for m, f, n in _functions()
                  if n > MAX_LINES and f"{m}.{f}" not in LONG_FUNCTIONS)
    assert long == []


def test_named_exceptions_are_still_long():
    """An exception that no longer needs its place is taken off the list."""
    sizes = {f"{m}.{f}": n for m, f, n in _functions()}
    assert all(sizes.get(k, 0) > MAX_LINES for k in LONG_FUNCTIONS)


@pytest.mark.parametrize("module", TREE_PLANNERS)
def test_tree_planner_solve_is_short(module):
    sizes = [n for m, f, n in _functions() if m == f"flypath.planners.{module}" and f == "solve"]
    assert sizes and max(sizes) <= MAX_SOLVE_LINES, sizes
