"""The numba-free lane: flypath in child interpreters where ``import numba`` fails, as it does
where numba is not installed, so every kernel runs as the Python it is written in (the numpy
fallback of :mod:`flypath._jit`).

The children get a ``sitecustomize`` module (on ``PYTHONPATH``, so their own children, the
console script included, get it too) that puts ``None`` in ``sys.modules["numba"]``: Python's
way of making an import fail. This is stronger than ``NUMBA_DISABLE_JIT=1`` (which
``tests/test_jit.py`` uses), where numba is still imported and only its compiler is off.

The lane: the same routes from every planner, the CLI's default plan, and a subset of the suite
(the checks' reference tests, the index and certified properties, the visibility search and the
docstring examples) run there. Run it alone with ``python -m pytest -m nonumba``.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from flypath.cli import main
from flypath.path import read_path

pytestmark = pytest.mark.nonumba

ROOT = Path(__file__).resolve().parents[1]

BLOCK_NUMBA = textwrap.dedent("""
    import sys

    sys.modules["numba"] = None  # `import numba` raises ImportError, as if not installed
""")

# the suite's tests that run in the lane; those deselected need numba itself (the `numba`
# backend) or take minutes as Python (a 400 m city)
SUBSET = [
    "tests/unit/test_checking.py",
    "tests/unit/test_certified.py",
    "tests/unit/test_lines.py",
    "tests/unit/test_visibility.py",
    "tests/property/test_certified_props.py",
    "tests/property/test_index_props.py",
    "src/flypath",
]
DESELECT = [
    "tests/unit/test_checking.py::test_single_and_batch_checks_agree[numba]",
    "tests/unit/test_checking.py::test_backends_agree",
    "tests/unit/test_certified.py::test_false_reject_rate_on_random_segments",
    "tests/unit/test_visibility.py::test_astar_on_a_city_is_bounded_and_exact",
]


@pytest.fixture(scope="module")
def no_numba(tmp_path_factory) -> dict[str, str]:
    """The environment of a child interpreter without numba."""
    site = tmp_path_factory.mktemp("no_numba")
    (site / "sitecustomize.py").write_text(BLOCK_NUMBA, encoding="utf-8")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(site), env.get("PYTHONPATH")) if p)
    env.pop("NUMBA_DISABLE_JIT", None)
    return env


def _python(code: str, env: dict[str, str] | None = None) -> str:
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=ROOT)
    assert run.returncode == 0, run.stderr[-4000:]
    return run.stdout


def test_numba_cannot_be_imported_there(no_numba):
    probe = textwrap.dedent("""
        import json, sys
        import flypath, flypath.planners, flypath.checking, flypath.spatial.visibility
        from flypath import _jit
        try:
            import numba  # noqa: F401
            imported = True
        except ImportError:
            imported = False
        print(json.dumps([imported, _jit.HAVE_NUMBA, _jit.CACHE_ON_DISK,
                          sys.modules.get("numba") is not None]))
    """)
    assert json.loads(_python(probe, no_numba)) == [False, False, False, False]
    assert json.loads(_python(probe)) == [True, True, True, True]  # the probe can tell


_ROUTES = textwrap.dedent("""
    import json
    from flypath.benchmark.specs import parse_spec
    from flypath.planners import PLANNERS, Budget, Problem
    from flypath.world import bundled_scenario

    specs = sorted(PLANNERS) + ["bezier-rrt:continuity=c1", "g2-bezier-rrt:check=sampled",
                                "rrt-piecewise-bezier:check=certified"]
    out = {}
    for scene in ("medium", "high"):
        problem = Problem.from_scenario(bundled_scenario(scene))
        for spec in specs:
            res = parse_spec(spec).make().solve(problem, budget=Budget(max_iter=2000), rng=1)
            out[f"{scene} {spec}"] = [res.status.name, res.iterations, res.segments.tolist()]
    print(json.dumps(out))
""")


def test_every_planner_gives_the_same_routes_without_numba(no_numba):
    """Every registered planner (and the variants with another check) on the medium and high
    scenes: the same status, iterations and route, bit for bit, compiled and as Python."""
    compiled, python = json.loads(_python(_ROUTES)), json.loads(_python(_ROUTES, no_numba))
    assert compiled.keys() == python.keys()
    for key in compiled:
        assert compiled[key] == python[key], key
    assert sum(v[0] == "SOLVED" for v in compiled.values()) >= len(compiled) - 2  # routes, mostly


def test_cli_plan_without_numba(no_numba, tmp_path, monkeypatch):
    """``python -m flypath plan`` without numba writes the route that the CLI writes with it."""
    (tmp_path / "python").mkdir()
    run = subprocess.run([sys.executable, "-m", "flypath", "plan"], capture_output=True,
                         text=True, env=no_numba, cwd=tmp_path / "python")
    assert run.returncode == 0, run.stderr[-4000:]
    assert "route found" in run.stdout and "collision-free" in run.stdout
    record = json.loads((tmp_path / "python" / "route.json").read_text())
    assert record["success"] is True and record["verification"]["collides"] is False

    # left to choose, the command line sees there is nothing to compile: no warm-up is started
    auto = {k: v for k, v in no_numba.items() if k != "FLYPATH_JIT"}
    run = subprocess.run([sys.executable, "-m", "flypath", "plan", "low", "--no-plot", "--out",
                          "low.json"], capture_output=True, text=True, env=auto,
                         cwd=tmp_path / "python")
    assert run.returncode == 0 and "route found" in run.stdout, run.stderr[-4000:]
    assert "background" not in run.stderr

    (tmp_path / "compiled").mkdir()
    monkeypatch.chdir(tmp_path / "compiled")
    assert main(["plan"]) == 0
    np.testing.assert_array_equal(read_path(tmp_path / "python" / "route.json").segments,
                                  read_path(tmp_path / "compiled" / "route.json").segments)


@pytest.mark.slow
def test_the_subset_of_the_suite_passes_without_numba(no_numba):
    """The checks' reference tests, properties, visibility search and docstring examples, run
    by pytest in a child without numba (under this run's hypothesis profile)."""
    args = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-n", "0",  # one process
            f"--hypothesis-profile={settings.get_current_profile_name()}", *SUBSET]
    for node in DESELECT:
        args += ["--deselect", node]
    run = subprocess.run(args, capture_output=True, text=True, env=no_numba, cwd=ROOT)
    tail = (run.stdout + run.stderr)[-6000:]
    assert run.returncode == 0, tail
    passed = re.search(r"(\d+) passed", tail)
    assert passed and int(passed.group(1)) >= 80 and " failed" not in tail, tail
