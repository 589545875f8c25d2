"""``flypath bench``: planners x scenarios x seeds, tables and figures (docs/bench.md)."""

from __future__ import annotations

import argparse
import shlex
import sys
from typing import Any

from flypath.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_NO_PATH,
    EXIT_OK,
    add_footprints,
    finite,
    positive_int,
    printable,
    seed,
)
from flypath.errors import OptionError


def add_parser(sub: Any) -> None:
    b = sub.add_parser(
        "bench",
        help="benchmark planners over scenarios and seeds: runs.csv, summary.md, figures",
        description=(
            "Run each planner RUNS times on each scenario and write DIR/runs.csv (one row per "
            "run, with the 'flypath plan' command that re-runs it), DIR/summary.md (the paper's "
            "Table 1 layout) and figures; with --sweep, a parameter sweep (sweep.md, sweep.csv, "
            "plots). See docs/bench.md."
        ),
    )
    b.add_argument("scenarios", nargs="+", metavar="SCENARIO",
                   help="scenario JSON files or bundled scene names")
    b.add_argument("--planners", nargs="+", default=None, metavar="SPEC",
                   help="'all', or planner specs NAME[:key=value,...] separated by spaces or "
                        "commas (default: all; with --sweep: bezier-rrt with continuity c2 and c1)")
    b.add_argument("--runs", type=positive_int, default=50, help="runs per planner and scene "
                   "(default 50)")
    b.add_argument("--seed", type=seed, default=0,
                   help="base seed; run i's seed comes from SeedSequence(seed) (default 0)")
    b.add_argument("--jobs", type=positive_int, default=1, help="local worker processes")
    b.add_argument("--out", default="bench", metavar="DIR", help="output folder (default bench)")
    b.add_argument("--max-iter", type=positive_int, default=None,
                   help="iteration budget per run (default 5000)")
    b.add_argument("--kappa-max", type=finite("kappa-max", 0.0), default=None,
                   help="curvature limit 1/m (default: each scenario's, else 0.5)")
    add_footprints(b)
    b.add_argument("--sweep", default=None, metavar="KEY=V1,V2,...",
                   help="sweep a planner option (samples, step, ...) or kappa_max")
    b.add_argument("--check-segments", type=positive_int, default=2000,
                   help="--sweep samples: random segments per scene for the check error "
                        "(default 2000)")
    b.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on a Dask cluster (needs the 'distributed' extra); the scheduler "
                        "and its workers must be trusted (results come back pickled)")
    for name, what in (("ca", "the CA that signed the cluster's certificates"),
                       ("cert", "this client's certificate"), ("key", "this client's key")):
        b.add_argument(f"--tls-{name}", default=None, metavar="FILE",
                       help=f"TLS to the scheduler (a tls:// address): {what}")
    b.add_argument("--no-figures", action="store_true", help="tables only")
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    b.set_defaults(run=run)


def _security(args: argparse.Namespace) -> Any:
    """TLS for the connection to the scheduler, from --tls-ca/--tls-cert/--tls-key (all three,
    or none: then dask's own configuration applies)."""
    files = (args.tls_ca, args.tls_cert, args.tls_key)
    if not any(files):
        return None
    if not all(files) or args.scheduler is None:
        raise OptionError("tls", [f for f in files if f],
                          "give --tls-ca, --tls-cert and --tls-key together, with --scheduler")
    from flypath.benchmark import tls_security

    return tls_security(*files)


def run(args: argparse.Namespace) -> int:
    from flypath import benchmark

    command = "flypath " + " ".join(shlex.quote(a) for a in args.argv)
    common: dict[str, Any] = {
        "runs": args.runs, "seed": args.seed, "jobs": args.jobs, "out": args.out,
        "max_iter": args.max_iter, "scheduler": args.scheduler, "security": _security(args),
        "progress": not args.no_progress, "figures": not args.no_figures, "command": command,
    }
    if args.sweep is not None:
        if args.kappa_max is not None:
            print("flypath: error: --kappa-max: cannot be combined with --sweep (sweep "
                  "kappa_max=... instead)", file=sys.stderr)
            return EXIT_BAD_INPUT
        res = benchmark.sweep(args.scenarios, args.sweep, args.planners,
                              check_segments=args.check_segments, **common)
    else:
        res = benchmark.bench(args.scenarios, args.planners or "all", kappa_max=args.kappa_max,
                              footprints=args.footprints, **common)
    where = args.scheduler or f"{args.jobs} process{'es' if args.jobs > 1 else ''}"
    print(f"bench: {len(res.records)} runs in {res.wall_s:.1f} s ({where})")
    if args.sweep is None:
        for s in benchmark.summarize(res.records):
            length = s.stats.get("length")
            total = s.stats.get("total_ms")
            print(f"  {printable(s.scenario):<10} {printable(s.planner):<28} SR {s.sr:5.1f} %"
                  + (f"  CR {s.cr:5.1f} %  length {length[0]:6.1f} m" if length else "")
                  + (f"  total {total[0]:8.1f} ms" if total else ""))
    for skipped in res.skipped:
        print(f"  left out (no option in the sweep): {skipped}")
    pngs = sum(1 for f in res.files if f.endswith(".png"))
    tables = [f for f in res.files if not f.endswith(".png")]
    print(f"wrote {', '.join(str(res.out / f) for f in tables)}"
          + (f" and {pngs} figures" if pngs else ""))
    if res.errors:
        print(f"flypath: error: {res.errors} runs raised an exception (status 'error' in "
              f"{res.out / 'runs.csv'})", file=sys.stderr)
        return EXIT_NO_PATH
    return EXIT_OK
