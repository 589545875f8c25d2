"""The navigation mesh's build, this checkout against another, side by side in one run.

    git worktree add /tmp/before <commit>
    python benchmarks/mesh_build.py --against /tmp/before/src --out docs/results/mesh-build

Cities from ``flypath generate city --size S --seed s``; for each, the mesh ``flyable``'s first
round searches on (:class:`flypath.spatial.navmesh.NavMesh` of the city's search polygons at
its default inflation, :func:`flypath.planners.flyable._polygons`), built ``--repeat`` times,
the least wall time kept. Each checkout runs in a process of its own (``PYTHONPATH`` set to its
``src``), after a warm-up build on another city (the kernels' first load not timed); the two
alternate city by city, so that both see the same machine. Each mesh's shortest polyline from
the city's start to its goal says whether both meshes give the same length. Writes
``runs.csv``, ``summary.md`` and ``build-vs-buildings.png`` (log-log) under ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from _runs import buildings_figure, finish, heading  # benchmarks/ on the path (a script)
from tqdm import tqdm

HERE = Path(__file__).resolve()
SRC = HERE.parents[1] / "src"


def _worker(size: int, seed: int, repeat: int) -> dict[str, Any]:
    """Run in the checkout's own process: the build of one city, timed."""
    from flypath.city import City
    from flypath.planners.flyable import _polygons
    from flypath.spatial.navmesh import NavMesh
    from flypath.world.generate import generate_city

    def polygons(sc: Any) -> Any:
        c = City(sc)
        infl = np.full(c.shapes.is_rect.shape[0], c.base_inflation)
        return _polygons(c.shapes, infl, c.options.sides), sc.world()

    warm, w = polygons(generate_city(size=800, seed=99))
    NavMesh.build(warm, w.lo, w.hi)
    sc = generate_city(size=size, seed=seed)
    pg, world = polygons(sc)
    best = np.inf
    mesh = None
    for _ in range(repeat):
        t = time.perf_counter()
        mesh = NavMesh.build(pg, world.lo, world.hi)
        best = min(best, time.perf_counter() - t)
    assert mesh is not None
    return {"buildings": len(sc.obstacles), "build_s": best, "triangles": mesh.n_triangles,
            "length_m": mesh.polyline(sc.start, sc.goal).length}


def _in_checkout(src: Path, size: int, seed: int, repeat: int) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run([sys.executable, str(HERE), "--worker", str(size), str(seed),
                          str(repeat)], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def _summary(rows: list[dict[str, Any]], sizes: list[int], cmd: str) -> list[str]:
    lines = [*heading("The mesh's build, side by side", cmd),
             "Least of the repeats per city, then medians over the seeds (s, wall clock, one "
             "process per checkout and city, 2 cores):", "",
             "| city | buildings | triangles (now) | before | now | now / before | same length |",
             "|---|---|---|---|---|---|---|"]
    for size in sizes:
        rs = [r for r in rows if r["size_m"] == size]
        before = float(np.median([r["before_s"] for r in rs]))
        now = float(np.median([r["now_s"] for r in rs]))
        same = sum(r["same_length"] for r in rs)
        lines.append(f"| {size / 1000:g} km | {np.median([r['buildings'] for r in rs]):.0f} | "
                     f"{np.median([r['triangles'] for r in rs]):.0f} | {before:.3g} s | "
                     f"{now:.3g} s | {now / before:.2f} | {same}/{len(rs)} |")
    return lines


def _figure(rows: list[dict[str, Any]], path: Path) -> None:
    buildings_figure(rows, [("before_s", "before", "o"), ("now_s", "now", "o")], path,
                     "mesh build (s, least of the repeats)",
                     "The navigation mesh's build, generated cities", one_second=False)


def main() -> None:
    if len(sys.argv) == 5 and sys.argv[1] == "--worker":
        print(json.dumps(_worker(int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]))))
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--against", type=Path, required=True,
                    help="the src directory of the checkout to compare with (before)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 4000, 8000])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("docs/results/mesh-build"))
    args = ap.parse_args()
    if not (args.against / "flypath").is_dir():
        ap.error(f"--against {args.against}: no flypath package there (give a checkout's src)")
    rows = []
    for size, seed in tqdm([(s, k) for s in args.sizes for k in args.seeds], desc="cities"):
        before = _in_checkout(args.against, size, seed, args.repeat)
        now = _in_checkout(SRC, size, seed, args.repeat)
        rows.append({"size_m": size, "seed": seed, "buildings": now["buildings"],
                     "triangles": now["triangles"], "before_s": before["build_s"],
                     "now_s": now["build_s"],
                     "same_length": abs(before["length_m"] - now["length_m"]) < 1e-9})
    cmd = "python benchmarks/mesh_build.py --against BEFORE/src " + " ".join(
        ["--sizes", *map(str, args.sizes), "--seeds", *map(str, args.seeds),
         "--repeat", str(args.repeat)])
    finish(args.out, rows, _summary(rows, args.sizes, cmd), _figure, "build-vs-buildings.png")


if __name__ == "__main__":
    main()
