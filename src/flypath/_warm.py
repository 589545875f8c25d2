"""Which kernels a command-line run uses, and the warm-up that compiles them out of its way.

Compiling flypath's kernels with numba takes 10-20 s of CPU, once per install (they are cached
after), and even cached ones cost about half a second per run (importing numba, loading them).
A small job does not need them: the bundled scenes plan in about a second on the plain numpy
kernels, with the same routes (the numba-free lane of the tests checks that every planner gives
the same route both ways). So, before the command line imports anything that compiles,
:func:`choose_kernels` decides:

- ``FLYPATH_JIT=on`` (or ``off``) in the environment: compiled kernels always, or never.
- Then, compiled: a run that asks for the numba backend, a wall-clock budget
  (:data:`TIMED_FLAGS`: its route would depend on the kernels' speed) or more iterations than
  :data:`DEFAULT_MAX_ITER`; and nothing is chosen where numba cannot be imported or
  ``NUMBA_DISABLE_JIT`` is set.
- ``flypath plan`` with the default planner on a scene of at most :data:`TINY_SCENE_SHAPES`
  obstacles (and :data:`TINY_SCENE_VERTICES` polygon corners): plain kernels, always (faster
  than loading the compiled ones; ``benchmarks/first_run.py`` measures both).
- Otherwise the compiled kernels when they are built and cached for this machine (the *warm
  mark*, below, says so).
- Otherwise (the first runs after installing or upgrading), ``plan`` or ``fly`` on a scene of
  at most :data:`SMALL_SCENE_SHAPES` obstacles and :data:`SMALL_SCENE_VERTICES` corners: plain
  kernels; a larger job compiles in the run itself (saying so on a terminal).

After a run on the plain kernels while they are not built, the command line starts the warm-up
(:func:`start_warmup`, :mod:`flypath.cli.warmup`): a process of its own, at low priority, that
compiles the kernels of the bundled scenes' plans and flights into numba's cache and then writes
the warm mark. It says so in one line on stderr.

The warm mark is a small file named after :func:`kernel_digest` (so that changing a kernel
module, or upgrading, makes it stale) in :func:`mark_dir`; it lists numba's cache folders it
filled, and counts only while they still hold cache indexes (deleting the ``__pycache__``
folders makes the next run cold again).

This module imports neither numba nor the rest of flypath: the command line asks it before the
choice is made.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from flypath._kernel_files import JIT_ENV, jit_setting, kernel_digest

__all__ = ["SMALL_SCENE_SHAPES",
           "SMALL_SCENE_VERTICES", "TINY_SCENE_SHAPES", "TINY_SCENE_VERTICES",
           "mark_dir", "mark_path", "is_warm", "scene_size",
           "kernels_for", "choose_kernels", "lock_path", "start_warmup"]

SMALL_SCENE_SHAPES = 100
"""Obstacles (pop-ups included) a scene may have for a cold run to skip compiling."""

SMALL_SCENE_VERTICES = 2000
"""Polygon corners, over all polygons, a scene may have for a cold run to skip compiling."""

SMALL_COMMANDS = ("plan", "fly")
"""Commands whose small jobs run on the plain kernels while the cache is cold."""

TINY_SCENE_SHAPES = 20
"""Obstacles a scene may have for ``plan`` with the default planner to run on the plain
kernels even when the compiled ones are cached."""

TINY_SCENE_VERTICES = 200
"""Polygon corners, over all polygons, for the same."""

DEFAULT_SCENES = {"plan": "medium", "fly": "popup"}
"""The scene each command of :data:`SMALL_COMMANDS` plans on when none is named."""

DEFAULT_PLANNER = "flyable"
"""The command line's default planner (:data:`flypath.planners.DEFAULT_PLANNER`; a test keeps
them equal: this module imports nothing of flypath)."""

STALE_LOCK_S = 1800.0
"""A warm-up lock older than this is taken to be left by a warm-up that died."""

PACKAGE = Path(os.path.dirname(os.path.abspath(__file__)))


def mark_dir() -> Path:
    """Where the warm mark lives: ``NUMBA_CACHE_DIR`` when set (numba caches there too), else
    flypath's folder in the user's cache (``$XDG_CACHE_HOME/flypath``, ``~/.cache/flypath``)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "flypath"


