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
  timed apart), its length over the lower bound, and the exact verification of the route;
* **OMPL's InformedRRT\\*** (geometric, in the plane: polylines, as the mesh's; only with
  ``--ompl-time`` > 0, up to ``--ompl-max`` m of city): one run of ``--ompl-time`` s of CPU
  time on the scene (exact line checks on the true obstacles and the margin, as
  ``benchmarks/ompl_compare.py`` sets it up; the same seed), the CPU time to its first route
  and that route's length over the bound, the time at which its best route was first no
  longer than flyable's, its length at the end and the route's independent check.

Writes ``runs.csv``, ``summary.md`` and ``time-vs-buildings.png`` (log-log) under ``--out``.
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

import numpy as np
from _runs import (  # benchmarks/ on the path (run as a script)
    add_replot,
    heading,
    median_text,
    replot,
    write_runs,
)
from tqdm import tqdm


def _run(size: int, seed: int, astar_max: int, flyable: bool, landmarks: int,
         ompl_time: float = 0.0) -> dict[str, object]:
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
    if ompl_time > 0:
        _ompl(row, sc, line.length, ompl_time)
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return row


def _ompl(row: dict[str, object], sc: object, bound: float, limit: float) -> None:
    """OMPL's InformedRRT* on city ``sc`` for ``limit`` s of CPU time: the ``ompl_*`` fields
    of ``row`` (``bound``: the mesh's shortest length)."""
    import ompl_compare as oc  # benchmarks/ on the path (run as a script)

    from flypath.checking.lines import LineChecker
    from flypath.planners.base import Problem

    problem = Problem.from_scenario(sc)  # type: ignore[arg-type]
    lines = LineChecker(problem.world)
    scene = oc.Scene(f"city-{row['size_m']}-{row['seed']}", sc, problem, bound,  # type: ignore[arg-type]
                     lines, lines, 0.0)
    reach = row.get("flyable_m")
    out, _ = oc.run_ompl(oc._import_ompl(), scene, "InformedRRTstar", int(row["seed"]),  # type: ignore[call-overload]
                         limit, reach_m=None if reach is None else float(reach))  # type: ignore[arg-type]
    row["ompl_found"] = bool(out["solved"])
    if "first_cpu_ms" in out:
        row["ompl_first_s"] = out["first_cpu_ms"] / 1e3
        row["ompl_first_over_bound"] = out["first_length_m"] / bound
    if "reach_cpu_ms" in out:
        row["ompl_reach_flyable_s"] = out["reach_cpu_ms"] / 1e3
    if out["solved"]:
        row["ompl_over_bound"] = out["length_m"] / bound
        row["ompl_verified"] = not out["collided"]


