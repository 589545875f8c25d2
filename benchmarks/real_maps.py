"""Real street maps: the lower bound against an independent visibility graph, and the planners.

    python benchmarks/real_maps.py --out docs/results/real-maps

The two Moving AI street maps in ``benchmarks/data/realmaps`` (Boston, London; made from
OpenStreetMap), imported as ``flypath import MAP --cell 2`` does (blocked cells merged into one
outline per block, the grid's default safety margin), and their ten longest official problems
each (start and goal at cell centres). Per problem:

* ``flypath shortest`` (:func:`flypath.world.shortest.lower_bound`) against an **independent**
  shortest length: the dense visibility graph over the same polygons (the footprints offset by
  the margin, corners as inscribed arcs), each edge tested by shapely (an edge is blocked when
  it meets the polygons shrunk by 1e-7 m: touching and sliding along a wall are allowed, as
  the bound allows them), searched by Dijkstra (heapq);
* the default planner ``flyable`` (seed 0) and ``g2-bezier-rrt`` (seeds 0..4): success, length
  over the independent shortest length, every route verified (dense resampling, the margin),
  the repair rounds and whether ``flyable`` fell back to the tree planner.

The planners solve what ``flypath plan`` solves (``--vehicle default``: the default vehicle's
curvature limit, curvature rate and clearance), or, with ``--vehicle point``, the paper's
point at the scenario's curvature limit alone (no curvature rate: what this benchmark ran
before 2026-12-25). Writes ``summary.md`` and ``runs.csv``.
"""

from __future__ import annotations

import argparse
import csv
import heapq
import math
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from tqdm import tqdm

from flypath.checking import verify_path
from flypath.cli.common import vehicle_clearance
from flypath.geometry import bezier
from flypath.planners import Problem, default_budget, make_planner
from flypath.vehicle import load_vehicle
from flypath.world import Scenario, scenario_from_dict
from flypath.world.importers import import_movingai
from flypath.world.shortest import avoided_polygons, lower_bound

MAPS = ("Boston_0_256", "London_0_256")
MAP_DIR = Path(__file__).resolve().parent / "data" / "realmaps"
CELL = 2.0


def longest_problems(scen: Path, n: int) -> list[tuple[int, int, int, int, float]]:
    rows = [line.split("\t") for line in scen.read_text().splitlines()[1:] if line.strip()]
    rows.sort(key=lambda r: -float(r[8]))
    return [(int(r[4]), int(r[5]), int(r[6]), int(r[7]), float(r[8])) for r in rows[:n]]


def scene(path: Path, problem: tuple[int, int, int, int, float], height: int) -> Scenario:
    sx, sy, gx, gy, _ = problem
    centre = lambda x, y: ((x + 0.5) * CELL, (height - 1 - y + 0.5) * CELL)  # noqa: E731
    data = import_movingai(path, start=centre(sx, sy), goal=centre(gx, gy), cell=CELL)
    return scenario_from_dict(data, source=str(path))


def planned_problem(sc: Scenario, vehicle: str = "default") -> Problem:
    """The problem ``flypath plan`` solves for ``sc``: with the default vehicle (its curvature
    limit, curvature rate and clearance), or, for ``"point"``, the scenario's curvature limit
    alone."""
    if vehicle == "point":
        return Problem.from_scenario(sc)
    v = load_vehicle(None)
    sc, margin = vehicle_clearance(sc, v, None)
    return Problem.from_scenario(sc, kappa_max=sc.kappa_max or v.kappa_max,
                                 safety_margin=margin, turn_jerk=v.turn_jerk)


def map_scenes(name: str, n: int) -> list[tuple[tuple[int, int, int, int, float], Scenario]]:
    """Map ``name``'s ``n`` longest official problems, each with its scenario (:func:`scene`)."""
    path = MAP_DIR / f"{name}.map"
    height = int(next(line.split()[1] for line in path.read_text().splitlines()
                      if line.startswith("height")))
    return [(prob, scene(path, prob, height))
            for prob in longest_problems(MAP_DIR / f"{name}.map.scen", n)]


