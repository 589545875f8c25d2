"""Cost of one ``bezier-rrt`` iteration and of one N = 30 segment check, by backend.

    python benchmarks/iteration_cost.py --runs 30 --out docs/results/performance.md

Target: median cost of one iteration on medium <= 10 us, i.e. a full
5 000-iteration run in under 50 ms. Iteration cost of a run = its total planning time / its
iterations; the table gives the median over runs (seeds 0..runs-1) and the median full-run time
of the C2 variant, which always runs its whole budget.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import timeit
from pathlib import Path

import numpy as np
from tqdm import tqdm

from flypath.checking import SegmentChecker
from flypath.planners import Budget, Problem, make_planner
from flypath.world import bundled_scenario


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--out", default="docs/results/performance.md")
    args = ap.parse_args(argv)

    problem = Problem.from_scenario(bundled_scenario("medium"))
    rows = []
    configs = [(c, b) for c in ("c2", "c1") for b in ("numba", "numpy")]
    for continuity, backend in tqdm(configs, desc="configs"):
        planner = make_planner("bezier-rrt", continuity=continuity, backend=backend)
        per_iter, totals, checks = [], [], []
        for seed in range(args.runs):
            res = planner.solve(problem, budget=Budget(5000), rng=seed)
            per_iter.append(res.timing.total_ms * 1e3 / res.iterations)
            totals.append(res.timing.total_ms)
            cand = res.iterations - res.rejections["duplicate"]
            checks.append(res.timing.bezier_ms * 1e3 / max(1, cand))
        rows.append((continuity, backend, np.median(per_iter), np.median(totals),
                     np.median(checks)))

    # one segment check alone
    world = problem.world
    rng = np.random.default_rng(0)
    segs = rng.uniform(0, 100, (2000, 4, 2))
    check_rows = []
    for backend in ("numba", "numpy"):
        chk = SegmentChecker(world, samples=30, backend=backend)
        fn, fargs = chk.kernel()
        segs_c = [np.ascontiguousarray(s) for s in segs]
        reps = 5
        t = min(timeit.repeat(lambda fn=fn, fargs=fargs, segs_c=segs_c:
                              [fn(s, *fargs) for s in segs_c], number=1, repeat=reps))
        check_rows.append((backend, t / len(segs) * 1e6))

    lines = [
        "# Performance: bezier-rrt iteration cost",
        "",
        f"`python benchmarks/iteration_cost.py --runs {args.runs}` on "
        f"{platform.machine()} ({os.cpu_count()} cores), Python {sys.version.split()[0]}, "
        "medium scene (14 obstacles), N = 30, 5 000-iteration budget. "
        "Iteration cost = planning time / iterations, median over seeds.",
        "",
        "| continuity | backend | median µs / iteration | median ms / run | "
        "median µs in Bézier build + check per candidate |",
        "|---|---|---|---|---|",
    ]
    for c, b, it, tot, ck in rows:
        lines.append(f"| {c} | {b} | {it:.2f} | {tot:.1f} | {ck:.2f} |")
    lines += [
        "",
        "One N = 30 segment check alone (random segments over the medium map, mostly "
        "rejected early):",
        "",
        "| backend | µs / check |",
        "|---|---|",
    ]
    for b, us in check_rows:
        lines.append(f"| {b} | {us:.2f} |")
    lines += [
        "",
        "Target: <= 10 µs per iteration (a 5 000-iteration run under 50 ms). The C1 runs stop "
        "at their first route, so their ms / run is shorter than a full budget.",
        "",
    ]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
