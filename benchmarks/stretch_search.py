"""Where local repair searches its stretches: on the round's cut mesh of the whole city (now)
against a mesh built for each stretch's box (before), side by side in one process.

    python benchmarks/stretch_search.py --sizes 1000 2000 --seeds 0 1 2 3 4 5 6 7 8 9 \
        --out docs/results/stretch-search
    python benchmarks/stretch_search.py --sizes 4000 --seeds 0 1 2 \
        --out docs/results/stretch-search-4km

Cities from ``flypath generate city --size S --seed s``, the default vehicle, the city's own
start and goal. Per city, after one untimed query (what the scene itself caches is then made
for both), each variant from a fresh :class:`flypath.city.City`, in turns (the first variant
alternating from city to city):

* **mesh** (now): a repair round's stretches searched between their anchors on the round's
  mesh of the whole map (the last one with the grown polygons cut out, once per round);
* **box** (before): each stretch searched in a box about it, on a mesh built for the box
  (150 shapes or more) or by the bitangent search, in a larger box when kept in by it (the
  search :class:`flypath.planners.flyable._Search` still does this where it keeps no mesh;
  here it is forced by replacing its ``mesh_stretch``).

For each: the one-shot query (its first mesh built in it), then the kept mesh with 4 landmarks
(:meth:`City.keep_mesh`, untimed) and a query on it; the repair rounds, the route's length and
its exact verification. Writes ``runs.csv`` and ``summary.md`` under ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from tqdm import tqdm

VARIANTS = ("mesh", "box")


def _use(variant: str, original: Any) -> None:
    from flypath.planners import flyable

    flyable._Search.mesh_stretch = original if variant == "mesh" \
        else (lambda self, *a: None)  # type: ignore[method-assign]


def _query(scene: Any) -> dict[str, Any]:
    from flypath.checking import verify_path
    from flypath.city import City
    from flypath.metrics import path_metrics

    city = City(scene)
    t = time.perf_counter()
    first = city.route(scene.start, scene.goal)
    one = time.perf_counter() - t
    city.keep_mesh()
    t = time.perf_counter()
    res = city.route(scene.start, scene.goal)
    kept = time.perf_counter() - t
    return {"oneshot_s": one, "kept_s": kept, "rounds": res.stats.get("rounds"),
            "oneshot_rounds": first.stats.get("rounds"), "found": res.success,
            "length_m": path_metrics(res.segments).length_m if res.success else None,
            "verified": bool(res.success and verify_path(scene.world(), res.segments).ok)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--out", type=Path, default=Path("docs/results/stretch-search"))
    args = ap.parse_args(argv)
    from flypath.city import City
    from flypath.planners import flyable
    from flypath.world.generate import generate_city

    original = flyable._Search.mesh_stretch
    warm = generate_city(size=800, seed=99)
    for v in VARIANTS:  # compiled kernels loaded before anything is timed
        _use(v, original)
        w = City(warm)
        w.route(warm.start, warm.goal)
        w.keep_mesh()
        w.route(warm.start, warm.goal)
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    for size in args.sizes:
        for seed in tqdm(args.seeds, desc=f"{size} m", unit="city"):
            scene = generate_city(size=size, seed=seed)
            _use("box", original)
            City(scene).route(scene.start, scene.goal)  # the scene's own caches
            k = seed % len(VARIANTS)
            for v in VARIANTS[k:] + VARIANTS[:k]:
                _use(v, original)
                rows.append({"size": size, "seed": seed, "buildings": len(scene.obstacles),
                             "variant": v, **_query(scene)})
    _use("mesh", original)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "runs.csv", "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    lines = ["# Local repair: stretches on the round's cut mesh against a mesh per box", "",
             f"`python benchmarks/stretch_search.py {' '.join(argv or sys.argv[1:])}` "
             f"({platform.machine()}, Python {platform.python_version()}, one process, "
             f"{time.perf_counter() - t0:.0f} s). Medians over the seeds, wall clock; the "
             "variants in turns on each city (see the script).", "",
             "| city | buildings | variant | one-shot query | query on the kept mesh | rounds "
             "| routes verified | total length (m) |", "|---|---:|---|---:|---:|---:|---:|---:|"]
    for size in args.sizes:
        for v in VARIANTS:
            sel = [r for r in rows if r["size"] == size and r["variant"] == v]
            lines.append(
                f"| {size // 1000} km | {statistics.median(r['buildings'] for r in sel):.0f} "
                f"| {v} | {statistics.median(r['oneshot_s'] for r in sel):.3f} s "
                f"| {statistics.median(r['kept_s'] for r in sel):.3f} s "
                f"| {statistics.median(r['rounds'] for r in sel):.0f} "
                f"| {sum(r['verified'] for r in sel)}/{len(sel)} "
                f"| {sum(r['length_m'] or 0.0 for r in sel):.1f} |")
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