class DenseGraph:
    """The visibility graph of a map's polygons, built with numpy and shapely alone: nodes are
    the polygon vertices where the boundary turns convex (the only ones a shortest path bends
    at) that lie in free space; a pair is a candidate edge when the line through it does not
    cut into the polygon at either end (a shortest path only uses such *tangent* edges), and
    an edge when shapely finds it clear of the polygons shrunk by 1e-7 m."""

    def __init__(self, polygons: list[shapely.Polygon], lo: np.ndarray, hi: np.ndarray):
        self.blocked = shapely.union_all([g.buffer(-1e-7) for g in polygons])
        shapely.prepare(self.blocked)
        solid = shapely.union_all(polygons)
        shapely.prepare(solid)
        pts, nbrs = [], []
        for g in polygons:
            g = shapely.geometry.polygon.orient(g, 1.0)
            for ring in (g.exterior, *g.interiors):
                v = np.asarray(ring.coords)[:-1]
                prev, nxt = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
                e0, e1 = v - prev, nxt - v
                convex = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0] > 0
                pts.append(v[convex])
                nbrs.append(np.hstack([prev - v, nxt - v])[convex])
        nodes, nbr = np.vstack(pts), np.vstack(nbrs)
        inside = np.all((nodes >= lo) & (nodes <= hi), axis=1)
        keep = inside & ~shapely.contains_properly(solid, shapely.points(nodes))
        self.nodes, self.nbr = nodes[keep], nbr[keep]
        self.adj: list[list[tuple[int, float]]] = [[] for _ in range(len(self.nodes))]
        self.candidates = 0
        n = len(self.nodes)
        for i in range(n - 1):
            j = np.arange(i + 1, n)
            d = self.nodes[j] - self.nodes[i]
            j = j[self._tangent(i, d) & self._tangent_from(j, -d)]
            self.candidates += j.shape[0]
            ok = self.clear(self.nodes[i], self.nodes[j])
            dist = np.hypot(*(self.nodes[j[ok]] - self.nodes[i]).T)
            for jj, dd in zip(j[ok].tolist(), dist.tolist(), strict=True):
                self.adj[i].append((jj, dd))
                self.adj[jj].append((i, dd))

    def _tangent(self, i: int, d: np.ndarray) -> np.ndarray:
        """Directions ``d`` ``(k, 2)`` from node ``i`` that do not cut into its polygon."""
        a, b = self.nbr[i, :2], self.nbr[i, 2:]
        sa = d[:, 0] * a[1] - d[:, 1] * a[0]
        sb = d[:, 0] * b[1] - d[:, 1] * b[0]
        return ~(((sa > 0) & (sb < 0)) | ((sa < 0) & (sb > 0)))

    def _tangent_from(self, j: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Per node ``j[k]``, whether direction ``d[k]`` from it does not cut into its
        polygon."""
        a, b = self.nbr[j, :2], self.nbr[j, 2:]
        sa = d[:, 0] * a[:, 1] - d[:, 1] * a[:, 0]
        sb = d[:, 0] * b[:, 1] - d[:, 1] * b[:, 0]
        return ~(((sa > 0) & (sb < 0)) | ((sa < 0) & (sb > 0)))

    def clear(self, a: np.ndarray, bs: np.ndarray) -> np.ndarray:
        lines = shapely.linestrings(np.stack([np.broadcast_to(a, bs.shape), bs], axis=1))
        return ~shapely.intersects(self.blocked, lines)

    def shortest(self, start: np.ndarray, goal: np.ndarray) -> float:
        n = len(self.nodes)
        s_ok = self.clear(start, self.nodes)
        g_ok = self.clear(goal, self.nodes)
        dist = np.full(n, math.inf)
        best = math.dist(start, goal) if self.clear(start, goal[None])[0] else math.inf
        heap = [(float(math.dist(start, p)), i) for i, p in enumerate(self.nodes) if s_ok[i]]
        for d, i in heap:
            dist[i] = d
        heapq.heapify(heap)
        to_goal = np.where(g_ok, np.hypot(*(self.nodes - goal).T), math.inf)
        while heap:
            d, i = heapq.heappop(heap)
            if d > dist[i] or d >= best:
                continue
            best = min(best, d + to_goal[i])
            for j, w in self.adj[i]:
                if d + w < dist[j]:
                    dist[j] = d + w
                    heapq.heappush(heap, (d + w, j))
        return best


def run_map(name: str, n_problems: int, seeds: int, vehicle: str = "default",
            planners: list[str] | None = None) -> list[dict[str, Any]]:
    problems = map_scenes(name, n_problems)
    world = problems[0][1].world()
    t0 = time.perf_counter()
    polys = avoided_polygons(world.obstacles, margin=world.margin)
    geoms = []
    for i in range(len(polys)):
        r0, r1 = polys.poly_ring[i], polys.poly_ring[i + 1]
        rings = [polys.verts[polys.ring_start[r]: polys.ring_start[r + 1]] for r in range(r0, r1)]
        geoms.append(shapely.Polygon(rings[0], rings[1:]))
    dense = DenseGraph(geoms, world.lo, world.hi)
    dense_s = time.perf_counter() - t0
    rows = []
    seeds_of = {"flyable": [0], "g2-bezier-rrt": list(range(seeds))}
    runs = {p: seeds_of[p] for p in planners or seeds_of}
    for prob, s in tqdm(problems, desc=name, unit="problem"):
        problem = planned_problem(s, vehicle)
        w = problem.world
        t0 = time.perf_counter()
        bound = lower_bound(w.obstacles, s.start, s.goal, w.lo, w.hi, margin=w.margin)[0]
        bound_ms = 1e3 * (time.perf_counter() - t0)
        independent = dense.shortest(np.array(s.start), np.array(s.goal))
        base = {"map": name, "start": s.start, "goal": s.goal, "octile_cells": prob[4],
                "margin_m": w.margin, "outlines": len(s.obstacles), "shortest_m": bound,
                "shortest_ms": bound_ms, "independent_m": independent,
                "dense_nodes": len(dense.nodes), "dense_candidates": dense.candidates,
                "dense_build_s": dense_s}
        for planner, plan_seeds in runs.items():
            p = make_planner(planner)
            for seed in plan_seeds:
                t0 = time.perf_counter()
                res = p.solve(problem, budget=default_budget(p), rng=seed)
                row = {**base, "planner": planner, "seed": seed, "vehicle": vehicle,
                       "status": res.status.value, "ms": 1e3 * (time.perf_counter() - t0),
                       "fallback": bool(res.stats.get("fallback")),
                       "rounds": res.stats.get("rounds"),
                       "first_route_ms": res.stats.get("first_route_ms")}
                if res.success:
                    v = verify_path(w, res.segments)
                    length = float(bezier.arc_length(res.segments).sum())
                    row.update(verified=v.ok, min_clearance_m=v.min_clearance_m,
                               length_m=length, ratio=length / independent)
                rows.append(row)
    return rows


def summary(rows: list[dict[str, Any]], wall: float, argv: str) -> str:
    lines = [
        "# Real street maps (Moving AI, OpenStreetMap)",
        "",
        f"`python benchmarks/real_maps.py {argv}` on {platform.machine()} ({os.cpu_count()} "
        f"cores), Python {sys.version.split()[0]}; {wall:.0f} s. Rows: `runs.csv`. Maps "
        "imported with 2 m cells (blocked cells merged into outlines, the grid's default safety "
        "margin); the longest official problems of each. Vehicle: "
        + ("the default (as `flypath plan`: its curvature limit, curvature rate and clearance)"
           if rows and rows[0]["vehicle"] == "default" else
           "the paper's point (the curvature limit alone)")
        + ". Ratio = route length / the independent shortest length; fell back = `flyable` "
        "routes that came from its `g2-bezier-rrt` fallback; first = `flyable`'s time to its "
        "first route (then it shortens it: ms is the whole run).",
        "",
        "| map | problems | margin (m) | outlines | shortest = independent (max diff, m) | "
        "shortest ms (median) | planner | runs | SR (verified) | fell back | "
        "ratio: median (max) | min clearance (m) | first ms (median) | median ms |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in MAPS:
        mine = [r for r in rows if r["map"] == name]
        if not mine:
            continue
        per = {(r["start"], r["goal"]): r for r in mine}
        diff = max(abs(r["shortest_m"] - r["independent_m"]) for r in per.values())
        sms = np.median([r["shortest_ms"] for r in per.values()])
        for planner in ("flyable", "g2-bezier-rrt"):
            sel = [r for r in mine if r["planner"] == planner]
            if not sel:
                continue
            ok = [r for r in sel if r["status"] == "solved" and r.get("verified")]
            ratios = [r["ratio"] for r in ok]
            firsts = [r["first_route_ms"] for r in ok if r.get("first_route_ms") is not None]
            lines.append(
                f"| {name} | {len(per)} | {mine[0]['margin_m']:g} | {mine[0]['outlines']} "
                f"| {diff:.1e} | {sms:.0f} | {planner} | {len(sel)} "
                f"| {100 * len(ok) / len(sel):.0f} % "
                f"| {sum(bool(r['fallback']) for r in ok) if planner == 'flyable' else '–'} | "
                + (f"{np.median(ratios):.4f} ({max(ratios):.4f})" if ratios else "–")
                + f" | {min((r['min_clearance_m'] for r in ok), default=math.nan):.3f} "
                f"| {f'{np.median(firsts):.0f}' if firsts else '–'} "
                f"| {np.median([r['ms'] for r in sel]):.0f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=10, help="longest problems per map")
    ap.add_argument("--seeds", type=int, default=5, help="g2-bezier-rrt seeds per problem")
    ap.add_argument("--maps", nargs="+", default=list(MAPS))
    ap.add_argument("--vehicle", choices=("default", "point"), default="default",
                    help="plan as flypath plan does (the default vehicle) or for the paper's "
                         "point (the curvature limit alone)")
    ap.add_argument("--planners", nargs="+", default=["flyable", "g2-bezier-rrt"],
                    choices=("flyable", "g2-bezier-rrt"))
    ap.add_argument("--out", default="docs/results/real-maps")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = [r for m in args.maps
            for r in run_map(m, args.problems, args.seeds, args.vehicle, args.planners)]
    wall = time.perf_counter() - t0
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(out / "runs.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    text = summary(rows, wall, " ".join(sys.argv[1:] if argv is None else argv))
    (out / "summary.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
