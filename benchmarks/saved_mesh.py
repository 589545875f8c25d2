"""Build once, query many: a city's mesh saved next to its scene, and a new city's first route.

    python benchmarks/saved_mesh.py --sizes 1000 2000 4000 8000 --out docs/results/saved-mesh

Cities from ``flypath generate city --size S --seed s``, the default vehicle. Per city, in
this process (the kernels loaded first by a warm-up city, as in ``local_repair.py``):

* **build** (s): ``City(scene).keep_mesh(path=FILE)`` the first time: the mesh with its 4
  landmarks built and written (what ``flypath plan --mesh FILE`` does once), and the file's
  size;
* then as a new run would, from the scenario alone: ``City(scene)`` (the world, its convex
  pieces, the search shapes: **city**), ``keep_mesh(path=FILE)`` (the mesh read back, checked
  against the city's polygons by its key: **read**), and the first route (**query**), its
  **total** (city + read + query), the route's length over the lower bound and its exact
  verification.

The lower bound is the mesh's shortest polyline around the footprints offset by the margin
(as ``local_repair.py``'s). Writes ``runs.csv`` and ``summary.md`` under ``--out``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

from _runs import (  # benchmarks/ on the path (run as a script)
    bound_polyline,
    finish,
    heading,
    median_text,
)
from tqdm import tqdm

from flypath.checking import verify_path
from flypath.city import City
from flypath.geometry import bezier
from flypath.world.generate import generate_city


def _run(size: int, seed: int, folder: Path) -> dict[str, Any]:
    path = folder / f"city-{size}-{seed}.mesh.npz"
    sc = generate_city(size=size, seed=seed)
    row: dict[str, Any] = {"size_m": size, "seed": seed, "buildings": len(sc.obstacles)}
    t = time.perf_counter()
    if City(sc).keep_mesh(path=path) == "none":
        raise SystemExit(f"a {size} m city ({len(sc.obstacles)} buildings) is searched without "
                         "a mesh: nothing to save (1 000 m or more)")
    row["build_s"] = time.perf_counter() - t
    row["file_mb"] = path.stat().st_size / 1e6
    sc = generate_city(size=size, seed=seed)  # a new scene object: nothing kept from above
    t0 = time.perf_counter()
    city = City(sc)
    t1 = time.perf_counter()
    row["how"] = city.keep_mesh(path=path)
    t2 = time.perf_counter()
    res = city.route(sc.start, sc.goal)
    t3 = time.perf_counter()
    row.update(city_s=t1 - t0, read_s=t2 - t1, query_s=t3 - t2, total_s=t3 - t0,
               found=bool(res.success))
    bound = bound_polyline(sc).length
    if res.success:
        row["over_bound"] = float(bezier.arc_length(res.segments).sum()) / bound
        row["verified"] = bool(verify_path(sc.world(), res.segments).ok)
    path.unlink()
    return row


def _summary(rows: list[dict[str, Any]], sizes: list[int], cmd: str) -> list[str]:
    lines = [*heading("A saved mesh and a new city's first route", cmd),
             "Medians over the seeds (s, wall clock, one process, 2 cores; largest in brackets "
             "for the total): the mesh built and written once, then a new city from the "
             "scenario, the mesh read back, and the first route.", "",
             "| city | buildings | build + write | file | city | read | query | total "
             "(largest) | routes, verified | length / bound |", "|---|---|---|---|---|---|---|"
             "---|---|---|"]
    for size in sizes:
        rs = [r for r in rows if r["size_m"] == size]

        def med(k: str, fmt: str = ".3g", rs: list[dict[str, Any]] = rs) -> str:
            return median_text(rs, k, fmt)

        found = sum(r["found"] for r in rs)
        ver = sum(bool(r.get("verified")) for r in rs)
        lines.append(f"| {size / 1000:g} km | {med('buildings', '.0f')} | {med('build_s')} s | "
                     f"{med('file_mb')} MB | {med('city_s')} s | {med('read_s')} s | "
                     f"{med('query_s')} s | **{med('total_s')} s** "
                     f"({max(r['total_s'] for r in rs):.3g} s) | {found}/{len(rs)}, {ver} | "
                     f"{med('over_bound', '.4f')} |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 4000, 8000])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    ap.add_argument("--out", type=Path, default=Path("docs/results/saved-mesh"))
    args = ap.parse_args()
    warm = generate_city(size=800, seed=99)  # compiled kernels loaded before anything is timed
    with tempfile.TemporaryDirectory() as tmp:
        city = City(warm)
        city.keep_mesh(path=Path(tmp) / "warm.npz")
        city.route(warm.start, warm.goal)
        rows = [_run(size, seed, Path(tmp)) for size, seed in
                tqdm([(s, k) for s in args.sizes for k in args.seeds], desc="cities")]
    cmd = "python benchmarks/saved_mesh.py " + " ".join(
        ["--sizes", *map(str, args.sizes), "--seeds", *map(str, args.seeds)])
    finish(args.out, rows, _summary(rows, args.sizes, cmd))


if __name__ == "__main__":
    main()
