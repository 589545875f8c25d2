"""The warm-up: ``python -m flypath.cli.warmup`` compiles the kernels that the command line's
jobs use into numba's cache and writes the warm mark (:mod:`flypath._warm`). The command line
starts it in the background after a run on the plain kernels while the compiled ones were not
built; it can also be run by hand (for instance in an image build, so that no run waits: set
``NUMBA_CACHE_DIR`` there, so that the cache and the mark are where every user finds them). By
hand it says what it did, or why it failed, in one line, and uses the compiled kernels whatever
``FLYPATH_JIT`` says."""

from __future__ import annotations

import contextlib
import json
import os
import platform
import sys
import tempfile
from pathlib import Path

from flypath import _warm
from flypath.cli import main

__all__ = ["WARM_JOBS", "warm_up"]


WARM_JOBS = (
    ["plan", "medium", "--no-plot"],
    ["plan", "irregular", "--no-plot"],
    ["fly", "popup", "--no-plot"],
    ["plan", "medium", "--planner", "rrt", "--no-plot", "--max-iter", "300"],
    ["plan", "medium", "--planner", "theta-rrt", "--no-plot", "--max-iter", "300"],
    ["plan", "medium", "--planner", "bezier-rrt", "--no-plot", "--max-iter", "300"],
)
"""What the warm-up runs: the default planner on boxes and circles, on polygons and in a flight
that re-plans, and the baselines whose checks compile kernels of their own (line checks, the
Theta* grid, the paper's sampled check); between them every kernel the bundled scenes use.
A job's exit status is not looked at (a baseline may find no route in its budget)."""


def warm_up(mark: Path | None = None) -> Path:
    """Compile the kernels the :data:`WARM_JOBS` need into numba's cache and write the warm
    mark ``mark`` (default :func:`flypath._warm.mark_path`, taken before the jobs run: the
    kernels they compiled) atomically; returns its path. Raises what the jobs raise."""
    from flypath import _jit

    mark = _warm.mark_path() if mark is None else mark
    if not _jit.CACHE_ON_DISK:
        raise RuntimeError("numba keeps no cache on disk here: nothing to warm")
    with tempfile.TemporaryDirectory(prefix="flypath-warm-") as tmp:
        for job in WARM_JOBS:
            out = ["--out", os.path.join(tmp, "out.json")]
            with open(os.devnull, "w") as sink, contextlib.redirect_stdout(sink), \
                    contextlib.redirect_stderr(sink):
                main([*job, *out])
    folders = [f for f in _jit.cache_folders() if any(Path(f).glob("*.nbi"))]
    if not folders:
        raise RuntimeError("the warm-up jobs left nothing in numba's cache")
    mark.parent.mkdir(parents=True, exist_ok=True)
    record = {"digest": _jit._family_stamp().hex(), "python": platform.python_version(),
              "numba": _jit.numba.__version__, "cache": folders}
    fd, tmp_name = tempfile.mkstemp(dir=mark.parent, prefix=mark.name, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(record, fh, indent=1)
    os.replace(tmp_name, mark)
    return mark


def _main(argv: list[str]) -> int:  # pragma: no cover - a process of its own (test_warm runs it)
    """At low priority. ``--lock PATH``: the command line took the warm-up lock for this process
    (:func:`flypath._warm.start_warmup`); it is removed when done. Exit status 1 when the
    warm-up failed: no mark is written, and the error is left in
    :func:`flypath._warm.failed_path` so that no run starts another."""
    os.environ[_warm.JIT_ENV] = "on"  # before anything imports the kernels
    lock = Path(argv[argv.index("--lock") + 1]) if "--lock" in argv else None
    mark, failed = _warm.mark_path(), _warm.failed_path()  # the kernels as they are now
    with contextlib.suppress(AttributeError, OSError):
        os.nice(10)
    try:
        warm_up(mark)
        failed.unlink(missing_ok=True)
        print(f"flypath: kernels compiled and cached; warm mark {mark}")
        return 0
    except Exception as exc:  # noqa: BLE001 - said in one line and left in the failed file
        with contextlib.suppress(OSError):
            failed.write_text(f"{type(exc).__name__}: {exc}\n")
        print(f"flypath: warm-up failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    finally:
        if lock is not None:
            lock.unlink(missing_ok=True)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main(sys.argv[1:]))
