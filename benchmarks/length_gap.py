"""Where a city route's length over the lower bound goes: the passages the inflation closes.

    python benchmarks/length_gap.py --out docs/results/length-gap

Generated cities (``flypath generate city --size S --seed s``; passages of 2-8 m between the
buildings of a block, 2 m of safety margin on each side). Per city: the lower bound (the mesh's
shortest polyline around the footprints offset by the margin, circles as 16-gons: what
``benchmarks/local_repair.py`` divides by), the same around the footprints offset by the margin
plus ``--extra`` m (1 m: flyable's default inflation on a city, before any repair round grows
an obstacle), and flyable's first route (``City.route``, the default vehicle; tightened, as by
default). The bound at the extra inflation over the bound is what closing the passages
narrower than ``2 (margin + extra)`` m costs before any corner is flown; the route over it,
what the corners and the repair rounds' growth add. Writes ``runs.csv``, ``summary.md`` and
``route-vs-bound.png`` (the first city: the route, the lower bound's polyline and the one at
the extra inflation over the buildings).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
from _runs import bound_polyline, heading, write_runs  # benchmarks/ on the path (a script)
from tqdm import tqdm

from flypath.city import City
from flypath.geometry import bezier
from flypath.world import Scenario
from flypath.world.generate import generate_city


def _lines(sc: Scenario, extra: float) -> tuple[Any, Any]:
    return bound_polyline(sc), bound_polyline(sc, sc.safety_margin + extra)


def _run(size: int, seed: int, extra: float) -> tuple[dict[str, Any], Any]:
    sc = generate_city(size=size, seed=seed)
    bound, closed = _lines(sc, extra)
    res = City(sc).route(sc.start, sc.goal)
    row: dict[str, Any] = {"size_m": size, "seed": seed, "bound_m": bound.length,
                           "extra_bound_m": closed.length, "found": bool(res.success)}
    row["extra_over_bound"] = closed.length / bound.length
    if res.success:
        length = float(bezier.arc_length(res.segments).sum())
        row.update(route_m=length, route_over_bound=length / bound.length,
                   route_over_extra=length / closed.length)
    return row, (sc, bound, closed, res)


def _figure(drawn: Any, extra: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from flypath.plotting.world import plot_world

    sc, bound, closed, res = drawn
    fig, ax = plt.subplots(figsize=(8, 8))
    plot_world(sc, ax, world=sc.world())
    if res.success:
        pts = bezier.evaluate(res.segments, np.linspace(0.0, 1.0, 9)).reshape(-1, 2)
        ax.plot(*pts.T, "r-", lw=1.2, label="flyable's route")
    ax.plot(*bound.points.T, "b-", lw=0.8, label="lower bound (margin)")
    ax.plot(*closed.points.T, "g--", lw=0.8, label=f"shortest at margin + {extra:g} m")
    ax.set_aspect("equal")
    ax.legend(loc="lower right", fontsize=8, framealpha=0.9)
    ax.set_title(f"{sc.name}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    ap.add_argument("--extra", type=float, default=1.0,
                    help="the extra inflation of the second bound (m, default 1: the city's "
                         "default)")
    ap.add_argument("--out", type=Path, default=Path("docs/results/length-gap"))
    args = ap.parse_args()
    rows, drawn = [], None
    for size, seed in tqdm([(s, k) for s in args.sizes for k in args.seeds], desc="cities"):
        row, parts = _run(size, seed, args.extra)
        rows.append(row)
        drawn = drawn or parts
    write_runs(args.out, rows)
    lines = [*heading("A city route's length over the lower bound",
                      f"python benchmarks/length_gap.py --sizes {' '.join(map(str, args.sizes))} "
                      f"--seeds {' '.join(map(str, args.seeds))} --extra {args.extra:g}"),
             f"Medians (least, largest) over the seeds: the shortest polyline at the margin "
             f"plus {args.extra:g} m over the lower bound, flyable's first route over the lower "
             f"bound and over that polyline.", "",
             f"| city | routes | bound at +{args.extra:g} m / bound | route / bound | "
             f"route / bound at +{args.extra:g} m |", "|---|---|---|---|---|"]

    def stat(rs: list[dict[str, Any]], k: str) -> str:
        v = [r[k] for r in rs if k in r]
        return f"{np.median(v):.4f} ({min(v):.4f}, {max(v):.4f})" if v else "-"

    for size in args.sizes:
        rs = [r for r in rows if r["size_m"] == size]
        lines.append(f"| {size / 1000:g} km | {sum(r['found'] for r in rs)}/{len(rs)} | "
                     f"{stat(rs, 'extra_over_bound')} | {stat(rs, 'route_over_bound')} | "
                     f"{stat(rs, 'route_over_extra')} |")
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    if drawn is not None:
        _figure(drawn, args.extra, args.out / "route-vs-bound.png")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
