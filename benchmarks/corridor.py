"""A city's one-shot route, its first search in a corridor against the whole map's mesh.

    python benchmarks/corridor.py --sizes 1000 2000 4000 8000 --seeds 0 1 2 3 4 5 6 7 8 9 \
        --out docs/results/corridor

Cities from ``flypath generate city --size S --seed s``, the default vehicle, the city's own
start and goal. Each city runs in a process of its own (its peak memory its own), after a
warm-up city (the kernels' first load not timed): the *one-shot* query, as ``flypath plan``
answers it (a fresh :class:`flypath.city.City`, nothing built before; the city's own
construction, its world and the footprints' pieces, counted in), first with the default
options (the first search in the 200 m corridor about the trip,
``FlyableOptions(corridor=200)``), then on the whole map's mesh (``corridor=0``), the peak
memory after each. For each: the wall time, the corridor taken (0: the whole map), the
status, the length over the lower bound (the mesh's shortest polyline around the true
footprints offset by the margin, circles as 16-gons; searched last, so that its own memory
is not in the queries'), and the exact verification (``verify_path`` on the true obstacles).
Every query forgets the corner angles measured before it
(:func:`flypath.geometry.corners.forget_unit_sharpness`), as a process's first query knows
none. Writes ``runs.csv``, ``summary.md`` and ``time-vs-buildings.png`` (log-log) under
``--out``; ``--draw SIZE SEED`` draws that city's two routes and the corridor
(``corridor-route.png``, nothing timed).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from _runs import (  # benchmarks/ on the path (run as a script)
    bound_polyline,
    buildings_figure,
    finish,
    heading,
    in_own_process,
    median_text,
    one_shot,
)
from tqdm import tqdm

VARIANTS = (("corridor", "first search in a corridor (default)", 200.0),
            ("whole", "first search on the whole map's mesh", 0.0))


def _run(size: int, seed: int) -> dict[str, object]:
    from flypath.city import City
    from flypath.planners.flyable import FlyableOptions
    from flypath.world.generate import generate_city

    warm = generate_city(size=800, seed=99)
    for _, _, half in VARIANTS:
        City(warm, options=FlyableOptions(corridor=half)).route(warm.start, warm.goal)
    sc = generate_city(size=size, seed=seed)
    row: dict[str, object] = {"size_m": size, "seed": seed, "buildings": len(sc.obstacles)}
    world = sc.world()
    for key, _, half in VARIANTS:
        res = one_shot(row, key, sc, world, FlyableOptions(corridor=half))
        if res.success:
            row[f"{key}_corridor_m"] = float(res.stats.get("corridor_m", 0.0))  # type: ignore[arg-type]
    bound = bound_polyline(sc).length
    row["bound_m"] = bound
    for key, _, _ in VARIANTS:
        if f"{key}_length_m" in row:
            row[f"{key}_over_bound"] = float(row[f"{key}_length_m"]) / bound  # type: ignore[arg-type]
    if "corridor_length_m" in row and "whole_length_m" in row:
        row["length_ratio"] = float(row["corridor_length_m"]) / float(  # type: ignore[arg-type]
            row["whole_length_m"])  # type: ignore[arg-type]
    return row


def _summary(rows: list[dict[str, object]], sizes: list[int], cmd: str) -> list[str]:
    lines = [*heading("One-shot routes: a corridor against the whole map", cmd),
             "Medians over the seeds (wall clock, one process per city, 2 cores, the default "
             "vehicle; the city's construction counted in); routes: found / exactly "
             "verified; corridor: the half-width the first search took (the most of the "
             "seeds; 0: the whole map); peak RSS: the process after that query (the "
             "corridor's runs first).", "",
             "| city | buildings | seeds | first search | time (largest) | corridor | routes "
             "| length / bound | length / whole map's (largest) | peak RSS MB |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    med = median_text
    for size in sizes:
        rs = [r for r in rows if r["size_m"] == size]
        head = f"| {size / 1000:g} km | {med(rs, 'buildings', '.0f')} | {len(rs)} |"
        for key, label, _ in VARIANTS:
            have = [r for r in rs if f"{key}_s" in r]
            ok = sum(bool(r.get(f"{key}_ok")) for r in have)
            ver = sum(bool(r.get(f"{key}_verified")) for r in have)
            worst = max(float(r[f"{key}_s"]) for r in have)  # type: ignore[arg-type]
            taken = max((float(r[f"{key}_corridor_m"]) for r in have  # type: ignore[arg-type]
                         if f"{key}_corridor_m" in r), default=0.0)
            ratio = ""
            if key == "corridor":
                top = max((float(r["length_ratio"]) for r in have  # type: ignore[arg-type]
                           if "length_ratio" in r), default=float("nan"))
                ratio = f"{med(have, 'length_ratio', '.4f')} ({top:.4f})"
            lines.append(f"{head} {label} | {med(have, f'{key}_s')} s ({worst:.3g} s) | "
                         f"{taken:g} m | {ok}/{len(have)}, {ver} verified | "
                         f"{med(have, f'{key}_over_bound', '.4f')} | {ratio} | "
                         f"{med(have, f'{key}_rss_mb', '.0f')} |")
    return lines


def _figure(rows: list[dict[str, object]], path: Path) -> None:
    series = [(f"{key}_s", label, mark)
              for (key, label, _), mark in zip(VARIANTS, ("o", "x"), strict=True)]
    buildings_figure(rows, series, path, "one-shot time to the first route (s)",  # type: ignore[arg-type]
                     "flyable on generated cities, 1-8 km")


def _draw(size: int, seed: int, path: Path) -> None:
    """City ``(size, seed)``: both routes and the corridor the first search took."""
    from matplotlib.figure import Figure

    from flypath.city import City
    from flypath.metrics import path_metrics
    from flypath.planners.flyable import FlyableOptions
    from flypath.plotting.routes import plot_path
    from flypath.plotting.world import plot_world
    from flypath.spatial.corridor import corridor
    from flypath.world.generate import generate_city

    sc = generate_city(size=size, seed=seed)
    fig = Figure(figsize=(8, 8), layout="constrained")
    ax = fig.add_subplot()
    plot_world(sc, ax)
    half = 0.0
    for (key, label, h), color in zip(VARIANTS, ("tab:blue", "tab:orange"), strict=True):
        res = City(sc, options=FlyableOptions(corridor=h)).route(sc.start, sc.goal)
        if key == "corridor":
            half = float(res.stats.get("corridor_m", 0.0))  # type: ignore[arg-type]
        length = path_metrics(res.segments).length_m
        plot_path(res.segments, ax, color=color, linewidth=1.6,
                  label=f"{label}: {length:.0f} m")
    ring = corridor(sc.start, sc.goal, half, sc.world().lo, sc.world().hi) if half else None
    if ring is not None:
        closed = np.vstack([ring, ring[:1]])
        ax.plot(closed[:, 0], closed[:, 1], "k--", lw=1.0, label=f"the {half:g} m corridor")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"flyable's one-shot route, generated {size / 1000:g} km city, seed {seed}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 4000, 8000])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--out", type=Path, default=Path("docs/results/corridor"))
    ap.add_argument("--draw", type=int, nargs=2, metavar=("SIZE", "SEED"), default=None,
                    help="run nothing: draw this city's routes and corridor under --out")
    args = ap.parse_args()
    if args.draw:
        _draw(*args.draw, args.out / "corridor-route.png")
        return
    rows = [in_own_process(_run, size, seed) for size, seed in
            tqdm([(s, k) for s in args.sizes for k in args.seeds], desc="cities")]
    cmd = "python benchmarks/corridor.py " + " ".join(
        ["--sizes", *map(str, args.sizes), "--seeds", *map(str, args.seeds)])
    finish(args.out, rows, _summary(rows, args.sizes, cmd), _figure)


if __name__ == "__main__":
    main()