def mark_path() -> Path:
    """The warm mark of the installed kernels (see the module docstring)."""
    return mark_dir() / f"kernels-{kernel_digest().hex()[:20]}.json"


def _numba_version() -> str | None:
    """The installed numba's version from its ``dist-info`` folder's name (``importlib.metadata``
    costs 0.14 s to import, half a small run's start); None where there is none to read."""
    try:
        spec = importlib.util.find_spec("numba")
    except (ImportError, ValueError, AttributeError):
        return None
    if spec is None or spec.origin is None:
        return None
    found = sorted(Path(spec.origin).parent.parent.glob("numba-*.dist-info"))
    return found[-1].name[len("numba-"):-len(".dist-info")] if len(found) == 1 else None


def _numba_importable() -> bool:
    """Whether ``import numba`` would find it (without importing it)."""
    try:
        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError, AttributeError):  # e.g. sys.modules["numba"] = None
        return False


def is_warm() -> bool:
    """True when the warm-up compiled these kernels, for this Python and this numba, and
    numba's cache folders it filled still hold this Python's cache indexes."""
    try:
        record = json.loads(mark_path().read_text())
        folders = [Path(f) for f in record["cache"]]
        version = _numba_version()
        same = record["python"] == platform.python_version() and \
            (version is None or record["numba"] == version)
    except (OSError, ValueError, KeyError, TypeError):
        return False
    tag = f"*.py{sys.version_info.major}{sys.version_info.minor}.nbi"
    return same and bool(folders) and all(any(f.glob(tag)) for f in folders)


BOOL_FLAGS = ("--no-plot", "--timings", "--3d", "-h", "--help")
"""The flags of ``plan`` and ``fly`` that take no value (a test keeps this list complete); the
word after any other flag written without ``=`` is its value, never the scene."""

DEFAULT_MAX_ITER = 5000
"""The command line's default iteration budget (:data:`flypath.planners.DEFAULT_MAX_ITER`; a
test keeps them equal): a run asking for more uses the compiled kernels."""

TIMED_FLAGS = ("--time-limit", "--time-budget", "--replan-time-budget")
"""Wall-clock budgets: with one the route depends on how fast the kernels run, so such a run
uses the compiled kernels (the same as any other run's)."""


def _scene_file(words: Sequence[str]) -> Path | None:
    """The scene a ``plan``/``fly`` command line names: the first word after the command that
    is a bundled scene's name or an existing file (not the value of a flag that takes a file),
    else the command's default scene (a word that is neither is a flag's value, or a file the
    run will say is missing)."""
    for k, word in enumerate(words[1:], start=1):
        before = words[k - 1]
        if word.startswith("-") or (before.startswith("-") and "=" not in before
                                    and before not in BOOL_FLAGS):
            continue
        bundled = PACKAGE / "data" / "scenarios" / f"{word}.json"
        if bundled.is_file():
            return bundled
        if os.path.isfile(word):
            return Path(word)
    default = PACKAGE / "data" / "scenarios" / f"{DEFAULT_SCENES[words[0]]}.json"
    return default if default.is_file() else None


def _flag_value(words: Sequence[str], flag: str) -> str | None:
    """The value of ``flag`` on the command line (``--flag VALUE`` or ``--flag=VALUE``, the
    first one); None when it is not there."""
    for k, word in enumerate(words):
        if word == flag and k + 1 < len(words):
            return words[k + 1]
        if word.startswith(flag + "="):
            return word.split("=", 1)[1]
    return None


def _corners(shape: object) -> int:
    if not isinstance(shape, dict):
        return 0
    return len(shape.get("points", [])) + sum(len(h) for h in shape.get("holes", []))


def _max_iter(words: Sequence[str]) -> float:
    value = _flag_value(words, "--max-iter")
    if value is None:
        return DEFAULT_MAX_ITER
    try:
        return float(value)
    except ValueError:
        return math.inf  # the run says what is wrong with it


