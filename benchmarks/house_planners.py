"""g2-bezier-rrt and flyable over the reference scenes, 50 seeds each, every route verified;
the certified checks against brute force; comparison figures.

    python benchmarks/house_planners.py --runs 50 --out docs/results

writes ``house-planners.md``, ``house-planners-runs.csv`` and figures under ``figures/``.
Seeds are 0..runs-1; a row re-runs alone with ``flypath plan SCENE --planner P --seed S``.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from flypath.checking import OK, SegmentChecker, verify_path
from flypath.geometry import bezier
from flypath.metrics import path_metrics
from flypath.planners import Budget, Problem, make_planner
from flypath.world import bundled_scenario
from flypath.world.shortest import lower_bound

SCENES = ["low", "medium", "high", "irregular"]
PLANNERS = ["g2-bezier-rrt", "flyable"]


def run_all(runs: int) -> tuple[list[dict], dict[str, float]]:
    rows = []
    bounds = {}
    jobs = [(s, p, seed) for s in SCENES for p in PLANNERS for seed in range(runs)]
    problems = {s: Problem.from_scenario(bundled_scenario(s)) for s in SCENES}
    for s, prob in problems.items():
        w = prob.world
        bounds[s] = lower_bound(w.obstacles, prob.start, prob.goal, w.lo, w.hi,
                                        margin=w.margin)[0]
    planners = {p: make_planner(p) for p in PLANNERS}
    for s, p, seed in tqdm(jobs, desc="house planners", unit="run"):
        prob = problems[s]
        res = planners[p].solve(prob, budget=Budget(5000), rng=seed)
        row: dict = {"scene": s, "planner": p, "seed": seed, "status": res.status.value,
                     "total_ms": res.timing.total_ms, "tree_ms": res.timing.tree_ms,
                     "bezier_ms": res.timing.bezier_ms, "iterations": res.iterations,
                     "fallback": bool(res.stats.get("fallback"))}
        if res.success:
            v = verify_path(prob.world, res.segments, samples=2000)
            m = path_metrics(res.segments)
            row.update(collided=v.collides, min_clearance_m=v.min_clearance_m,
                       kappa_max=v.kappa_max, kappa_jump=m.kappa_jump,
                       heading_jump=m.heading_jump_rad, length_m=m.length_m,
                       ratio=m.length_m / bounds[s], smoothness_rad=m.smoothness_rad)
        rows.append(row)
    return rows, bounds


def false_rejects(scene: str, n: int, rng: np.random.Generator) -> dict[str, float]:
    prob = Problem.from_scenario(bundled_scenario(scene))
    world = prob.world
    cert = SegmentChecker(world, kappa_max=prob.kappa_max, mode="certified")
    sampled = SegmentChecker(world, samples=30, kappa_max=prob.kappa_max)
    p0 = rng.uniform(world.lo, world.hi, (n, 2))
    segs = p0[:, None, :] + np.cumsum(rng.normal(0, 4, (n, 4, 2)), axis=1)
    segs[:, 0] = p0
    t = np.linspace(0, 1, 2001)
    codes = cert.check_batch(segs)
    scodes = sampled.check_batch(segs)
    free = np.array([not verify_path(world, s[None]).collides for s in segs])
    within = bezier.curvature(segs, t).max(axis=1) <= prob.kappa_max
    truth = free & within
    acc = codes == OK
    sacc = scodes == OK
    return {
        "segments": n, "truly_ok": int(truth.sum()),
        "cert_false_accepts": int((acc & ~truth).sum()),
        "cert_false_rejects": int((~acc & truth).sum()),
        "sampled_false_accepts": int((sacc & ~truth).sum()),
        "sampled_false_rejects": int((~sacc & truth).sum()),
    }


def stat(values: list[float], fmt: str = ".1f") -> str:
    if not values:
        return "–"
    a = np.asarray(values, dtype=float)
    return f"{a.mean():{fmt}} ± {a.std():{fmt}}"


def figures(out: Path) -> list[str]:
    os.environ.setdefault("MPLBACKEND", "Agg")
    from flypath.plotting.compare import compare_figure

    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    made = []
    sc = bundled_scenario("medium")
    prob = Problem.from_scenario(sc)
    routes = {
        "bezier-rrt (paper, C1 variant)": make_planner("bezier-rrt", continuity="c1").solve(
            prob, budget=Budget(5000), rng=0).segments,
        "g2-bezier-rrt": make_planner("g2-bezier-rrt").solve(prob, rng=0).segments,
        "rrt": make_planner("rrt").solve(prob, rng=0).segments,
    }
    fig = compare_figure(sc, routes, kappa_max=prob.kappa_max,
                         title="medium, seed 0: the paper's C1 route, g2-bezier-rrt, rrt")
    fig.savefig(figdir / "compare-medium-g2.png", dpi=110)
    made.append("figures/compare-medium-g2.png")
    for s in SCENES:
        sc = bundled_scenario(s)
        prob = Problem.from_scenario(sc)
        routes = {
            "flyable": make_planner("flyable").solve(prob, rng=0).segments,
            "rrt-star (5000 iterations)": make_planner("rrt-star").solve(
                prob, budget=Budget(5000, stop_at_first=False), rng=0).segments,
            "bezier-rrt (paper, C1 variant)": make_planner("bezier-rrt", continuity="c1").solve(
                prob, budget=Budget(5000), rng=0).segments,
        }
        fig = compare_figure(sc, routes, kappa_max=prob.kappa_max,
                             title=f"{s}, seed 0: flyable, rrt-star, the paper's planner")
        fig.savefig(figdir / f"compare-{s}-flyable.png", dpi=110)
        made.append(f"figures/compare-{s}-flyable.png")
    return made


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--segments", type=int, default=4000,
                    help="random segments per scene for the false-reject study")
    ap.add_argument("--out", default="docs/results")
    ap.add_argument("--figures-only", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.figures_only:
        print(figures(out))
        return 0
    t0 = time.perf_counter()
    rows, bounds = run_all(args.runs)
    wall = time.perf_counter() - t0
    keys = sorted({k for r in rows for k in r})
    with open(out / "house-planners-runs.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    lines = [
        "# g2-bezier-rrt and flyable, measured",
        "",
        f"`python benchmarks/house_planners.py --runs {args.runs}`: seeds 0..{args.runs - 1}, "
        "5 000-iteration budget, kappa_max 0.5 1/m, first route (stop at first), "
        f"{platform.machine()} with {os.cpu_count()} cores, Python {sys.version.split()[0]}; "
        f"wall {wall:.0f} s. Rows: `house-planners-runs.csv`. Exact check = dense resampling "
        "(2001 points per segment) against the exact obstacles; kappa_max on the same samples; "
        "curvature jump = largest jump of signed curvature at a joint (`flypath.metrics`). "
        "Lower bound = `flypath shortest` (visibility graph, circles as inscribed 64-gons).",
        "",
        "| scene | planner | SR | failing exact check | kappa_max (max) | curvature jump (max) "
        "| length (m) | ratio to lower bound | smoothness (rad) | median ms | mean ms "
        "| fallbacks |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in SCENES:
        for p in PLANNERS:
            sel = [r for r in rows if r["scene"] == s and r["planner"] == p]
            ok = [r for r in sel if r["status"] == "solved"]
            tot = [r["total_ms"] for r in sel]
            lines.append(
                f"| {s} (bound {bounds[s]:.2f} m) | {p} | {len(ok)}/{len(sel)} "
                f"| {sum(bool(r['collided']) for r in ok)} "
                f"| {max((r['kappa_max'] for r in ok), default=float('nan')):.4f} "
                f"| {max((r['kappa_jump'] for r in ok), default=float('nan')):.1e} "
                f"| {stat([r['length_m'] for r in ok])} "
                f"| {stat([r['ratio'] for r in ok], '.4f')} "
                f"| {stat([r['smoothness_rad'] for r in ok], '.2f')} "
                f"| {np.median(tot):.1f} | {stat(tot)} | {sum(r['fallback'] for r in sel)} |"
            )
    lines += ["", "## Certified checks against brute force", "",
              "Random cubic segments over each map (seeded, legs ~N(0, 4 m)); truth = dense "
              "check (2001 samples per segment, exact obstacles) and dense curvature <= 0.5. "
              "A false accept is a segment accepted that the truth rejects.", "",
              "| scene | segments | truly free and within kappa | certified: false accepts "
              "| certified: false rejects | sampled N=30: false accepts | sampled: false rejects |",
              "|---|---|---|---|---|---|---|"]
    rng = np.random.default_rng(2026)
    for s in SCENES:
        fr = false_rejects(s, args.segments, rng)
        rate = 100 * fr["cert_false_rejects"] / max(1, fr["truly_ok"])
        lines.append(f"| {s} | {fr['segments']} | {fr['truly_ok']} | {fr['cert_false_accepts']} "
                     f"| {fr['cert_false_rejects']} ({rate:.2f} %) | {fr['sampled_false_accepts']} "
                     f"| {fr['sampled_false_rejects']} |")
    made = figures(out)
    lines += ["", "## Figures", ""] + [f"![{m}]({m})" for m in made] + [""]
    (out / "house-planners.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
