"""``flypath generate``: a city district or a random 100 m scene."""

from __future__ import annotations

import argparse
import json
from typing import Any

from flypath._files import atomic_open
from flypath.cli.common import DEFAULT_SEED, EXIT_OK, finite, printable, seed
from flypath.world.generate import generate_city, generate_scene
from flypath.world.importers import DEFAULT_MARGIN_M


def add_parser(sub: Any) -> None:
    ge = sub.add_parser(
        "generate",
        help="generate a scenario: a city district (street grid) or a random 100 m scene",
        description="'city': a street grid with buildings of varied sizes (rectangles, round "
                    "towers, irregular footprints), start and goal at street crossings near "
                    "opposite corners. 'scene' (or just --density): a random 100 m x 100 m "
                    "scene with the obstacle count of the paper's low/medium/high maps.",
    )
    ge.add_argument("kind", nargs="?", choices=("city", "scene"), default=None,
                    help="city or scene (default: scene when --density is given)")
    ge.add_argument("--size", type=finite("size", 0.0), default=1000.0,
                    help="city: side of the map (m, default 1000)")
    ge.add_argument("--block", type=finite("block", 0.0), default=60.0,
                    help="city: block side between streets (m, default 60)")
    ge.add_argument("--street", type=finite("street", 0.0), default=12.0,
                    help="city: street width (m, default 12)")
    ge.add_argument("--angle", type=finite("angle"), default=0.0,
                    metavar="DEG", help="city: turn the street grid by DEG degrees (default 0)")
    ge.add_argument("--safety-margin", type=finite("safety-margin", 0.0, strict=False),
                    default=DEFAULT_MARGIN_M, metavar="M",
                    help=f"city: clearance every route keeps from the buildings (m, default "
                         f"{DEFAULT_MARGIN_M:g})")
    ge.add_argument("--heights", type=_heights, default=None, metavar="LO,HI",
                    help="city: each building's height drawn from LO-HI m (same streets as "
                         "without; default: no heights, every building a wall)")
    ge.add_argument("--density", choices=("low", "medium", "high"), default=None,
                    help="scene: obstacle density")
    ge.add_argument("--seed", type=seed, default=DEFAULT_SEED,
                    help="random seed, an integer >= 0 (default 0)")
    ge.add_argument("--out", default=None, help="scenario file (default: KIND.json)")
    ge.set_defaults(run=run, parser=ge)


def _heights(text: str) -> tuple[float, float]:
    lo, sep, hi = text.partition(",")
    try:
        if not sep:
            raise ValueError
        return float(lo), float(hi)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LO,HI in metres, got {text!r}") from None


def run(args: argparse.Namespace) -> int:
    parser = args.parser
    kind = args.kind or ("scene" if args.density else None)
    if kind is None:
        parser.error("generate: give a kind (city or scene) or --density")
    if kind == "city":
        if args.density:
            parser.error("generate city: --density is for 'scene' (the city's density comes "
                         "from --block and --street)")
        scene = generate_city(args.size, args.block, args.street, seed=args.seed,
                              angle=args.angle, safety_margin=args.safety_margin,
                              heights=args.heights)
    else:
        if args.heights is not None:
            parser.error("generate scene: --heights is for 'city'")
        scene = generate_scene(args.density or "medium", seed=args.seed)
    out = args.out or f"{kind}.json"
    with atomic_open(out) as fh:
        json.dump(scene.to_dict(), fh, indent=1)
    print(f"wrote {printable(out)}: {printable(scene.name)}, {len(scene.obstacles)} obstacles, "
          "bounds "
          f"{list(scene.lo)}-{list(scene.hi)}, start {list(scene.start)}, goal "
          f"{list(scene.goal)}")
    return EXIT_OK
