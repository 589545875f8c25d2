"""Fast corners against short ones: what the length of a city route costs in flight time.

    python benchmarks/short_corners.py --sizes 1000 2000 4000 8000 --seeds 0 1 2 3 4 5 6 7 8 9 \
        --out docs/results/short-corners

Cities from ``flypath generate city --size S --seed s``, the default vehicle, the city's own
start and goal. Each city runs in a process of its own (its peak memory its own), after a
warm-up city (the kernels' first load not timed): the one-shot query, as ``flypath plan``
answers it (a fresh :class:`flypath.city.City`, the city's own construction counted in), with
``FlyableOptions(corners="fast")`` (the default: full-speed corners first, the obstacles they
collide with grown for them), ``corners="short"`` (every colliding corner shortened down to
the shortest legs the curvature limit allows from the first round on, an obstacle grown only
where even those collide, no default inflation) and ``corners="short", repair="global"``
(*short-global*: each repair round searches the whole route again instead of the blocked
stretches), the peak memory after each. For each:
the wall time, the repair rounds, the status, the exact verification (``verify_path`` on the
true obstacles), the length over the lower bound (the mesh's shortest polyline around the
true footprints offset by the margin, circles as 16-gons; searched last) and the trip's time
(``speed_profile`` with the vehicle's limits, jerk included). Every query forgets the corner
angles measured before it (:func:`flypath.geometry.corners.forget_unit_sharpness`), as a
process's first query knows none. Writes ``runs.csv``, ``summary.md`` and
``length-vs-trip.png`` (each city's length over the bound against its trip over the fast
route's) under ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Literal

from _runs import bound_polyline, finish, heading, in_own_process, median_text, one_shot
from tqdm import tqdm

VARIANTS: tuple[tuple[str, Literal["fast", "short"], Literal["local", "global"]], ...] = (
    ("fast", "fast", "local"), ("short", "short", "local"), ("short-global", "short", "global"))
"""(name, corners, repair) of each query."""


def _run(size: int, seed: int) -> dict[str, object]:
    from flypath.city import City
    from flypath.planners.flyable import FlyableOptions
    from flypath.trajectory import SpeedLimits, speed_profile
    from flypath.vehicle import load_vehicle
    from flypath.world.generate import generate_city

    warm = generate_city(size=800, seed=99)
    for _, corners, repair in VARIANTS:
        City(warm, options=FlyableOptions(corners=corners, repair=repair)).route(warm.start,
                                                                                 warm.goal)
    sc = generate_city(size=size, seed=seed)
    row: dict[str, object] = {"size_m": size, "seed": seed, "buildings": len(sc.obstacles)}
    world, limits = sc.world(), SpeedLimits.for_vehicle(load_vehicle(None))
    for key, corners, repair in VARIANTS:
        res = one_shot(row, key, sc, world, FlyableOptions(corners=corners, repair=repair))
        row[f"{key}_rounds"] = res.stats.get("rounds")
        if res.success:
            row[f"{key}_trip_s"] = float(speed_profile(res.segments, limits).duration_s)
    bound = bound_polyline(sc).length
    row["bound_m"] = bound
    for key, _, _ in VARIANTS:
        if f"{key}_length_m" in row:
            row[f"{key}_over_bound"] = float(row[f"{key}_length_m"]) / bound  # type: ignore[arg-type]
            row[f"{key}_trip_vs_fast"] = float(row[f"{key}_trip_s"]) / float(  # type: ignore[arg-type]
                row.get("fast_trip_s", float("nan")))  # type: ignore[arg-type]
    return row


def _summary(rows: list[dict[str, object]], sizes: list[int], cmd: str) -> list[str]:
    lines = [*heading("Fast corners against short ones: length and trip", cmd),
             "Medians over the seeds (wall clock, one process per city, 2 cores, the default "
             "vehicle; the city's construction counted in); routes: found / exactly "
             "verified; within 1.01: the routes no longer than 1.01 x the lower bound; "
             "trip: the speed profile's time, over the fast route's; peak RSS: the process "
             "after that query (the fast one's first).", "",
             "| city | buildings | seeds | corners | time (largest) | rounds | routes "
             "| length / bound (largest) | within 1.01 | trip / fast (largest) | peak RSS MB |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    med = median_text
    for size in sizes:
        rs = [r for r in rows if r["size_m"] == size]
        head = f"| {size / 1000:g} km | {med(rs, 'buildings', '.0f')} | {len(rs)} |"
        for key, _, _ in VARIANTS:
            ok = sum(bool(r.get(f"{key}_ok")) for r in rs)
            ver = sum(bool(r.get(f"{key}_verified")) for r in rs)
            worst = max(float(r[f"{key}_s"]) for r in rs)  # type: ignore[arg-type]
            ratios = [float(r[f"{key}_over_bound"]) for r in rs  # type: ignore[arg-type]
                      if f"{key}_over_bound" in r]
            trips = [float(r[f"{key}_trip_vs_fast"]) for r in rs  # type: ignore[arg-type]
                     if f"{key}_trip_vs_fast" in r]
            lines.append(f"{head} {key} | {med(rs, f'{key}_s')} s ({worst:.3g} s) | "
                         f"{med(rs, f'{key}_rounds', '.0f')} | {ok}/{len(rs)}, {ver} verified "
                         f"| {med(rs, f'{key}_over_bound', '.4f')} ({max(ratios, default=0):.4f})"
                         f" | {sum(x <= 1.01 for x in ratios)}/{len(rs)} | "
                         f"{med(rs, f'{key}_trip_vs_fast', '.3f')} ({max(trips, default=0):.3f})"
                         f" | {med(rs, f'{key}_rss_mb', '.0f')} |")
    return lines


def _figure(rows: list[dict[str, object]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2), layout="constrained")
    for (key, corners, repair), mark in zip(VARIANTS, ("o", "x", "+"), strict=True):
        have = [r for r in rows if f"{key}_over_bound" in r]
        ax.plot([float(r[f"{key}_over_bound"]) for r in have],  # type: ignore[arg-type]
                [float(r[f"{key}_trip_vs_fast"]) for r in have], mark,  # type: ignore[arg-type]
                label=f'corners="{corners}", repair="{repair}"')
    ax.axvline(1.01, color="grey", linestyle=":", label="1.01 x the bound")
    ax.set_xlabel("route length / lower bound")
    ax.set_ylabel("trip time / the fast route's")
    ax.set_title("flyable on generated cities: length against trip, per city")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 4000, 8000])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--out", type=Path, default=Path("docs/results/short-corners"))
    args = ap.parse_args()
    rows = [in_own_process(_run, size, seed) for size, seed in
            tqdm([(s, k) for s in args.sizes for k in args.seeds], desc="cities")]
    cmd = "python benchmarks/short_corners.py " + " ".join(
        ["--sizes", *map(str, args.sizes), "--seeds", *map(str, args.seeds)])
    finish(args.out, rows, _summary(rows, args.sizes, cmd), _figure, name="length-vs-trip.png")


if __name__ == "__main__":
    main()
