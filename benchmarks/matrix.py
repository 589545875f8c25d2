"""Many routes fast, and on Dask: the route matrix of issue 19 (items 2 and 3).

    python benchmarks/matrix.py --points 100 --out docs/results/matrix.md

On the 1 km generated city (``flypath generate city --size 1000 --seed 0``) and ``N`` drop
points in its streets (uniform in the map less 10 m, kept where they are at least
:data:`CLEARANCE_M` from every building: 2 m beyond the 2 m safety margin; written to
``matrix-points.csv`` beside the report):

1. **Per city against one shot.** :class:`flypath.city.City` is built once and the ``N x N``
   matrix (``N (N - 1)`` routes, each with its flight time) is timed: the amortised time per
   route is (build + matrix) / routes. In the same run, a random sample of the matrix's
   queries is planned again by ``flyable`` itself (``Flyable().solve``, warm, in this process:
   no process start counted) and by ``City.route``; the routes are compared segment for
   segment, and the lengths with the matrix's.
2. **Dask, 1 worker against 2.** The same matrix (its first ``--dask-points`` points) on a
   ``LocalCluster`` of 1 and then 2 worker processes of one thread each, each warmed up first
   (the compiled kernels loaded); the wall time includes shipping the city; the results must
   equal the local ones bit for bit.

Each phase rewrites the report as it ends (the later ones marked as not run yet).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from flypath.city import City, Matrix, pair_seed
from flypath.geometry import bezier
from flypath.planners.flyable import Flyable
from flypath.world.generate import generate_city

CLEARANCE_M = 4.0
"""Drop points are at least this far from every building (m)."""


def street_points(city: City, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points uniform in the map less 10 m, at least :data:`CLEARANCE_M` from every
    obstacle."""
    world = city.world
    out = np.zeros((0, 2))
    while out.shape[0] < n:
        cand = rng.uniform(np.asarray(world.lo) + 10.0, np.asarray(world.hi) - 10.0,
                           size=(4 * n, 2))
        d = city.shapes.distances(cand).min(axis=1)
        out = np.vstack([out, cand[d >= CLEARANCE_M]])
    return out[:n]


def _git() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _warm() -> bool:
    """Load the compiled kernels on a worker (outside the timed matrix)."""
    from flypath.world.generate import generate_city as gen

    c = City(gen(200.0, 60.0, 12.0, seed=0), None)
    c.query(np.array([20.0, 20.0]), np.array([180.0, 180.0]))
    return True


def dask_run(city: City, pts: np.ndarray, workers: int, seed: int, progress: bool
             ) -> Matrix:
    import distributed

    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        client.run(_warm)
        bar = tqdm(total=len(pts) * (len(pts) - 1), desc=f"dask {workers} worker(s)",
                   disable=not progress, unit="route")
        m = city.matrix(pts, seed=seed, scheduler=client, progress=bar.update)
        bar.close()
    return m


def _spin(_: int) -> float:
    t = time.perf_counter()
    x = 0
    for i in range(20_000_000):
        x += i
    return time.perf_counter() - t


def spare_cores() -> float:
    """What the machine gives two CPU-bound processes now: their throughput over one's (2.0 on
    two free cores; about 1 where other jobs hold the cores), the ceiling of any 2-worker
    speed-up at that moment."""
    import multiprocessing as mp

    one = _spin(0)
    with mp.get_context("spawn").Pool(2) as pool:
        t = time.perf_counter()
        pool.map(_spin, [0, 1])
        two = time.perf_counter() - t
    return 2.0 * one / two


