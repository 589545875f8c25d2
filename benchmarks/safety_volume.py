"""Safety at volume: plan many routes across generated scenes and settings and check every one.

    python benchmarks/safety_volume.py --routes 10000 --out docs/results/safety-volume.md

Scenes: random 100 m scenes of the paper's three densities (``flypath generate --density``) and
400 m street districts, straight or turned (``flypath generate city``), fresh seeds; each scene
serves ``--per-scene`` routes between random free points. Settings drawn per route: planner
(``flyable``, ``g2-bezier-rrt``), curvature limit (0.2, 0.5, 1.0 1/m), safety margin (0, 1,
2 m), start heading (none, or any direction, towards or away from the goal). Each returned
route is checked three ways, none of them the planner's own:

- collision: flypath's exact verification (:func:`flypath.checking.verify_path`, 2 000 samples
  per segment against the exact obstacles grown by the margin), and an independent one: the
  distance from 20 000 points along the route to the obstacles' true shapes (circles exactly,
  rectangles and polygons by shapely's STR tree), which must be positive and at least the
  margin (less 1e-6 m);
- curvature: the largest curvature on 2 000 samples per segment, against ``kappa_max``
  (1e-9 relative tolerance);
- G2: the largest jumps of heading and signed curvature at the joints (``flypath.metrics``),
  against 1e-9, or against the joint's double-precision resolution where that is coarser
  (:func:`flypath.metrics.g2_excess`: a 6 mm leg at 180 m coordinates resolves curvature to
  about 6e-9 1/m).

Prints the counts (routes, found, collisions, curvature violations, G2 breaks) and the worst
case of each, with the seed and settings that reproduce it.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from tqdm import tqdm

from flypath.checking import clearance, verify_path
from flypath.geometry import bezier
from flypath.metrics import g2_excess, path_metrics
from flypath.planners import Budget, Problem, make_planner
from flypath.world import Circle, Polygon
from flypath.world.generate import generate_city, generate_scene

PLANNERS = ("flyable", "g2-bezier-rrt")
KAPPAS = (0.2, 0.5, 1.0)
MARGINS = (0.0, 1.0, 2.0)
G2_TOL = 1e-9


@dataclass
class Outcome:
    case: str
    found: bool
    collides: bool = False
    independent_hit: bool = False
    kappa_excess: float = 0.0
    g2_jump: float = 0.0
    g2_excess: float = 0.0


def _scene(rng: np.random.Generator, i: int):  # type: ignore[no-untyped-def]
    kind = rng.integers(4)
    if kind < 3:
        density = ("low", "medium", "high")[kind]
        return f"scene {density} seed {i}", generate_scene(density, seed=i)
    angle = float(rng.choice([0.0, 15.0, 30.0, 45.0]))
    return (f"city 400 m angle {angle:g} seed {i}",
            generate_city(400.0, 60.0, 12.0, seed=i, angle=angle))


class _TrueShapes:
    """The scene's obstacles as they are, for a distance check independent of flypath's:
    circles exactly (``|p - c| - r``), rectangles and polygons by shapely (an STR tree)."""

    def __init__(self, scene) -> None:  # type: ignore[no-untyped-def]
        circles = [o for o in scene.obstacles if isinstance(o, Circle)]
        self.centres = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
        self.radii = np.array([c.radius for c in circles], dtype=float)
        others = [o.geometry() if isinstance(o, Polygon) else shapely.box(*o.min, *o.max)
                  for o in scene.obstacles if not isinstance(o, Circle)]
        self.tree = shapely.STRtree(others) if others else None

    def distance(self, pts: np.ndarray) -> np.ndarray:
        d = np.full(pts.shape[0], np.inf)
        if self.radii.size:
            dc = np.hypot(pts[:, None, 0] - self.centres[None, :, 0],
                          pts[:, None, 1] - self.centres[None, :, 1]) - self.radii[None, :]
            d = np.minimum(d, dc.min(axis=1))
        if self.tree is not None:
            idx, dist = self.tree.query_nearest(shapely.points(pts), return_distance=True,
                                                all_matches=False)
            np.minimum.at(d, idx[0], dist)
        return d


def _independent_clearance(shapes: _TrueShapes, segs: np.ndarray) -> float:
    """The route's smallest distance (m) to a true shape by this check: 0 inside a rectangle
    or polygon (shapely), negative inside a circle."""
    n = max(20, 20_000 // segs.shape[0])
    pts = bezier.evaluate(segs, np.linspace(0.0, 1.0, n)).reshape(-1, 2)
    return float(shapes.distance(pts).min())


def _free_point(rng: np.random.Generator, scene, world, need: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    lo, hi = np.asarray(scene.lo), np.asarray(scene.hi)
    for _ in range(200):
        p = lo + (hi - lo) * rng.uniform(0.02, 0.98, 2)
        if float(clearance(world, p[None])[0]) > need:
            return p
    raise RuntimeError("no free point")


def one(scene, shapes, world0, seed: int, name: str) -> Outcome:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(seed)
    planner = str(rng.choice(PLANNERS))
    kmax = float(rng.choice(KAPPAS))
    margin = float(rng.choice(MARGINS))
    heading = None if rng.random() < 0.4 else float(rng.uniform(-math.pi, math.pi))
    start, goal = (_free_point(rng, scene, world0, margin + 0.5) for _ in range(2))
    case = (f"{name}, {planner}, start {np.round(start, 3).tolist()}, goal "
            f"{np.round(goal, 3).tolist()}, kappa_max {kmax:g}, margin {margin:g}, start "
            f"heading {'none' if heading is None else f'{heading:.3f} rad'}, seed {seed}")
    world = scene.world(margin)
    problem = Problem(world, start, goal, kappa_max=kmax, start_heading=heading)
    res = make_planner(planner).solve(problem, budget=Budget(max_iter=5000), rng=seed)
    if not res.success:
        return Outcome(case, False)
    segs = res.segments
    v = verify_path(world, segs)
    t = np.linspace(0.0, 1.0, 2001)
    k = float(np.max(bezier.curvature(segs, t)))
    m = path_metrics(segs)
    g2 = max(float(m.kappa_jump), float(m.heading_jump_rad))
    clear = _independent_clearance(shapes, segs)  # a boundary point counts as a collision
    hit = clear <= 0.0 or clear < margin - 1e-6
    return Outcome(case, True, v.collides, hit,
                   max(0.0, k - kmax * (1 + 1e-9)), g2, g2_excess(segs, G2_TOL))


def scene_cases(i: int, seed: int, per_scene: int) -> list[Outcome]:
    """``per_scene`` routes on scene ``i`` (its kind and seed drawn from ``seed``)."""
    rng = np.random.default_rng(seed)
    name, scene = _scene(rng, i)
    shapes = _TrueShapes(scene)
    world0 = scene.world(0.0)
    seeds = np.random.SeedSequence(seed).generate_state(per_scene, dtype=np.uint32)
    return [one(scene, shapes, world0, int(s), name) for s in seeds]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--routes", type=int, default=10_000)
    ap.add_argument("--per-scene", type=int, default=25, help="routes per scene (default 25)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="also write the results as Markdown here")
    args = ap.parse_args(argv)
    n_scenes = -(-args.routes // args.per_scene)
    seeds = np.random.SeedSequence(args.seed).generate_state(n_scenes, dtype=np.uint32)
    t0 = time.perf_counter()
    outs: list[Outcome] = []
    with ProcessPoolExecutor(args.jobs) as pool:
        futs = [pool.submit(scene_cases, i, int(s), args.per_scene) for i, s in enumerate(seeds)]
        for fut in tqdm(as_completed(futs), total=len(futs), desc="scenes", unit="scene"):
            outs += fut.result()
    wall = time.perf_counter() - t0
    found = [o for o in outs if o.found]
    bad = {
        "collisions (flypath's exact check)": [o for o in found if o.collides],
        "collisions (independent check)": [o for o in found if o.independent_hit],
        "curvature over kappa_max": [o for o in found if o.kappa_excess > 0],
        f"G2 breaks (above {G2_TOL:g} and the joint's resolution)":
            [o for o in found if o.g2_excess > 0],
    }
    worst_g2 = max(found, key=lambda o: o.g2_jump) if found else None
    lines = ["# Safety at volume", "",
             f"`python benchmarks/safety_volume.py --routes {args.routes} --per-scene "
             f"{args.per_scene} --seed {args.seed}`"
             f" ({wall:.0f} s on {os.cpu_count()} cores)", "",
             "| | count |", "|---|---:|",
             f"| cases | {len(outs)} |", f"| routes found | {len(found)} |"]
    lines += [f"| {k} | {len(v)} |" for k, v in bad.items()]
    within = sum(1 for o in found if o.g2_jump > G2_TOL and o.g2_excess == 0)
    lines.append(f"| joint jumps above {G2_TOL:g} within the joint's resolution | {within} |")
    if worst_g2 is not None:
        lines += ["", f"Largest joint jump (heading or curvature): {worst_g2.g2_jump:.2e} "
                      f"({worst_g2.case})."]
    for k, v in bad.items():
        for o in v[:5]:
            lines.append(f"- {k}: {o.case}")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    return 0 if not any(bad.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
