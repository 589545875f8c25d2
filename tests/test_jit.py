"""One way to compile kernels (flypath._jit.kernel) and a cache that notices a changed callee;
the compiled kernels against the same code run as plain Python (NUMBA_DISABLE_JIT=1)."""

from __future__ import annotations

import ast
import functools
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import flypath
from flypath import _jit

ROOT = Path(flypath.__file__).parent


@functools.cache
def _tree(path: Path) -> ast.Module:
    """A module's syntax tree, parsed once per process (two tests read every module)."""
    return ast.parse(path.read_text(encoding="utf-8"))


def _uses_kernel(path: Path) -> bool:
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.ImportFrom) and node.module == "flypath._jit" and any(
                a.name == "kernel" for a in node.names):
            return True
    return False


def test_the_kernel_modules_are_listed():
    """Every module compiling with kernel() is in the family whose digest stamps the cache,
    and only those."""
    found = {p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*.py") if _uses_kernel(p)}
    assert found == set(_jit.KERNEL_MODULES)


def test_no_other_way_to_compile():
    """numba is imported nowhere but in flypath._jit."""
    bad = []
    for p in ROOT.rglob("*.py"):
        if p.name == "_jit.py":
            continue
        for node in ast.walk(_tree(p)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            if any(n == "numba" or n.startswith("numba.") for n in names):
                bad.append(p.relative_to(ROOT).as_posix())
    assert bad == []


def test_the_stamp_changes_with_any_kernel_module(tmp_path):
    files = []
    for name in ("a.py", "b.py"):
        f = tmp_path / name
        f.write_text(f"# {name}\n")
        files.append(str(f))
    before = _jit.kernel_digest(frozenset(files))
    assert _jit.kernel_digest(frozenset(files)) == before
    Path(files[1]).write_text("# b.py, its callee changed\n")
    assert _jit.kernel_digest(frozenset(files)) != before


def test_kernels_are_cached_with_the_family_stamp():
    assert _jit.HAVE_NUMBA and _jit.CACHE_ON_DISK
    from numba.core.caching import CacheImpl

    from flypath.spatial import grid

    family = [c for c in CacheImpl._locator_classes if getattr(c, "_flypath_family", False)]
    assert family and CacheImpl._locator_classes[: len(family)] == family  # asked first
    found = [c.from_function(grid.point_hits.py_func, grid.__file__) for c in family]
    locator = next(x for x in found if x is not None)  # the one numba would use
    assert locator.get_source_stamp() == _jit.kernel_digest()
    # a function outside the family keeps numba's own locators
    assert all(c.from_function(test_the_stamp_changes_with_any_kernel_module, __file__) is None
               for c in family)


_PROBE = textwrap.dedent("""
    import json, sys
    import numpy as np
    from flypath.checking import SegmentChecker, clearance, points_in_obstacles
    from flypath.checking.lines import LineChecker
    from flypath.planners import Problem
    from flypath.spatial.visibility import shortest_polyline
    from flypath.world import bundled_scenario
    from flypath.world.shortest import obstacle_polygons

    world = Problem.from_scenario(bundled_scenario("high")).world
    gen = np.random.default_rng(7)
    p0 = gen.uniform(0, 100, (300, 2))
    segs = np.concatenate([p0[:, None], p0[:, None] + np.cumsum(gen.uniform(-6, 6, (300, 3, 2)),
                                                                   axis=1)], axis=1)
    out = {
        "certified": [SegmentChecker(world, mode="certified").check(s) for s in segs],
        "sampled": [SegmentChecker(world).check(s) for s in segs],
        "lines": [LineChecker(world).code(*s[0], *s[3]) for s in segs],
        "inside": points_in_obstacles(world, segs[:, 3]).tolist(),
        "clearance": clearance(world, segs[:, 3]).tolist(),
        "shortest": shortest_polyline([10, 10], [90, 90], obstacle_polygons(world.obstacles),
                                      world.lo, world.hi).length,
    }
    print(json.dumps(out))
""")


def _probe(disable_jit: bool) -> dict:
    env = dict(os.environ)
    if disable_jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    else:
        env.pop("NUMBA_DISABLE_JIT", None)
    run = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                         env=env, check=True)
    return json.loads(run.stdout)


def test_compiled_kernels_equal_the_plain_python():
    """The same kernels, compiled and run as the Python they are written in (numba's
    NUMBA_DISABLE_JIT=1, which is also how flypath runs without numba), give the same answers
    on 300 random segments near the obstacles of the high scene."""
    compiled, python = _probe(False), _probe(True)
    assert compiled.keys() == python.keys()
    for key in compiled:  # exact, but the clearance (math.hypot may differ by an ulp)
        if key == "clearance":
            np.testing.assert_allclose(compiled[key], python[key], rtol=0, atol=1e-12)
        else:
            assert np.array_equal(compiled[key], python[key]), key
    assert len(set(compiled["certified"])) > 1  # the segments do not all get one answer


_PLAN_PROBE = textwrap.dedent("""
    import gc, json
    import flypath
    from numba.core.registry import CPUDispatcher

    flypath.plan("medium")  # the default planner (flyable), as `flypath plan` runs it
    sigs, models = {}, {}
    for o in gc.get_objects():
        if isinstance(o, CPUDispatcher) and o.py_func.__module__.startswith("flypath."):
            name = f"{o.py_func.__module__}.{o.py_func.__name__}"
            sigs[name] = [str(s) for s in o.signatures]
            models[name] = o.targetoptions.get("error_model", "python")
    print(json.dumps(models))
    print(json.dumps(sigs))
""")


@pytest.mark.slow
def test_flypath_plan_compiles_one_specialisation_of_what_it_runs(tmp_path):
    """What the first `flypath plan` compiles (docs/design.md, Kernels): every kernel once, for
    one tuple of argument types (a second one is a second compile: a frozen global array, an
    integer literal argument, a read-only array), and not the kernels of the dense
    visibility-graph reference or of the non-convex polygon tests, which flyable never runs.
    With an empty cache (kernels loaded from one list no callees): ~12-14 s of CPU."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    env.pop("NUMBA_DISABLE_JIT", None)
    run = subprocess.run([sys.executable, "-c", _PLAN_PROBE], capture_output=True, text=True,
                         env=env, check=True)
    lines = run.stdout.strip().splitlines()
    models, sigs = json.loads(lines[-2]), json.loads(lines[-1])
    used = {k: v for k, v in sigs.items() if v}
    # one error model for every kernel: numba compiles its own helpers (min, max, np.empty)
    # once per error model
    assert {models[k] for k in used} == {"python"}
    assert "flypath.checking._certified_impl.certified_check" in used
    assert "flypath.spatial.visibility._astar" in used
    assert {k: v for k, v in used.items() if len(v) > 1} == {}
    vis = "flypath.spatial.visibility."
    assert not {vis + n for n in ("_visibility", "_free_nodes", "_enters", "_enters_rings",
                                  "_inside", "_inside_rings")} & used.keys()
    # medium has rectangles and circles only: the polygon-piece tests of the certified check
    # and of the point queries are pruned (their pieces argument is None)
    cert, grid = "flypath.checking._certified_impl.", "flypath.spatial.grid."
    assert not ({cert + n for n in ("_hull_near_piece", "_hull_meets_piece", "_span")}
                | {grid + n for n in ("in_piece", "piece_dist2", "subset")}) & used.keys()
    # the warm run loads the same kernels from the cache without numba's target refresh
    # (which imports numba's registries, numba.np.arraymath among them, and scipy.linalg)
    warm = subprocess.run([sys.executable, "-c", _PLAN_PROBE + _NO_REFRESH], capture_output=True,
                          text=True, env=env, check=True).stdout.strip().splitlines()
    loaded = {k: v for k, v in json.loads(warm[-2]).items() if v}  # entry points, not callees
    assert "flypath.checking._certified_impl.certified_check" in loaded
    assert all(sigs[k] == v for k, v in loaded.items())
    assert json.loads(warm[-1]) == {"numba.np.arraymath": False, "scipy.linalg": False}


_NO_REFRESH = textwrap.dedent("""
    import sys
    print(json.dumps({m: m in sys.modules for m in ("numba.np.arraymath", "scipy.linalg")}))
""")


def test_a_compile_runs_in_one_deep_frame(monkeypatch):
    """A kernel's compile (numba's ``_compile_for_args`` on a cache miss) runs inside
    ``_jit._deep``, a frame that reserves a 1 MiB chunk of CPython's frame stack, so the
    compiler's recursion maps no new chunks (docs/design.md, Kernels)."""
    assert _jit._deep.__code__.co_stacksize >= _jit._DEEP_SLOTS >= 1 << 16
    calls = []
    deep = _jit._deep

    def spy(fn, *args):
        calls.append(fn)
        return deep(fn, *args)

    monkeypatch.setattr(_jit, "_deep", spy)
    monkeypatch.setattr(_jit, "CACHE_ON_DISK", False)

    def twice(x):
        return 2.0 * x

    fn = _jit.kernel(twice)
    assert fn(1.5) == 3.0 and fn(2.5) == 5.0
    assert len(calls) == 1  # the compile; the second call found it
