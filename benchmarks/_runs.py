"""What the benchmarks share: running a city in a process of its own, writing their rows and
summaries, and reading them back."""

from __future__ import annotations

import argparse
import csv
import multiprocessing as mp
import platform
import resource
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")


def write_runs(out: Path, rows: list[dict[str, Any]]) -> None:
    """``out/runs.csv`` of ``rows`` (the columns every row has any of, in first-seen order),
    ``out`` made where missing."""
    out.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(out / "runs.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def in_own_process(fn: Callable[..., T], *args: Any) -> T:
    """``fn(*args)`` in a fresh (spawned) process of its own: its peak memory and its imports
    its own. ``fn`` must be a module-level function of the benchmark script."""
    with ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn")) as ex:
        return ex.submit(fn, *args).result()


def finish(out: Path, rows: list[dict[str, Any]], lines: list[str],
           figure: Callable[[list[dict[str, Any]], Path], None] | None = None,
           name: str = "time-vs-buildings.png") -> None:
    """A run's end: ``out/runs.csv`` (:func:`write_runs`), ``out/summary.md`` of ``lines``,
    the figure ``figure(rows, out / name)`` where given, and the summary printed."""
    write_runs(out, rows)
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    if figure is not None:
        figure(rows, out / name)
    print("\n".join(lines))


def buildings_figure(rows: list[dict[str, Any]], series: list[tuple[str, str, str]],
                     path: Path, ylabel: str, title: str, one_second: bool = True) -> None:
    """A log-log figure of each of ``series`` (``(key, label, marker)``: ``row[key]`` in
    seconds) against the rows' ``buildings``, a dotted line at 1 s where ``one_second``,
    written to ``path``."""
    import matplotlib  # noqa: PLC0415 - only the figures need it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for key, label, mark in series:
        have = [r for r in rows if key in r]
        ax.loglog([float(r["buildings"]) for r in have], [float(r[key]) for r in have], mark,
                  label=label, alpha=0.8)
    if one_second:
        ax.axhline(1.0, color="k", lw=0.6, ls=":")
    ax.set_xlabel("buildings")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def bound_polyline(sc: Any, margin: float | None = None) -> Any:
    """The benchmarks' lower bound of the scenario ``sc``: the navigation mesh's shortest
    polyline from its start to its goal around its true footprints offset by ``margin``
    (default: its safety margin), circles as 16-gons (a :class:`Polyline`)."""
    from flypath.spatial.navmesh import NavMesh  # noqa: PLC0415 - after the process starts
    from flypath.world.shortest import avoided_polygons  # noqa: PLC0415

    world = sc.world(0.0)
    polys = avoided_polygons(world.obstacles, margin=sc.safety_margin if margin is None
                             else margin, sides=16)
    return NavMesh.build(polys, world.lo, world.hi).polyline(sc.start, sc.goal)


def rss_mb() -> float:
    """The process's peak resident memory so far (MB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def one_shot(row: dict[str, object], key: str, sc: Any, world: Any, options: Any) -> Any:
    """A city's one-shot ``flyable`` query, as ``flypath plan`` answers it: a fresh
    :class:`flypath.city.City` of the scenario ``sc`` with ``options`` (its construction timed
    in), the corner angles measured before it forgotten, as a process's first query knows
    none. Writes into ``row`` under ``key``: ``_s`` (wall time), ``_ok``, ``_rss_mb`` (the peak
    memory after it) and, for a route, ``_length_m`` and ``_verified`` (``verify_path`` on
    ``world``, the true obstacles); returns the result."""
    from flypath.checking import verify_path  # noqa: PLC0415 - after the process starts
    from flypath.city import City  # noqa: PLC0415
    from flypath.geometry.corners import forget_unit_sharpness  # noqa: PLC0415
    from flypath.metrics import path_metrics  # noqa: PLC0415

    forget_unit_sharpness()
    t = time.perf_counter()
    res = City(sc, options=options).route(sc.start, sc.goal)
    row[f"{key}_s"] = time.perf_counter() - t
    row[f"{key}_ok"] = bool(res.success)
    row[f"{key}_rss_mb"] = rss_mb()
    if res.success:
        row[f"{key}_length_m"] = float(path_metrics(res.segments).length_m)
        row[f"{key}_verified"] = bool(verify_path(world, res.segments).ok)
    return res


def heading(title: str, cmd: str) -> list[str]:
    """A summary's first lines: ``title`` with the machine and the day, and the command that
    made it."""
    return [f"# {title} ({platform.node()}, {time.strftime('%Y-%m-%d')})", "", f"`{cmd}`", ""]


def median_text(rows: list[dict[str, Any]] | list[dict[str, object]], key: str,
                fmt: str = ".3g") -> str:
    """The median of ``key`` over the rows that have it, formatted (``"-"`` for none)."""
    v = [float(r[key]) for r in rows if key in r]  # type: ignore[arg-type]
    return f"{np.median(v):{fmt}}" if v else "-"


def read_runs(dirs: list[Path]) -> list[dict[str, object]]:
    """The rows of ``runs.csv`` in each of ``dirs``, one per city (``size_m``, ``seed``): a
    later directory's row wins; values as floats, ``True`` / ``False`` as booleans, empty
    cells left out."""
    kept: dict[tuple[float, float], dict[str, object]] = {}
    for d in dirs:
        with open(d / "runs.csv", newline="") as fh:
            for r in csv.DictReader(fh):
                kept[(float(r["size_m"]), float(r["seed"]))] = {
                    k: (v == "True" if v in ("True", "False") else float(v))
                    for k, v in r.items() if v != ""}
    return list(kept.values())


def replot(dirs: list[Path], out: Path, script: str,
           summary: Callable[[list[dict[str, object]], list[int], str], list[str]],
           figure: Callable[[list[dict[str, object]], Path], None]) -> None:
    """``script``'s ``--replot``: the rows of ``dirs`` (:func:`read_runs`) in one summary,
    ``out/all-sizes.md`` (``summary(rows, sizes, command)``, its third line the command) and
    one figure, ``out/time-vs-buildings-all.png`` (``figure(rows, path)``); the summary
    printed."""
    rows = read_runs(dirs)  # a later run of a city wins
    sizes = sorted({int(float(r["size_m"])) for r in rows})  # type: ignore[arg-type]
    cmd = f"python benchmarks/{script} --replot " + " ".join(str(d) for d in dirs)
    lines = summary(rows, sizes, cmd)
    lines[2] += " (the runs' own commands are in their summaries)"
    out.mkdir(parents=True, exist_ok=True)
    (out / "all-sizes.md").write_text("\n".join(lines) + "\n")
    figure(rows, out / "time-vs-buildings-all.png")
    print("\n".join(lines))


def add_replot(ap: argparse.ArgumentParser) -> None:
    """The ``--replot DIR ...`` option of :func:`replot`."""
    ap.add_argument("--replot", type=Path, nargs="+", default=None, metavar="DIR",
                    help="run nothing: read the runs.csv of these earlier runs (a city in "
                         "several: the last one's row) and write one summary and one figure of "
                         "them all under --out (all-sizes.md, time-vs-buildings-all.png)")