def write_report(path: Path, res: dict[str, Any]) -> None:
    a = res.get("local")
    d = res.get("dask", {})
    cmds = res.get("commands", [res["command"]])
    lines = [
        "# Route matrix: many routes fast, and on Dask (issue 19, items 2 and 3)",
        "",
        f"Measured at {res['commit']} on {res['machine']}, {res['date']}. Reproduce:",
        "",
        "```bash",
        *cmds,
        "flypath generate city --size 1000 --seed 0 --out city.json",
        f"flypath matrix city.json --points docs/results/matrix-points.csv --vehicle "
        f"{res['vehicle']} --out matrix.csv",
        "```",
        "",
        f"City: `flypath generate city --size 1000 --seed 0` ({res['obstacles']} obstacles, "
        f"safety margin 2 m). Points: {res['points']} drop points in the streets, at least "
        f"{CLEARANCE_M:g} m from every building ([matrix-points.csv](matrix-points.csv)); "
        f"vehicle `{res['vehicle']}`; every route certified (flyable's certified check, as "
        f"`flypath plan`).",
        "",
        f"**Load.** The load average was {res.get('load_start', '?')} (1 / 5 / 15 min) when "
        f"the runs started; this benchmark alone keeps it near 1. Where it is higher, other "
        f"work shared the cores: the absolute times are inflated, the per-route ratios still "
        f"come from interleaved queries of the same run, and the Dask speed-up is bounded by "
        f"the share of the cores the workers got.",
        "",
    ]
    if a is None:
        lines.append("*Not run yet.*")
    else:
        lines += [
            "## Per city against one shot",
            "",
            f"- `City` built in {a['build_s'] * 1e3:.0f} ms (shapes, certified check; the "
            f"visibility pieces at the default inflation below 300 obstacles, and from 300 on "
            f"none: the mesh of the default polygons is built by the first query).",
            f"- Matrix of {a['pairs']} routes: {a['wall_s']:.1f} s, {a['solved']} certified "
            f"routes; amortised {a['amortised_ms']:.1f} ms per route (build + matrix, flight "
            f"time included), of which route planning **{a['amortised_plan_ms']:.1f} ms** "
            f"(build + each route's planning time).",
            f"- Same run, a sample of {a['sample']} of those queries (seeded), each planned "
            f"by `Flyable().solve` (warm, in process) and by `City.route`:",
            "",
            f"({a['fallback']} of the sample's routes came from the g2-bezier-rrt fallback.)",
            "",
            "| per route (ms) | mean | median |",
            "|---|---:|---:|",
            f"| one-shot `flyable` (`Flyable().solve`) | {a['flyable_ms']:.1f} | "
            f"{a['flyable_med_ms']:.1f} |",
            f"| `City.route` | {a['city_ms']:.1f} | {a['city_med_ms']:.1f} |",
            f"| flight time (`speed_profile`, either) | {a['time_ms']:.1f} | "
            f"{a['time_med_ms']:.1f} |",
            "",
            f"- Route planning: one-shot `flyable` {a['flyable_ms']:.1f} ms against the "
            f"matrix's amortised {a['amortised_plan_ms']:.1f} ms: "
            f"**{a['flyable_ms'] / a['amortised_plan_ms']:.2f}x** faster per route "
            f"(sample against sample: mean {a['flyable_ms'] / a['city_ms']:.2f}x, median "
            f"{a['flyable_med_ms'] / a['city_med_ms']:.2f}x). A matrix cell "
            f"(route and flight time) from one-shot `flyable` would cost "
            f"{a['flyable_ms'] + a['time_ms']:.1f} ms against the matrix's amortised "
            f"{a['amortised_ms']:.1f} ms: "
            f"**{(a['flyable_ms'] + a['time_ms']) / a['amortised_ms']:.2f}x**. A separate "
            f"`flypath plan` process per route also pays its start (about 1 s warm, "
            f"docs/results/first-run.md).",
            f"- Identical: {a['same_segments']}/{a['sample']} routes the same segments bit for "
            f"bit as `flyable`'s, {a['same_length']}/{a['sample']} lengths equal to the "
            f"matrix's; statuses equal {a['same_status']}/{a['sample']}.",
            f"- Symmetry (what must hold): a route a -> b and b -> a are planned separately "
            f"(the search runs from the start) and may differ; over the matrix the largest "
            f"|len(a->b) - len(b->a)| is {a['asym_max_m']:.3g} m (median "
            f"{a['asym_med_m']:.3g} m), {a['asym_equal']} of {a['asym_pairs']} pairs equal "
            f"to the bit.",
            "",
        ]
    o = res.get("other")
    if o is not None:
        lines += [
            f"### With `--vehicle {o['vehicle']}` (the default vehicle)",
            "",
            f"The same points, a sample of {o['sample']} queries, `Flyable().solve` against "
            f"`City.route` (a `City` of its own); corners sized for the vehicle's lateral jerk "
            f"take more repair rounds, each of which rebuilds the search pieces in `flyable`:",
            "",
            "| per route (ms) | mean | median |",
            "|---|---:|---:|",
            f"| one-shot `flyable` | {o['flyable_ms']:.1f} | {o['flyable_med_ms']:.1f} |",
            f"| `City.route` | {o['city_ms']:.1f} | {o['city_med_ms']:.1f} |",
            f"| flight time (jerk-limited `speed_profile`) | {o['time_ms']:.1f} | "
            f"{o['time_med_ms']:.1f} |",
            "",
            f"Route planning **{o['flyable_ms'] / o['city_ms']:.2f}x** faster (mean; median "
            f"{o['flyable_med_ms'] / o['city_med_ms']:.2f}x); {o['same_segments']}/"
            f"{o['sample']} routes the same segments bit for bit, statuses equal "
            f"{o['same_status']}/{o['sample']}; {o['fallback']} from the fallback.",
            "",
        ]
    lines += ["## Dask: 1 worker against 2", ""]
    if not d:
        lines.append("*Not run yet.*")
    else:
        lines += [
            f"Matrix of the first {d['points']} points ({d['pairs']} routes), `LocalCluster` "
            f"worker processes of one thread each, warmed up first; the wall time includes "
            f"shipping the city (once per worker: `scatter(..., broadcast=True)`).",
            "",
            "| workers | wall (s) | ms per route | identical to local |",
            "|---:|---:|---:|---|",
        ]
        for w in ("1", "2"):
            if w in d:
                lines.append(f"| {w} | {d[w]['wall_s']:.1f} | {d[w]['per_ms']:.1f} | "
                             f"{'yes' if d[w]['same'] else 'NO'} |")
        if "1" in d and "2" in d:
            up = d["1"]["wall_s"] / d["2"]["wall_s"]
            lines += ["", f"Speed-up of 2 workers over 1: **{up:.2f}x** ({res['cores']} "
                          f"cores; load average before the Dask runs {d['load']})."]
            if "spare_before" in d or "spare_after" in d:
                spare = " and ".join(f"{d[k]:.2f}x {w}" for k, w in
                                     (("spare_before", "before"), ("spare_after", "after"))
                                     if k in d)
                lines += ["", f"What the machine gave any two CPU-bound processes at the "
                              f"time (two busy loops side by side against one, "
                              f"`spare_cores()`): {spare} the Dask runs; 2.00x on two free "
                              f"cores. That is the ceiling of a 2-worker speed-up then."]
    for e in res.get("dask_earlier", []):
        if "1" in e and "2" in e:
            lines += ["", f"Earlier run: first {e['points']} points ({e['pairs']} routes), "
                          f"1 worker {e['1']['wall_s']:.1f} s, 2 workers {e['2']['wall_s']:.1f} s "
                          f"({e['1']['wall_s'] / e['2']['wall_s']:.2f}x), identical to local: "
                          f"{'yes' if e['1']['same'] and e['2']['same'] else 'NO'}; load "
                          f"average before it {e['load']}."]
    lines += ["", "Raw numbers: [matrix.json](matrix.json)."]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    path.with_suffix(".json").write_text(json.dumps(res, indent=1) + "\n", encoding="utf-8")


