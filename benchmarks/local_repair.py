"""Local repair against whole-route repair: flyable's first route across whole cities.

    python benchmarks/local_repair.py --sizes 1000 2000 --seeds 0 1 2 3 4 5 6 7 8 9 \
        --out docs/results/local-repair
    python benchmarks/local_repair.py --sizes 4000 --seeds 0 1 2 --out docs/results/local-repair-4km
    python benchmarks/local_repair.py --sizes 8000 --seeds 0 1 2 --global-seeds 0 \
        --out docs/results/local-repair-8km

Cities from ``flypath generate city --size S --seed s``, the default vehicle, the city's own
start and goal. Each city runs in a process of its own (its peak memory is its own), one step
after another, each variant from a fresh :class:`flypath.city.City`:

* **local** (now, ``FlyableOptions(repair="local")``, the default): the one-shot query (the
  first round's mesh built in it), then the peak memory so far; then the city's kept mesh
  with 4 landmarks (:meth:`City.keep_mesh`, timed as the *build*), its first query, the same
  query again (*warm*: the corner angles the first one measured kept, as they are for a
  process's later queries near the same streets), and the peak memory of build and queries;
* **global** (before, ``repair="global"``: every round searches from start to goal again, on
  a mesh cut from the first), one-shot and on a kept mesh, for the seeds in
  ``--global-seeds`` (all by default).

Every query but the *warm* one forgets the corner angles measured before it
(:func:`flypath.geometry.corners.forget_unit_sharpness` first), as the first query of a process
knows none (since the shipped table of the unit spiral's curvature rate, only corners sharper
than 3 rad are measured in a query). For each: the wall time, the repair rounds, the status,
the length over the lower bound (the mesh's shortest polyline around the lower bound's
polygons: the true footprints offset by the margin, circles as 16-gons; searched after the
queries, so that its own memory is not in theirs) and the exact
verification of the route (``verify_path`` on the true obstacles). Writes ``runs.csv``,
``summary.md`` and ``time-vs-buildings.png`` (log-log) under ``--out``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np
from _runs import (  # benchmarks/ on the path (run as a script)
    add_replot,
    bound_polyline,
    finish,
    heading,
    in_own_process,
    median_text,
    replot,
    rss_mb,
)
from tqdm import tqdm


def _timed(city: Any, sc: Any, fresh: bool = True) -> tuple[Any, float]:
    """One query, timed; ``fresh``: with its corner angles measured in it (as in a process's
    first query), not taken from the queries before."""
    from flypath.geometry.corners import forget_unit_sharpness

    if fresh:
        forget_unit_sharpness()
    t = time.perf_counter()
    res = city.route(sc.start, sc.goal)
    return res, time.perf_counter() - t


def _record(row: dict[str, object], key: str, res: Any, dt: float, world: Any) -> None:
    from flypath.checking import verify_path
    from flypath.metrics import path_metrics

    row[f"{key}_s"] = dt
    row[f"{key}_rounds"] = res.stats.get("rounds", res.iterations)
    row[f"{key}_ok"] = bool(res.success)
    if res.success:
        row[f"{key}_length_m"] = float(path_metrics(res.segments).length_m)
        row[f"{key}_verified"] = bool(verify_path(world, res.segments).ok)


def _run(size: int, seed: int, with_global: bool) -> dict[str, object]:
    from flypath.city import City
    from flypath.planners.flyable import FlyableOptions
    from flypath.world.generate import generate_city

    # compiled kernels loaded (from numba's cache) before anything is timed: a city searched
    # on a mesh (with landmarks, cuts and local repair) of both variants
    warm = generate_city(size=800, seed=99)
    for opts in (FlyableOptions(), FlyableOptions(repair="global")):
        w = City(warm, options=opts)
        w.route(warm.start, warm.goal)
        w.keep_mesh()
        w.route(warm.start, warm.goal)
    sc = generate_city(size=size, seed=seed)
    row: dict[str, object] = {"size_m": size, "seed": seed, "buildings": len(sc.obstacles)}
    true_world = sc.world()
    row["rss_start_mb"] = rss_mb()
    res, dt = _timed(City(sc), sc)
    _record(row, "local", res, dt, true_world)
    row["local_rss_mb"] = rss_mb()
    city = City(sc)
    t = time.perf_counter()
    city.keep_mesh()
    row["kept_build_s"] = time.perf_counter() - t
    res, dt = _timed(city, sc)
    _record(row, "local_kept", res, dt, true_world)
    res, dt = _timed(city, sc, fresh=False)
    _record(row, "local_warm", res, dt, true_world)
    row["kept_rss_mb"] = rss_mb()
    del city
    if with_global:
        opts = FlyableOptions(repair="global")
        res, dt = _timed(City(sc, options=opts), sc)
        _record(row, "global", res, dt, true_world)
        city = City(sc, options=opts)
        city.keep_mesh()
        res, dt = _timed(city, sc)
        _record(row, "global_kept", res, dt, true_world)
        del city
    # the lower bound last: its search without landmarks (1.2 million nodes at 8 km) would
    # otherwise stand in the peak memory of the queries above
    bound = bound_polyline(sc).length
    row["bound_m"] = bound
    for key, _ in COLUMNS:
        if f"{key}_length_m" in row:
            row[f"{key}_over_bound"] = float(row[f"{key}_length_m"]) / bound  # type: ignore[arg-type]
    row["bound_rss_mb"] = rss_mb()
    return row


COLUMNS = (("local", "local, one-shot"), ("local_kept", "local, kept mesh: query"),
           ("local_warm", "local, kept mesh: query again"), ("global", "global, one-shot"),
           ("global_kept", "global, kept mesh: query"))


def _summary(rows: list[dict[str, object]], sizes: list[int], cmd: str) -> list[str]:
    lines = [*heading("Local repair against whole-route repair", cmd),
             "Medians over the seeds (wall clock, one process per city, 2 cores, the default "
             "vehicle); routes: found / verified of the seeds run; rounds: the median repair "
             "rounds; length over the lower bound; peak RSS: the city's process (the "
             "warm-up city and the generated city in it) after the one-shot local query, and "
             "after the kept mesh's build and queries (the lower bound is searched after "
             "them).", "",
             "| city | buildings | seeds | variant | time | rounds | routes | length / bound |",
             "|---|---|---|---|---|---|---|---|"]

    med = median_text
    for size in sizes:
        rs = [r for r in rows if r["size_m"] == size]
        head = f"| {size / 1000:g} km | {med(rs, 'buildings', '.0f')} |"
        lines.append(f"{head} {len(rs)} | kept mesh: build (4 landmarks) | "
                     f"{med(rs, 'kept_build_s')} s | | | |")
        for key, label in COLUMNS:
            have = [r for r in rs if f"{key}_s" in r]
            if not have:
                continue
            ok = sum(bool(r.get(f"{key}_ok")) for r in have)
            ver = sum(bool(r.get(f"{key}_verified")) for r in have)
            lines.append(f"{head} {len(have)} | {label} | {med(have, f'{key}_s')} s | "
                         f"{med(have, f'{key}_rounds', '.0f')} | {ok}/{len(have)}, {ver} "
                         f"verified | {med(have, f'{key}_over_bound', '.4f')} |")
    lines += ["", "| city | peak RSS, one-shot local (MB) | peak RSS, kept mesh (MB) |",
              "|---|---|---|"]
    for size in sizes:
        rs = [r for r in rows if r["size_m"] == size]
        lines.append(f"| {size / 1000:g} km | {med(rs, 'local_rss_mb', '.0f')} | "
                     f"{med(rs, 'kept_rss_mb', '.0f')} |")
    return lines


def _figure(rows: list[dict[str, object]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    b = np.array([float(r["buildings"]) for r in rows])  # type: ignore[arg-type]
    marks = {"local": "o", "local_kept": "s", "local_warm": "^", "global": "x",
             "global_kept": "+"}
    for key, label in COLUMNS:
        sel = [i for i, r in enumerate(rows) if f"{key}_s" in r]
        if sel:
            ax.loglog(b[sel], [float(rows[i][f"{key}_s"]) for i in sel],  # type: ignore[arg-type]
                      marks[key], label=label, alpha=0.8)
    sel = [i for i, r in enumerate(rows) if "kept_build_s" in r]
    ax.loglog(b[sel], [float(rows[i]["kept_build_s"]) for i in sel], ".",  # type: ignore[arg-type]
              color="grey", label="kept mesh: build with 4 landmarks")
    ax.axhline(1.0, color="k", lw=0.6, ls=":")
    ax.set_xlabel("buildings")
    ax.set_ylabel("time to the first route (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--global-seeds", type=int, nargs="*", default=None,
                    help="the seeds the global variants run for (default: all)")
    ap.add_argument("--out", type=Path, default=Path("docs/results/local-repair"))
    add_replot(ap)
    args = ap.parse_args()
    if args.replot:
        replot(args.replot, args.out, "local_repair.py", _summary, _figure)
        return
    glob = set(args.seeds if args.global_seeds is None else args.global_seeds)
    rows = [in_own_process(_run, size, seed, seed in glob) for size, seed in
            tqdm([(s, k) for s in args.sizes for k in args.seeds], desc="cities")]
    cmd = "python benchmarks/local_repair.py " + " ".join(
        ["--sizes", *map(str, args.sizes), "--seeds", *map(str, args.seeds)]
        + ([] if args.global_seeds is None else
           ["--global-seeds", *map(str, args.global_seeds)]))
    finish(args.out, rows, _summary(rows, args.sizes, cmd), _figure)


if __name__ == "__main__":
    main()
