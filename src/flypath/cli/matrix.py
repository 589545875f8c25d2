"""``flypath matrix``: the N x N matrix of certified flyable routes between points, on one
city prepared once (:class:`flypath.city.City`), locally or on Dask (docs/matrix.md)."""

from __future__ import annotations

import argparse
from typing import Any

from flypath.cli.common import (
    EXIT_NO_PATH,
    EXIT_OK,
    POINT,
    add_mesh,
    add_scene,
    finite,
    keep_mesh,
    load_scene,
    positive_int,
    printable,
    seed,
    vehicle_from,
)

DEFAULT_OUT = "matrix.csv"


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "matrix", help="N x N matrix of flyable route lengths and flight times between points",
        description="Plan the certified flyable route between every ordered pair of the points "
                    "of a CSV file (header x,y or id,x,y) on one city prepared once, and write "
                    "their lengths, flight times and statuses: CSV (one row per pair) or JSON "
                    "(N x N arrays) by the suffix of --out. With --scheduler the queries run on "
                    "a Dask cluster, with the same results. See docs/matrix.md.")
    add_scene(p)
    p.add_argument("--points", required=True, metavar="CSV",
                   help="the points: header x,y or id,x,y, one point per row (m)")
    p.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                   help="the aircraft (a preset, a JSON file, or 'point' for the paper's point "
                        "model; default: the default preset), as 'flypath plan --vehicle'")
    p.add_argument("--kappa-max", type=finite("kappa-max", 0.0), default=None,
                   help="curvature limit 1/m (default: the vehicle's)")
    p.add_argument("--seed", type=seed, default=0,
                   help="seed of the queries' generators (only a fallback route draws from "
                        "them; default 0)")
    p.add_argument("--out", default=DEFAULT_OUT,
                   help=f"output: .json for N x N arrays, else CSV (default {DEFAULT_OUT})")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on a Dask cluster (needs the 'distributed' extra); the scheduler "
                        "and its workers must be trusted (results come back pickled)")
    add_mesh(p)
    p.add_argument("--chunk", type=positive_int, default=None,
                   help="queries per Dask task (default: about four tasks per worker thread)")
    for name, what in (("ca", "the CA that signed the cluster's certificates"),
                       ("cert", "this client's certificate"), ("key", "this client's key")):
        p.add_argument(f"--tls-{name}", default=None, metavar="FILE",
                       help=f"TLS to the scheduler (a tls:// address): {what}")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from flypath.city import City, read_points
    from flypath.cli.bench import _security

    scenario = load_scene(args.scenario, args.footprints)
    ids, points = read_points(args.points)
    security = _security(args)
    vehicle = vehicle_from(args, scenario.kappa_max)
    kappa = args.kappa_max if vehicle is None else vehicle.kappa_max
    city = City(scenario, vehicle, kappa_max=kappa)
    keep_mesh(city, args.mesh)
    m = city.matrix(points, ids, seed=args.seed, scheduler=args.scheduler, security=security,
                    chunk=args.chunk)
    who = POINT if vehicle is None else vehicle.name
    m.write(args.out, scenario=scenario.name, vehicle=who, kappa_max=city.kappa_max,
            seed=args.seed, planner="flyable")
    n = len(m)
    pairs = n * (n - 1)
    missing = pairs - m.solved
    per = 1e3 * m.wall_s / pairs if pairs else 0.0
    print(f"matrix: {printable(scenario.name)}, {n} points, {m.solved}/{pairs} certified routes"
          f" ({who}) in {m.wall_s:.1f} s ({per:.1f} ms per route, {printable(m.where)})"
          + (f", {missing} without a route" if missing else "")
          + f"; wrote {printable(args.out)}")
    return EXIT_OK if missing == 0 else EXIT_NO_PATH