def sample_phase(city: City, pts: np.ndarray, m: Matrix | None, pairs: list[tuple[int, int]],
                 seed: int, progress: bool, desc: str) -> dict[str, Any]:
    """``flyable`` one-shot against ``City.route`` on ``pairs`` (same run, alternating)."""
    fl = Flyable(city.options)
    tf, tc, tt = [], [], []
    same_seg = same_len = same_st = fallback = 0
    for i, j in tqdm(pairs, desc=desc, disable=not progress):
        t = time.perf_counter()
        a = fl.solve(city.problem(pts[i], pts[j]), rng=pair_seed(seed, i, j))
        tf.append(time.perf_counter() - t)
        t = time.perf_counter()
        b = city.route(pts[i], pts[j], rng=pair_seed(seed, i, j))
        tc.append(time.perf_counter() - t)
        if b.success:
            t = time.perf_counter()
            city.flight_time(b.segments)
            tt.append(time.perf_counter() - t)
        fallback += "fallback" in b.stats
        same_seg += bool(np.array_equal(a.segments, b.segments))
        same_st += a.status == b.status
        if m is not None:
            ln = float(bezier.arc_length(a.segments).sum()) if a.success else math.nan
            mine = m.length_m[i, j]
            same_len += bool(ln == mine or (math.isnan(ln) and math.isnan(mine)))
            same_st -= m.status[i, j] != a.status.value
    return {"sample": len(pairs), "flyable_ms": 1e3 * float(np.mean(tf)),
            "flyable_med_ms": 1e3 * float(np.median(tf)), "city_ms": 1e3 * float(np.mean(tc)),
            "city_med_ms": 1e3 * float(np.median(tc)), "time_ms": 1e3 * float(np.mean(tt)),
            "time_med_ms": 1e3 * float(np.median(tt)), "same_segments": same_seg,
            "same_length": same_len, "same_status": int(same_st), "fallback": fallback}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100)
    ap.add_argument("--dask-points", type=int, default=None,
                    help="points of the Dask matrix (default: --points)")
    ap.add_argument("--sample", type=int, default=200, help="queries planned by flyable too")
    ap.add_argument("--vehicle", default="point")
    ap.add_argument("--vehicle-sample", type=int, default=60,
                    help="queries planned by flyable and City with --other-vehicle too")
    ap.add_argument("--other-vehicle", default="delivery-quad")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="docs/results/matrix.md")
    ap.add_argument("--phase", choices=("all", "local", "vehicle", "dask", "report"),
                    default="all",
                    help="local: the matrix and the samples; dask: the Dask runs against the "
                         "local matrix kept by a local phase (matrix-local.npz beside --out)")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    keep = out.parent / "matrix-local.npz"
    if args.phase == "report":  # the report again from matrix.json, nothing run
        write_report(out, json.loads(out.with_suffix(".json").read_text(encoding="utf-8")))
        return
    progress = not args.no_progress
    import os

    scenario = generate_city(1000.0, seed=0)
    vehicle = None if args.vehicle == "point" else args.vehicle
    _warm()
    t0 = time.perf_counter()
    city = City(scenario, vehicle)
    build = time.perf_counter() - t0
    rng = np.random.default_rng(args.seed)
    pts = street_points(city, args.points, rng)
    n = len(pts)
    if args.phase in ("dask", "vehicle"):
        res = json.loads(out.with_suffix(".json").read_text(encoding="utf-8"))
        res["commands"] = res.get("commands", [res["command"]]) + \
            ["python benchmarks/matrix.py " + " ".join(sys.argv[1:]) + f"   # at {_git()}"]
        z = np.load(keep)
        if not np.array_equal(z["points"], pts):
            raise SystemExit("matrix-local.npz is of other points: run --phase local first")
        m = Matrix(pts, tuple(str(i) for i in range(n)), z["length_m"], z["time_s"],
                   z["status"].astype(str), z["iterations"])
    else:
        res = {
            "command": "python benchmarks/matrix.py " + " ".join(sys.argv[1:])
            + f"   # at {_git()}",
            "commit": _git(), "machine": f"{platform.machine()}, {os.cpu_count()} cores, "
            f"Python {platform.python_version()}", "cores": os.cpu_count(),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "vehicle": args.vehicle, "points": args.points,
            "obstacles": len(city.world.obstacles),
            "load_start": " / ".join(f"{x:.2f}" for x in os.getloadavg()),
        }
        (out.parent / "matrix-points.csv").write_text(
            "id,x,y\n" + "".join(f"p{k},{x!r},{y!r}\n" for k, (x, y) in
                                 enumerate(pts.tolist())), encoding="utf-8")
        write_report(out, res)
        pairs = n * (n - 1)
        bar = tqdm(total=pairs, desc="local matrix", disable=not progress, unit="route")
        m = city.matrix(pts, seed=args.seed, progress=bar.update)
        bar.close()
        np.savez_compressed(keep, points=pts, length_m=m.length_m, time_s=m.time_s,
                            status=m.status.astype("U16"), iterations=m.iterations)
        flat = [(i, j) for i in range(n) for j in range(n) if i != j]
        srng = np.random.default_rng([args.seed, 1])
        pick = srng.choice(len(flat), size=min(args.sample, len(flat)), replace=False)
        sample = sample_phase(city, pts, m, [flat[int(k)] for k in pick], args.seed, progress,
                              "sample: flyable vs City")
        up = np.triu_indices(n, 1)
        diff = np.abs(m.length_m[up] - m.length_m.T[up])
        diff = diff[np.isfinite(diff)]
        assert m.plan_s is not None
        res["local"] = {
            "build_s": build, "pairs": pairs, "wall_s": m.wall_s, "solved": m.solved,
            "amortised_ms": 1e3 * (build + m.wall_s) / pairs,
            "amortised_plan_ms": 1e3 * (build + float(m.plan_s.sum())) / pairs,
            **sample,
            "asym_max_m": float(diff.max(initial=0.0)), "asym_med_m": float(np.median(diff)),
            "asym_equal": int((diff == 0).sum()), "asym_pairs": int(diff.shape[0]),
        }
        write_report(out, res)
    if args.phase in ("all", "local", "vehicle") and args.vehicle_sample:
        flat = [(i, j) for i in range(n) for j in range(n) if i != j]
        vrng = np.random.default_rng([args.seed, 2])
        vpick = vrng.choice(len(flat), size=min(args.vehicle_sample, len(flat)), replace=False)
        other = City(scenario, args.other_vehicle)
        res["other"] = {"vehicle": args.other_vehicle, **sample_phase(
            other, pts, None, [flat[int(k)] for k in vpick], args.seed, progress,
            f"sample ({args.other_vehicle}): flyable vs City")}
        write_report(out, res)
    if args.phase in ("local", "vehicle"):
        return
    k = args.dask_points or n
    sub = pts[:k]
    if "dask" in res:  # an earlier Dask run is kept in the report
        res.setdefault("dask_earlier", []).append(res["dask"])
    res["dask"] = {"points": k, "pairs": k * (k - 1),
                   "load": " / ".join(f"{x:.2f}" for x in os.getloadavg()),
                   "spare_before": spare_cores()}
    local = Matrix(sub, tuple(str(i) for i in range(k)), m.length_m[:k, :k],
                   m.time_s[:k, :k], m.status[:k, :k], m.iterations[:k, :k])
    for workers in (1, 2):
        dm = dask_run(city, sub, workers, args.seed, progress)
        res["dask"][str(workers)] = {"wall_s": dm.wall_s,
                                     "per_ms": 1e3 * dm.wall_s / (k * (k - 1)),
                                     "same": dm.same_results(local)}
        write_report(out, res)
    res["dask"]["spare_after"] = spare_cores()
    write_report(out, res)


if __name__ == "__main__":
    main()
