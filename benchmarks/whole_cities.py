"""Whole cities: the exact shortest polyline and flyable's first route at 1-8 km.

    python benchmarks/whole_cities.py --sizes 1000 2000 4000 8000 --seeds 0 1 2 \
        --out docs/results/whole-cities

Cities from ``flypath generate city --size S --seed s`` (safety margin 2 m, as generated). Per
city, in this process, one after another:

* **mesh build** (s): :meth:`flypath.spatial.navmesh.NavMesh.build` over the lower bound's
  polygons (every obstacle's offset by the margin, touching ones merged: what ``flypath
  shortest`` searches), its triangles and memory;
* **mesh query** (s): the shortest polyline start -> goal on that mesh (Polyanya), and the
  search nodes it expanded;
* **bitangent A\\*** (s): :func:`flypath.spatial.visibility.shortest_polyline`, the search
  flypath used before (and still uses below ``MESH_POLYGONS``), on the same polygons (only up
  to ``--astar-max`` m of city: it takes minutes beyond); its length must equal the mesh's;
* **landmarks** (s): :meth:`~flypath.spatial.navmesh.NavMesh.with_landmarks` (``--landmarks``
  sweeps of the whole mesh), then the same query again with them; the same length;
* **flyable** (s): time to the first route of :class:`flypath.city.City` (the city built once,
  timed apart), its length over the lower bound, and the exact verification of the route.

Writes ``runs.csv``, ``summary.md`` and ``time-vs-buildings.png`` (log-log) under ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import platform
import resource
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm


def _run(size: int, seed: int, astar_max: int, flyable: bool, landmarks: int
         ) -> dict[str, object]:
    from flypath.checking import verify_path
    from flypath.city import City
    from flypath.metrics import path_metrics
    from flypath.spatial import visibility as vis
    from flypath.spatial.navmesh import NavMesh
    from flypath.world.generate import generate_city
    from flypath.world.shortest import avoided_polygons

    sc = generate_city(size=size, seed=seed)
    world = sc.world(0.0)
    row: dict[str, object] = {"size_m": size, "seed": seed, "buildings": len(sc.obstacles)}
    t = time.perf_counter()
    polys = avoided_polygons(world.obstacles, margin=sc.safety_margin, sides=16)
    row["polygons_s"] = time.perf_counter() - t
    t = time.perf_counter()
    mesh = NavMesh.build(polys, world.lo, world.hi)
    row["mesh_build_s"] = time.perf_counter() - t
    row["triangles"] = mesh.n_triangles
    row["mesh_mb"] = mesh.nbytes / 1e6
    t = time.perf_counter()
    line = mesh.polyline(sc.start, sc.goal)
    row["mesh_query_s"] = time.perf_counter() - t
    row["shortest_m"] = line.length
    row["expanded"] = line.expanded
    if landmarks:
        t = time.perf_counter()
        marked = mesh.with_landmarks(landmarks)
        row["landmarks_s"] = time.perf_counter() - t
        t = time.perf_counter()
        sharp = marked.polyline(sc.start, sc.goal)
        row["landmark_query_s"] = time.perf_counter() - t
        row["landmark_expanded"] = sharp.expanded
        row["landmark_same_length"] = abs(sharp.length - line.length) <= 1e-6 * line.length
    if size <= astar_max:
        t = time.perf_counter()
        ref = vis.shortest_polyline(sc.start, sc.goal, polys, world.lo, world.hi)
        row["astar_s"] = time.perf_counter() - t
        row["astar_m"] = ref.length
        row["same_length"] = abs(ref.length - line.length) <= 1e-6 * max(1.0, line.length)
    if flyable:
        t = time.perf_counter()
        city = City(sc)
        row["city_build_s"] = time.perf_counter() - t
        t = time.perf_counter()
        res = city.route(sc.start, sc.goal)
        row["flyable_s"] = time.perf_counter() - t
        row["flyable_ok"] = bool(res.success)
        if res.success:
            length = float(path_metrics(res.segments).length_m)
            row["flyable_m"] = length
            row["flyable_over_bound"] = length / line.length
            row["verified"] = not verify_path(sc.world(), res.segments).collides
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 4000, 8000])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--astar-max", type=int, default=2000,
                    help="largest city (m) the bitangent A* is run on (default 2000)")
    ap.add_argument("--flyable-max", type=int, default=8000,
                    help="largest city (m) flyable is run on (default 8000)")
    ap.add_argument("--landmarks", type=int, default=4,
                    help="landmarks of the mesh queried a second time (0: none; default 4)")
    ap.add_argument("--out", type=Path, default=Path("docs/results/whole-cities"))
    args = ap.parse_args()
    from flypath.spatial.navmesh import NavMesh
    from flypath.spatial.visibility import warm

    warm()
    NavMesh.build([np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]])], [0, 0], [5, 5]).polyline(
        [0.5, 0.5], [4.0, 4.0])
    _run(300, 0, 0, True, args.landmarks)  # compiles what a first route needs, untimed
    rows = []
    jobs = [(s, k) for s in args.sizes for k in args.seeds]
    for size, seed in tqdm(jobs, desc="cities"):
        rows.append(_run(size, seed, args.astar_max, size <= args.flyable_max, args.landmarks))
    args.out.mkdir(parents=True, exist_ok=True)
    keys = sorted({k for r in rows for k in r}, key=lambda k: list(rows[0]).index(k)
                  if k in rows[0] else 99)
    with open(args.out / "runs.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    lines = [f"# Whole cities ({platform.node()}, {time.strftime('%Y-%m-%d')})", "",
             "`python benchmarks/whole_cities.py " + " ".join(
                 ["--sizes", *map(str, args.sizes), "--seeds", *map(str, args.seeds)]) + "`",
             "", "Medians over the seeds (s, wall clock, one process, 2 cores):", "",
             "| city | buildings | mesh build | mesh query | expanded | landmarks build "
             "| query with landmarks | expanded | bitangent A* | same length | flyable (City) "
             "| flyable / bound | verified | peak RSS MB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def med(rs: list[dict[str, object]], k: str) -> str:
        v = [float(r[k]) for r in rs if k in r]  # type: ignore[arg-type]
        return f"{np.median(v):.3g}" if v else "-"

    for size in args.sizes:
        rs = [r for r in rows if r["size_m"] == size]
        same = [bool(r["same_length"]) for r in rs if "same_length" in r] + [
            bool(r["landmark_same_length"]) for r in rs if "landmark_same_length" in r]
        ver = [bool(r.get("verified", False)) for r in rs if "flyable_s" in r]
        lines.append(f"| {size / 1000:g} km | {med(rs, 'buildings')} | {med(rs, 'mesh_build_s')} | "
                     f"{med(rs, 'mesh_query_s')} | {med(rs, 'expanded')} | "
                     f"{med(rs, 'landmarks_s')} | {med(rs, 'landmark_query_s')} | "
                     f"{med(rs, 'landmark_expanded')} | {med(rs, 'astar_s')} | "
                     f"{f'{sum(same)}/{len(same)}' if same else '-'} | {med(rs, 'flyable_s')} | "
                     f"{med(rs, 'flyable_over_bound')} | "
                     f"{f'{sum(ver)}/{len(ver)}' if ver else '-'} | {med(rs, 'peak_rss_mb')} |")
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    b = np.array([float(r["buildings"]) for r in rows])  # type: ignore[arg-type]
    for key, label in [("mesh_query_s", "mesh query (Polyanya)"),
                       ("landmark_query_s", "mesh query with landmarks"),
                       ("mesh_build_s", "mesh build"),
                       ("astar_s", "bitangent A* (before)"),
                       ("flyable_s", "flyable, first route")]:
        sel = [i for i, r in enumerate(rows) if key in r]
        if sel:
            ax.loglog(b[sel], [float(rows[i][key]) for i in sel], "o", label=label)  # type: ignore[arg-type]
    ax.set_xlabel("buildings")
    ax.set_ylabel("time (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "time-vs-buildings.png", dpi=120)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
