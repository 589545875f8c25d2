"""Which kernels a command-line run uses (:mod:`flypath._warm`): the rules, the warm mark, and a
cold first run end to end (plain kernels, the same route, the background warm-up, then the
compiled kernels)."""

from __future__ import annotations

import importlib.metadata
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from flypath import _jit, _warm
from flypath.cli import WARMUP_NOTICE, build_parser, main
from flypath.path import read_path
from flypath.planners import DEFAULT_PLANNER
from flypath.world.scenario import DEFAULT_SCENARIO


def _scene(tmp_path: Path, n: int, name: str = "s.json") -> str:
    obstacles = [{"type": "rect", "min": [10 + i % 10 * 8, 10 + i // 10 * 8],
                  "max": [12 + i % 10 * 8, 12 + i // 10 * 8]} for i in range(n)]
    scene = {"name": "grid", "bounds": [[0, 0], [100, 100]], "start": [1, 1], "goal": [99, 99],
             "obstacles": obstacles}
    path = tmp_path / name
    path.write_text(json.dumps(scene))
    return str(path)


def test_the_rules(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert _warm.kernels_for(["plan"], warm=True) == "plain"  # medium: tiny
    assert _warm.kernels_for(["plan", "low", "--no-plot"], warm=True) == "plain"
    assert _warm.kernels_for(["plan", "high"], warm=True) == "compiled"  # 44 obstacles
    assert _warm.kernels_for(["plan", "high"], warm=False) == "plain"
    for planner in (["--planner", "rrt-star"], ["--planner=rrt-star"]):
        assert _warm.kernels_for(["plan", "medium", *planner], warm=True) == "compiled"
        assert _warm.kernels_for(["plan", "medium", *planner], warm=False) == "plain"
    assert _warm.kernels_for(["fly"], warm=True) == "compiled"
    assert _warm.kernels_for(["fly", "popup"], warm=False) == "plain"
    assert _warm.kernels_for(["bench", "medium"], warm=False) == "compiled"
    assert _warm.kernels_for(["shortest", "medium"], warm=False) == "compiled"
    big = _scene(tmp_path, _warm.SMALL_SCENE_SHAPES + 1)
    assert _warm.kernels_for(["plan", big], warm=False) == "compiled"
    small = _scene(tmp_path, _warm.TINY_SCENE_SHAPES + 1, "t.json")
    assert _warm.scene_size(["plan", small]) == (_warm.TINY_SCENE_SHAPES + 1, 0)
    assert _warm.kernels_for(["plan", small], warm=True) == "compiled"
    assert _warm.kernels_for(["plan", small], warm=False) == "plain"
    # the value of --out is not the scene; a missing file or a file that is not a scene is
    # left to the run (which says what is wrong)
    assert _warm.scene_size(["plan", "--out", small, big]) == (_warm.SMALL_SCENE_SHAPES + 1, 0)
    assert _warm.scene_size(["plan", "--seed", "3"]) == (14, 0)  # medium, the default
    assert _warm.scene_size(["plan", "nosuch.json"]) == (14, 0)  # the run says it is missing
    (tmp_path / "g.json").write_text('{"type": "FeatureCollection", "features": []}')
    assert _warm.kernels_for(["plan", "g.json"], warm=False) == "compiled"
    # a flag's value is not the scene, whatever it names
    assert _warm.scene_size(["plan", "--footprints", "medium", "high"]) == (44, 0)
    # the numba backend asked for, a wall-clock budget, a larger iteration budget: compiled
    for extra in (["--backend", "numba"], ["-o", "backend=numba"], ["--time-budget", "0.5"],
                  ["--time-limit=2"], ["--max-iter", "20000"], ["--max-iter=x"]):
        assert _warm.kernels_for(["plan", "medium", *extra], warm=True) == "compiled", extra
        assert _warm.kernels_for(["plan", "high", *extra], warm=False) == "compiled", extra
    assert _warm.kernels_for(["plan", "medium", "--max-iter", "300"], warm=True) == "plain"
    # no-fly zones, holes and the keep-in boundary count
    zoned = json.loads(Path(_scene(tmp_path, 0, "z.json")).read_text())
    zoned["zones"] = [{"type": "polygon", "points": [[1, 1], [2, 1], [2, 2]]}] * 150
    (tmp_path / "z.json").write_text(json.dumps(zoned))
    assert _warm.scene_size(["plan", "z.json"]) == (150, 450)
    assert _warm.kernels_for(["plan", "z.json"], warm=False) == "compiled"
    zoned["zones"] = []
    zoned["obstacles"] = [{"type": "polygon", "points": [[1, 1], [9, 1], [9, 9], [1, 9]],
                           "holes": [[[2, 2], [3, 2], [3, 3]]]}]
    zoned["boundary"] = {"points": [[0, 0], [100, 0], [100, 100], [0, 100]]}
    (tmp_path / "z.json").write_text(json.dumps(zoned))
    assert _warm.scene_size(["plan", "z.json"]) == (1, 11)


def test_its_defaults_are_the_command_lines():
    from flypath.planners import DEFAULT_MAX_ITER

    assert _warm.DEFAULT_PLANNER == DEFAULT_PLANNER and _warm.DEFAULT_MAX_ITER == DEFAULT_MAX_ITER
    assert _warm.DEFAULT_SCENES["plan"] == DEFAULT_SCENARIO
    for command, scene in _warm.DEFAULT_SCENES.items():
        args = build_parser([command]).parse_args([command])
        assert (args.scenario or DEFAULT_SCENARIO) == scene
        assert (args.planner or DEFAULT_PLANNER) == DEFAULT_PLANNER
        parser = build_parser([command])._subparsers._group_actions[0].choices[command]
        bare = {o for a in parser._actions if a.nargs == 0 for o in a.option_strings}
        assert bare <= set(_warm.BOOL_FLAGS), bare - set(_warm.BOOL_FLAGS)
        timed = {o for a in parser._actions for o in a.option_strings if "time" in o}
        assert timed - {"--timings"} <= set(_warm.TIMED_FLAGS)


def test_the_warm_mark(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert _warm.mark_dir() == tmp_path
    assert not _warm.is_warm()
    folder = tmp_path / "spatial_x"
    folder.mkdir()
    mark = _warm.mark_path()
    record = {"cache": [str(folder)], "python": platform.python_version(),
              "numba": importlib.metadata.version("numba")}
    assert _warm._numba_version() == record["numba"]
    mark.write_text(json.dumps(record))
    assert not _warm.is_warm()  # the folder holds no cache index
    (folder / "grid.point_hits-1.py27.nbi").write_bytes(b"")
    assert not _warm.is_warm()  # another Python's
    tag = f"py{sys.version_info[0]}{sys.version_info[1]}"
    (folder / f"grid.point_hits-1.{tag}.nbi").write_bytes(b"")
    assert _warm.is_warm()
    for key, other in (("python", "3.0.0"), ("numba", "0.1"), ("cache", [])):
        mark.write_text(json.dumps({**record, key: other}))
        assert not _warm.is_warm(), key
    mark.write_text("{")
    assert not _warm.is_warm()


def test_the_lock_and_a_failed_warm_up(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    lock = _warm.lock_path()
    lock.write_text(str(os.getpid()))
    assert not _warm._stale(lock)  # its process runs
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    lock.write_text(done.stdout.strip())
    assert _warm._stale(lock)  # its process is gone
    lock.write_text(str(os.getpid()))
    os.utime(lock, (time.time() - _warm.STALE_LOCK_S - 1,) * 2)
    assert _warm._stale(lock)  # too old
    os.utime(lock, None)
    assert not _warm.start_warmup()  # one is under way
    lock.unlink()
    _warm.failed_path().write_text("RuntimeError: no\n")
    assert not _warm.start_warmup() and not lock.exists()  # one failed: none is retried


def test_in_process_nothing_is_chosen(monkeypatch, tmp_path):
    monkeypatch.delenv("FLYPATH_JIT", raising=False)
    assert "flypath._jit" in sys.modules
    assert _warm.choose_kernels(["plan", "medium"]) == ""
    assert "FLYPATH_JIT" not in os.environ
    # main called with argv (from Python: a script, a benchmark) chooses nothing even where no
    # kernel is imported yet: it must not switch its caller's process to the plain kernels
    code = ("import os, sys; from flypath.cli import main; "
            "rc = main(['plan', '--no-plot', '--out', 'r.json']); "
            "print(os.environ.get('FLYPATH_JIT'), 'numba' in sys.modules); sys.exit(rc)")
    env = {k: v for k, v in os.environ.items() if k != "FLYPATH_JIT"}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=600)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split()[-2:] == ["None", "True"] and WARMUP_NOTICE not in run.stderr


RUN = ("import sys; from flypath.cli import main; rc = main(); "
       "print('numba imported:', 'numba' in sys.modules); sys.exit(rc)")


def _child(args: list[str], env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess[str]:
    run = subprocess.run([sys.executable, "-c", RUN, *args], capture_output=True, text=True,
                         env=env, cwd=cwd, timeout=600)
    assert run.returncode == 0, run.stderr
    return run


def _files(folder: Path) -> dict[str, int]:
    return {str(p): p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


@pytest.mark.slow
def test_a_cold_first_run_end_to_end(tmp_path):
    """A cold cache: ``plan high`` runs on the plain kernels (numba not imported), gives the
    route the compiled kernels give, says so and starts the warm-up; once that is done the mark
    is there and the same command runs on the compiled kernels without compiling anything."""
    env = {k: v for k, v in os.environ.items() if k != "FLYPATH_JIT"}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "cache")
    args = ["plan", "high", "--no-plot", "--out", "r.json"]
    first = _child(args, env, tmp_path)
    assert "numba imported: False" in first.stdout
    assert WARMUP_NOTICE in first.stderr
    mark = Path(env["NUMBA_CACHE_DIR"]) / _warm.mark_path().name
    lock = mark.with_suffix(".warming")
    assert lock.exists() or mark.exists()
    assert main([*args[:-1], str(tmp_path / "here.json")]) == 0  # in process: compiled
    assert np.array_equal(read_path(tmp_path / "r.json").segments,
                          read_path(tmp_path / "here.json").segments)
    deadline = time.monotonic() + 480
    while lock.exists() and time.monotonic() < deadline:
        time.sleep(1.0)
    assert not lock.exists(), "the warm-up did not end"
    record = json.loads(mark.read_text())
    assert record["digest"] == _jit.kernel_digest().hex() and record["cache"]
    cached = _files(tmp_path / "cache")
    again = _child(args, env, tmp_path)
    assert "numba imported: True" in again.stdout
    assert WARMUP_NOTICE not in again.stderr
    assert _files(tmp_path / "cache") == cached  # loaded from the cache: nothing compiled
    off = _child(["plan", "medium", "--planner", "rrt", "--no-plot", "--out", "o.json"],
                 {**env, "FLYPATH_JIT": "off"}, tmp_path)
    assert "numba imported: False" in off.stdout and WARMUP_NOTICE not in off.stderr


def test_the_lazy_package_names_every_public_name_once():
    """``flypath/__init__.py`` imports its public names on first use: each of ``__all__`` has
    a home module that defines it (the names the type checker sees are the same), and a
    subpackage is still reached as an attribute, as when the package imported it eagerly."""
    import ast

    import flypath

    names = set(flypath.__all__)
    assert set(flypath._HOME) == names
    for name in names:
        assert getattr(flypath, name) is getattr(
            __import__(f"flypath.{flypath._HOME[name]}", fromlist=[name]), name)
    tree = ast.parse(Path(flypath.__file__).read_text())
    checked = {a.asname or a.name for node in ast.walk(tree) if isinstance(node, ast.If)
               for sub in node.body if isinstance(sub, ast.ImportFrom) for a in sub.names}
    assert checked == names
    code = ("import flypath, sys; w = flypath.world; print(w.__name__, 'numba' in sys.modules)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert run.stdout.split() == ["flypath.world", "True"]
    with pytest.raises(AttributeError):
        flypath.no_such_name  # noqa: B018


def test_the_exit_statuses_are_one_set():
    from flypath import cli
    from flypath.cli import common

    assert (cli.EXIT_OK, cli.EXIT_NO_PATH, cli.EXIT_BAD_INPUT) == \
        (common.EXIT_OK, common.EXIT_NO_PATH, common.EXIT_BAD_INPUT) == (0, 1, 2)
