"""``flypath import``: a scenario from GeoJSON footprints or a grid map."""

from __future__ import annotations

import argparse
import json
from typing import Any

from flypath._files import atomic_open
from flypath.cli.common import EXIT_OK, finite, pair, printable
from flypath.world import scenario_from_dict
from flypath.world.importers import DEFAULT_MARGIN_M, GRID_MARGIN_CELLS, import_map


def add_parser(sub: Any) -> None:
    p = sub.add_parser("import", help="make a scenario from GeoJSON footprints or a grid map")
    p.add_argument("map", help=".geojson (buildings), .yaml (ROS map_server) or .map (Moving AI)")
    p.add_argument("--origin", default=None, metavar="LAT,LON", help="GeoJSON: local origin")
    p.add_argument("--start", required=True, metavar="X,Y", help="start in metres")
    p.add_argument("--goal", required=True, metavar="X,Y", help="goal in metres")
    p.add_argument("--cell", type=finite("cell", 0.0), default=1.0,
                    help="grid cell size (m) where the file does not give it (default 1)")
    p.add_argument("--name", default=None, help="scenario name (default: the file name)")
    p.add_argument("--safety-margin", type=finite("safety-margin", 0.0, strict=False),
                   default=None, metavar="M",
                   help="clearance every route keeps from footprints, zones and the boundary "
                        f"(m; default {DEFAULT_MARGIN_M:g}, grid maps at most "
                        f"{GRID_MARGIN_CELLS:g} of a cell)")
    p.add_argument("--zones", default=None, metavar="FILE.geojson",
                   help="GeoJSON: a second file whose features are all no-fly zones")
    p.add_argument("--simplify", type=finite("simplify", 0.0, strict=False), default=0.0,
                   metavar="M", help="GeoJSON: simplify footprints outwards within M metres "
                                     "(never smaller; default 0: as they are)")
    p.add_argument("--allow-outside-image", action="store_true",
                   help="ROS map: read an image: that lies outside the YAML's folder (refused "
                        "by default)")
    p.add_argument("--out", default="scene.json", help="scenario file (default scene.json)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    origin = pair(args.origin, "origin") if args.origin else None
    data = import_map(args.map, origin=origin, start=pair(args.start, "start"),
                      goal=pair(args.goal, "goal"), cell=args.cell, name=args.name,
                      safety_margin=args.safety_margin, zones=args.zones,
                      simplify=args.simplify, allow_outside_image=args.allow_outside_image)
    scene = scenario_from_dict(data, source=args.map)  # validates before anything is written
    with atomic_open(args.out) as fh:
        json.dump(data, fh, indent=1)
    zones = f", {len(scene.zones)} no-fly zones" if scene.zones else ""
    keep_in = ", a keep-in boundary" if scene.boundary is not None else ""
    print(f"wrote {printable(args.out)}: {printable(scene.name)}, {len(scene.obstacles)} "
          f"obstacles{zones}{keep_in}, "
          f"bounds {list(scene.lo)}-{list(scene.hi)}, safety margin {scene.safety_margin:g} m")
    return EXIT_OK