def _summary(rows: list[dict[str, object]], sizes: list[int], cmd: str) -> list[str]:
    lines = [*heading("Whole cities", cmd),
             "Medians over the seeds (s, wall clock, one process, 2 cores):", "",
             "| city | buildings | mesh build | mesh query | expanded | landmarks build "
             "| query with landmarks | expanded | bitangent A* | same length | flyable (City) "
             "| flyable / bound | verified | peak RSS MB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    med = median_text
    for size in sizes:
        rs = [r for r in rows if r["size_m"] == size]
        same = [bool(r["same_length"]) for r in rs if "same_length" in r] + [
            bool(r["landmark_same_length"]) for r in rs if "landmark_same_length" in r]
        ver = [bool(r.get("verified", False)) for r in rs if "flyable_s" in r]
        lines.append(f"| {size / 1000:g} km | {med(rs, 'buildings')} | {med(rs, 'mesh_build_s')} | "
                     f"{med(rs, 'mesh_query_s')} | {med(rs, 'expanded')} | "
                     f"{med(rs, 'landmarks_s')} | {med(rs, 'landmark_query_s')} | "
                     f"{med(rs, 'landmark_expanded')} | {med(rs, 'astar_s')} | "
                     f"{f'{sum(same)}/{len(same)}' if same else '-'} | {med(rs, 'flyable_s')} | "
                     f"{med(rs, 'flyable_over_bound', '.4f')} | "
                     f"{f'{sum(ver)}/{len(ver)}' if ver else '-'} | {med(rs, 'peak_rss_mb')} |")
    if any("ompl_found" in r for r in rows):
        lines += ["", "OMPL's InformedRRT* (geometric: polylines, corners and all), one run per "
                  "city of the CPU time in the command; its times are CPU seconds; \"as short "
                  "as flyable\": when its best polyline was first no longer than flyable's "
                  "flyable route (medians of the cities where that happened):", "",
                  "| city | found, verified | first route | its length / bound | as short as "
                  "flyable (cities) | length / bound at the end |", "|---|---|---|---|---|---|"]
        for size in sizes:
            rs = [r for r in rows if r["size_m"] == size and "ompl_found" in r]
            if not rs:
                continue
            found = sum(bool(r["ompl_found"]) for r in rs)
            ver = sum(bool(r.get("ompl_verified")) for r in rs)
            reach = sum("ompl_reach_flyable_s" in r for r in rs)
            lines.append(f"| {size / 1000:g} km | {found}/{len(rs)}, {ver} | "
                         f"{med(rs, 'ompl_first_s')} s | "
                         f"{med(rs, 'ompl_first_over_bound', '.3f')} | "
                         f"{med(rs, 'ompl_reach_flyable_s')}{' s' if reach else ''} "
                         f"({reach}/{len(rs)}) | "
                         f"{med(rs, 'ompl_over_bound', '.4f')} |")
    return lines


def _figure(rows: list[dict[str, object]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9.0, 4.4))
    b = np.array([float(r["buildings"]) for r in rows])  # type: ignore[arg-type]
    for key, label, mark in [("mesh_query_s", "mesh query (Polyanya)", "o"),
                             ("landmark_query_s", "mesh query with landmarks", "o"),
                             ("mesh_build_s", "mesh build", "o"),
                             ("astar_s", "bitangent A* (before)", "o"),
                             ("flyable_s", "flyable, first route (one-shot)", "o"),
                             ("ompl_first_s", "OMPL InformedRRT*: first polyline", "x"),
                             ("ompl_reach_flyable_s",
                              "OMPL InformedRRT*: as short as flyable's route", "+")]:
        sel = [i for i, r in enumerate(rows) if key in r]
        if sel:
            ax.loglog(b[sel], [float(rows[i][key]) for i in sel], mark,  # type: ignore[arg-type]
                      label=label, alpha=0.8)
    ax.axhline(1.0, color="k", lw=0.6, ls=":")
    ax.set_xlabel("buildings")
    ax.set_ylabel("time (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)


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
    ap.add_argument("--ompl-time", type=float, default=0.0,
                    help="CPU seconds of OMPL's InformedRRT* per city (0: not run; default 0; "
                         "needs pip install -e '.[ompl]')")
    ap.add_argument("--ompl-max", type=int, default=8000,
                    help="largest city (m) OMPL is run on (default 8000)")
    ap.add_argument("--out", type=Path, default=Path("docs/results/whole-cities"))
    add_replot(ap)
    args = ap.parse_args()
    if args.replot:
        replot(args.replot, args.out, "whole_cities.py", _summary, _figure)
        return
    from flypath.spatial.navmesh import NavMesh
    from flypath.spatial.visibility import warm

    warm()
    NavMesh.build([np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0]])], [0, 0], [5, 5]).polyline(
        [0.5, 0.5], [4.0, 4.0])
    # compiles what a first route needs (an 800 m city: ~400 buildings, so flyable searches a
    # mesh, cuts it and repairs locally; and OMPL's line checks), untimed
    _run(800, 99, 0, True, args.landmarks, min(args.ompl_time, 0.1))
    rows = []
    jobs = [(s, k) for s in args.sizes for k in args.seeds]
    for size, seed in tqdm(jobs, desc="cities"):
        rows.append(_run(size, seed, args.astar_max, size <= args.flyable_max, args.landmarks,
                         args.ompl_time if size <= args.ompl_max else 0.0))
    write_runs(args.out, rows)
    cmd = "python benchmarks/whole_cities.py " + " ".join(
        ["--sizes", *map(str, args.sizes), "--seeds", *map(str, args.seeds)]
        + ([f"--ompl-time {args.ompl_time:g}", f"--ompl-max {args.ompl_max}"]
           if args.ompl_time > 0 else []))
    lines = _summary(rows, args.sizes, cmd)
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    _figure(rows, args.out / "time-vs-buildings.png")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
