"""``flypath shortest``: the shortest route ignoring curvature (a lower bound)."""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

from flypath.cli.common import (
    EXIT_NO_PATH,
    EXIT_OK,
    add_altitude,
    add_scene,
    at_altitude,
    finite,
    load_scene,
    positive_int,
    printable,
)
from flypath.errors import OptionError
from flypath.limits import check_limit
from flypath.spatial.navmesh import NavMesh, mesh_key
from flypath.world.shortest import CORNER_SIDES, avoided_polygons, lower_bound

LANDMARKS = 4
"""Landmarks of a kept mesh (:meth:`flypath.spatial.navmesh.NavMesh.with_landmarks`)."""


def add_parser(sub: Any) -> None:
    sh = sub.add_parser(
        "shortest",
        help="length of the shortest collision-free route ignoring curvature (a lower bound)",
        description="Visibility graph over the true obstacles, no-fly zones and keep-in "
                    "boundary, each offset by the safety margin (rounded corners and circles "
                    "replaced by inscribed polygons, touching obstacles merged), so the length "
                    "is a true lower bound for every route.",
    )
    add_scene(sh)
    add_altitude(sh)
    sh.add_argument("--safety-margin", type=finite("safety-margin", 0.0, strict=False),
                    default=None,
                    help="keep this far from every obstacle (m; default: the scenario's)")
    sh.add_argument("--sides", type=positive_int, default=64,
                    help="sides of the polygons inscribed in circles (default 64; the rounded "
                         "corners of offsets by the margin take at most 16 per full turn)")
    sh.add_argument("--mesh", metavar="FILE", default=None,
                    help="keep the city's navigation mesh in FILE (.npz): read when it was made "
                         "for this scene, margin and sides, else built (with landmarks for "
                         "fast queries) and written; later runs then query it only")
    sh.set_defaults(run=run)


def _with_mesh(path: str, scenario: Any, world: Any, sides: int) -> tuple[float, Any]:
    """The lower bound through the mesh kept in ``path`` (read, or built and written)."""
    polys = avoided_polygons(world.obstacles, margin=world.margin, sides=sides)
    key = mesh_key(polys, world.lo, world.hi, LANDMARKS)
    t0 = time.perf_counter()
    mesh = NavMesh.load(path, key)
    if mesh is None:
        mesh = NavMesh.build(polys, world.lo, world.hi).with_landmarks(LANDMARKS)
        mesh.save(path, key)
        print(f"mesh: built in {time.perf_counter() - t0:.2f} s ({mesh.n_triangles} triangles, "
              f"{LANDMARKS} landmarks), written to {printable(path)}")
    else:
        print(f"mesh: read from {printable(path)} in {time.perf_counter() - t0:.2f} s")
    t0 = time.perf_counter()
    line = mesh.polyline(scenario.start, scenario.goal)
    print(f"query: {1000 * (time.perf_counter() - t0):.1f} ms ({line.expanded} search nodes)")
    return line.length, line.points


def run(args: argparse.Namespace) -> int:
    scenario = load_scene(args.scenario, args.footprints, args.safety_margin)
    if args.sides < 3:
        raise OptionError("sides", args.sides, "must be >= 3")
    check_limit("sides", args.sides)
    scenario = at_altitude(scenario, args.altitude)
    world = scenario.world(args.safety_margin)
    if args.mesh is None:
        length, pts = lower_bound(world.obstacles, scenario.start, scenario.goal, world.lo,
                                  world.hi, margin=world.margin, sides=args.sides)
    else:
        length, pts = _with_mesh(args.mesh, scenario, world, args.sides)
    if not math.isfinite(length):
        print(f"no route: {printable(scenario.name)}: start and goal are not connected")
        return EXIT_NO_PATH
    layer = "" if args.altitude is None else f" at {args.altitude:g} m"
    print(f"shortest route (lower bound): {printable(scenario.name)}{layer}: {length:.3f} m "
          f"through "
          f"{len(pts) - 2} obstacle vertices, {world.margin:g} m from every obstacle "
          f"(circles as inscribed {args.sides}-gons"
          + (f", rounded corners as inscribed arcs of {min(args.sides, CORNER_SIDES)} sides "
             "per turn)" if world.margin > 0 else ")"))
    return EXIT_OK
