"""Flyable routes across whole cities: repair rounds that cut the mesh against rounds that
rebuild it, and a city whose mesh (with landmarks) is built once.

    python benchmarks/city_routes.py --sizes 1000 2000 4000 --seeds 0 1 2 \
        --out docs/results/city-routes
    python benchmarks/city_routes.py --sizes 8000 --seeds 0 --out docs/results/city-routes-8km

Cities from ``flypath generate city --size S --seed s``, the default vehicle, the city's own
start and goal. Per city, in this process, one after another, each from a fresh
:class:`flypath.city.City`, every round searching from start to goal (``FlyableOptions(repair=
"global")``; ``benchmarks/local_repair.py`` measures the default, local repair, against it):

* **rebuild** (before): ``flyable``'s first route with every repair round triangulating the
  city again and no landmark (what it did before ``flypath.spatial.meshcut``: the cut is made to
  fail, which falls back to exactly that);
* **cut** (now): the same query as it runs today, one-shot: the first round's mesh built in the
  query, the later rounds cutting their grown polygons out of it (and, after a first search of
  ``SWEEP_NODES`` nodes or more, the goal's distances as a landmark);
* **kept mesh**: :meth:`City.keep_mesh` (the default polygons' mesh and 4 landmarks, timed as
  the *build*) and then the query alone.

For each: the wall time, the repair rounds, the status, the length over the lower bound (the
mesh's shortest polyline around the lower bound's polygons) and the exact verification of the
route (``verify_path`` on the true obstacles). Writes ``runs.csv``, ``summary.md`` and
``time-vs-buildings.png`` (log-log) under ``--out``.
"""

from __future__ import annotations

import argparse
import math
import resource
import time
from pathlib import Path
from typing import Any

import numpy as np
from _runs import (  # benchmarks/ on the path (run as a script)
    add_replot,
    bound_polyline,
    heading,
    median_text,
    replot,
    write_runs,
)
from tqdm import tqdm

VARIANTS = ("rebuild", "cut", "kept")


def _route(city: Any, sc: Any, variant: str) -> tuple[Any, float]:
    from flypath.planners import flyable as fl

    if variant != "rebuild":
        t = time.perf_counter()
        return city.route(sc.start, sc.goal), time.perf_counter() - t
    cut, sweep = fl.cut, fl.SWEEP_NODES
    fl.cut, fl.SWEEP_NODES = (lambda *a: None), math.inf  # type: ignore[assignment]
    try:
        t = time.perf_counter()
        return city.route(sc.start, sc.goal), time.perf_counter() - t
    finally:
        fl.cut, fl.SWEEP_NODES = cut, sweep


def _run(size: int, seed: int) -> dict[str, object]:
    from flypath.checking import verify_path
    from flypath.city import City
    from flypath.metrics import path_metrics
    from flypath.planners.flyable import FlyableOptions
    from flypath.world.generate import generate_city

    sc = generate_city(size=size, seed=seed)
    row: dict[str, object] = {"size_m": size, "seed": seed, "buildings": len(sc.obstacles)}
    bound = bound_polyline(sc).length
    row["bound_m"] = bound
    true_world = sc.world()
    for v in VARIANTS:
        city = City(sc, options=FlyableOptions(repair="global"))
        if v == "kept":
            t = time.perf_counter()
            city.keep_mesh()
            row["kept_build_s"] = time.perf_counter() - t
        res, dt = _route(city, sc, v)
        row[f"{v}_s"] = dt
        row[f"{v}_rounds"] = res.stats.get("rounds", res.iterations)
        row[f"{v}_ok"] = bool(res.success)
        if res.success:
            row[f"{v}_over_bound"] = float(path_metrics(res.segments).length_m) / bound
            row[f"{v}_verified"] = not verify_path(true_world, res.segments).collides
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return row


def _summary(rows: list[dict[str, object]], sizes: list[int], seeds: list[int]) -> list[str]:
    lines = [*heading("Flyable routes across whole cities", "python benchmarks/city_routes.py "
                      + " ".join(["--sizes", *map(str, sizes), "--seeds", *map(str, seeds)])),
             "Medians over the seeds (wall clock, one process, 2 cores, the default vehicle); "
             "routes: found / verified of the seeds; rounds: the median repair rounds.", "",
             "| city | buildings | rebuild (before) | rounds | routes | cut (now) | rounds | "
             "routes | kept mesh: build | query alone | routes | length / bound (cut) | "
             "peak RSS MB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    med = median_text
    def found(rs: list[dict[str, object]], v: str) -> str:
        ok = sum(bool(r.get(f"{v}_ok")) for r in rs)
        ver = sum(bool(r.get(f"{v}_verified")) for r in rs)
        return f"{ok}/{len(rs)}, {ver} verified"

    for size in sizes:
        rs = [r for r in rows if r["size_m"] == size]
        lines.append(
            f"| {size / 1000:g} km | {med(rs, 'buildings', '.0f')} | {med(rs, 'rebuild_s')} s | "
            f"{med(rs, 'rebuild_rounds', '.0f')} | {found(rs, 'rebuild')} | {med(rs, 'cut_s')} s "
            f"| {med(rs, 'cut_rounds', '.0f')} | {found(rs, 'cut')} | "
            f"{med(rs, 'kept_build_s')} s | {med(rs, 'kept_s')} s | {found(rs, 'kept')} | "
            f"{med(rs, 'cut_over_bound', '.4f')} | {med(rs, 'peak_rss_mb', '.0f')} |")
    return lines


def _replotted(rows: list[dict[str, object]], sizes: list[int], cmd: str) -> list[str]:
    """:func:`_summary` of earlier runs' ``rows`` with ``cmd`` as its command line."""
    lines = _summary(rows, sizes, sorted({int(float(r["seed"])) for r in rows}))  # type: ignore[arg-type]
    lines[2] = f"`{cmd}`"
    return lines


def _figure(rows: list[dict[str, object]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    b = np.array([float(r["buildings"]) for r in rows])  # type: ignore[arg-type]
    for key, label in [("rebuild_s", "flyable, rounds rebuild the mesh (before)"),
                       ("cut_s", "flyable, rounds cut the mesh (now)"),
                       ("kept_s", "flyable on a kept mesh with landmarks (query)"),
                       ("kept_build_s", "kept mesh: build with 4 landmarks")]:
        sel = [i for i, r in enumerate(rows) if key in r]
        if sel:
            ax.loglog(b[sel], [float(rows[i][key]) for i in sel], "o", label=label)  # type: ignore[arg-type]
    ax.set_xlabel("buildings")
    ax.set_ylabel("time to the first route (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 4000])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--out", type=Path, default=Path("docs/results/city-routes"))
    add_replot(ap)
    args = ap.parse_args()
    if args.replot:
        replot(args.replot, args.out, "city_routes.py", _replotted, _figure)
        return
    _run(1000, 99)  # compiles what the routes need, untimed
    rows = [_run(size, seed) for size, seed in
            tqdm([(s, k) for s in args.sizes for k in args.seeds], desc="cities")]
    write_runs(args.out, rows)
    lines = _summary(rows, args.sizes, args.seeds)
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    _figure(rows, args.out / "time-vs-buildings.png")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