def scene_size(words: Sequence[str]) -> tuple[int, int] | None:
    """(obstacles with the pop-ups and the no-fly zones, polygon corners with holes and the
    keep-in boundary) of the scene a ``plan``/``fly`` command line names; None for other
    commands and for scenes that do not read as JSON."""
    if not words or words[0] not in SMALL_COMMANDS:
        return None
    path = _scene_file(words)
    if path is None:
        return None
    try:
        scene = json.loads(path.read_text())
        shapes = list(scene["obstacles"]) + list(scene.get("zones", []))
        for event in scene.get("events", []):
            shapes += list(event.get("obstacles", [event.get("obstacle")]))
        corners = sum(map(_corners, shapes)) + _corners(scene.get("boundary"))
    except (OSError, ValueError, KeyError, AttributeError, TypeError):
        return None  # not a scene file: the run reads it (and says what is wrong)
    return len(shapes), corners


def kernels_for(words: Sequence[str], warm: bool) -> str:
    """``"plain"`` or ``"compiled"``: the kernels the command line ``words`` (after
    ``flypath``) runs on, given whether the compiled ones are cached (``warm``); the rules of
    the module docstring."""
    size = scene_size(words)
    if size is None or any("numba" in w for w in words) or _max_iter(words) > DEFAULT_MAX_ITER \
            or any(w.split("=", 1)[0] in TIMED_FLAGS for w in words):
        return "compiled"  # unknown; the numba backend asked for; a larger or timed budget
    shapes, corners = size
    planner = _flag_value(words, "--planner")
    if words[0] == "plan" and planner in (None, DEFAULT_PLANNER) and \
            shapes <= TINY_SCENE_SHAPES and corners <= TINY_SCENE_VERTICES:
        return "plain"
    if not warm and shapes <= SMALL_SCENE_SHAPES and corners <= SMALL_SCENE_VERTICES:
        return "plain"
    return "compiled"


def choose_kernels(words: Sequence[str]) -> str:
    """Decide, before flypath's kernels are imported, which kernels this command-line run uses
    (:func:`kernels_for`); for the plain ones, set ``FLYPATH_JIT=off`` for this process. Returns
    ``"cold"`` (plain, and the compiled kernels are not built: start :func:`start_warmup` after
    the run), ``"plain"`` (plain, the compiled ones are built) or ``""`` (as flypath is:
    compiled kernels, or the kernels are already imported, or ``FLYPATH_JIT`` decides)."""
    if "flypath._jit" in sys.modules or jit_setting() != "auto":
        return ""
    if not _numba_importable() or os.environ.get("NUMBA_DISABLE_JIT"):
        return ""  # nothing to choose (and nothing to warm up): the kernels run as Python
    warm = is_warm()
    if kernels_for(words, warm) != "plain":
        return ""
    os.environ[JIT_ENV] = "off"
    return "plain" if warm else "cold"


def lock_path() -> Path:
    """The file a warm-up under way holds (its process id; removed when it ends)."""
    return mark_path().with_suffix(".warming")


def failed_path() -> Path:
    """The file a failed warm-up leaves (its error): no other is started for these kernels
    until it is removed (``python -m flypath.cli.warmup`` says why, and removes it when it
    succeeds)."""
    return mark_path().with_suffix(".failed")


def _stale(lock: Path) -> bool:
    """True when ``lock`` was left by a warm-up that is gone: its process no longer runs, or
    it is older than :data:`STALE_LOCK_S`."""
    try:
        pid = int(lock.read_text() or 0)
        if time.time() - lock.stat().st_mtime > STALE_LOCK_S:
            return True
    except (OSError, ValueError):
        return False  # gone already, or being written: not ours to take
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:
        return False  # it runs, under another user
    return False


def start_warmup() -> bool:
    """Start the warm-up (:func:`flypath.cli.warmup.warm_up`) in a process of its own (its own
    session, no terminal, output discarded) unless one is under way or one failed for these
    kernels; False when none was started (that, or no folder for the warm mark can be
    written). The lock holds the warm-up's process id."""
    lock = lock_path()
    if failed_path().exists():
        return False
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
        if lock.exists() and _stale(lock):
            lock.unlink(missing_ok=True)
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except OSError:
        return False
    env = {k: v for k, v in os.environ.items() if k != JIT_ENV}
    env[JIT_ENV] = "on"
    try:
        child = subprocess.Popen([sys.executable, "-m", "flypath.cli.warmup", "--lock",
                                  str(lock)], env=env, stdin=subprocess.DEVNULL,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 start_new_session=True, close_fds=True)
    except OSError:
        os.close(fd)
        lock.unlink(missing_ok=True)
        return False
    os.write(fd, str(child.pid).encode())
    os.close(fd)
    return True
