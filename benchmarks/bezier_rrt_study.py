"""The paper's Algorithm 1 (``bezier-rrt``) over the reference scenes: 50 seeds, both continuity
variants (and the printed C2 formula), every returned route checked on exact geometry.

    python benchmarks/bezier_rrt_study.py --runs 50 --out docs/results

writes ``bezier-rrt.md`` (the tables), ``bezier-rrt-runs.csv`` (one row per run) and the
figures ``figures/bezier-rrt-c2-stall.png`` and ``figures/bezier-rrt-c1-route.png``.
Seeds are 0..runs-1; any row re-runs alone with
``flypath plan SCENE --planner bezier-rrt --continuity C --c2-formula F --seed S``.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from flypath.checking import verify_path
from flypath.metrics import path_metrics
from flypath.planners import Budget, PlanResult, Problem, make_planner
from flypath.world import World, bundled_scenario

SCENES = ["low", "medium", "high", "irregular", "popup"]
VARIANTS = [
    ("c1", "corrected", 5000),
    ("c2", "corrected", 5000),
    ("c2", "paper", 5000),
]
EXTRA = [  # (label, scene, continuity, formula, max_iter)
    ("medium, 20 000 tries", "medium", "c2", "corrected", 20000),
    ("medium, 20 000 tries", "medium", "c2", "paper", 20000),
    ("empty map", "empty", "c2", "corrected", 5000),
    ("empty map", "empty", "c2", "paper", 5000),
]


@dataclass
class Run:
    scene: str
    continuity: str
    formula: str
    max_iter: int
    seed: int
    result: PlanResult
    collides: bool | None
    min_clearance: float | None
    length: float | None
    kappa_max: float | None
    c2_jump: float | None
    kappa_jump: float | None
    tree_c2_jump: float
    tree_c2_rel: float


def tree_c2_jump(result: PlanResult) -> tuple[float, float]:
    """Largest second-derivative jump over all parent-child joints of the tree (absolute, and
    relative to |B''| at the joint)."""
    tree = result.tree
    assert tree is not None
    idx = np.nonzero(tree.parents > 0)[0]
    if idx.size == 0:
        return 0.0, 0.0
    a = tree.edges[tree.parents[idx]]
    b = tree.edges[idx]
    dda = 6 * (a[:, 3] - 2 * a[:, 2] + a[:, 1])
    ddb = 6 * (b[:, 2] - 2 * b[:, 1] + b[:, 0])
    jump = np.hypot(*(dda - ddb).T)
    rel = jump / np.maximum(1.0, np.hypot(*dda.T))
    return float(jump.max()), float(rel.max())


def problem_for(name: str) -> Problem:
    if name == "empty":
        return Problem(World.from_obstacles([0, 0], [100, 100]), [10, 10], [90, 90])
    return Problem.from_scenario(bundled_scenario(name))


def one(scene_name: str, continuity: str, formula: str, max_iter: int, seed: int) -> Run:
    problem = problem_for(scene_name)
    planner = make_planner("bezier-rrt", continuity=continuity, c2_formula=formula)
    res = planner.solve(problem, budget=Budget(max_iter), rng=seed)
    tj, tr = tree_c2_jump(res)
    if res.success:
        v = verify_path(problem.world, res.segments)
        m = path_metrics(res.segments)
        return Run(scene_name, continuity, formula, max_iter, seed, res, v.collides,
                   v.min_clearance_m, m.length_m, m.kappa_max, m.c2_jump, m.kappa_jump, tj, tr)
    return Run(scene_name, continuity, formula, max_iter, seed, res, None, None, None, None,
               None, None, tj, tr)


def ms(values: list[float]) -> str:
    if not values:
        return "–"
    a = np.asarray(values)
    return f"{a.mean():.1f} ± {a.std():.1f}"


def fmt(values: list[float], digits: int = 2) -> str:
    if not values:
        return "–"
    a = np.asarray(values)
    return f"{a.mean():.{digits}f} ± {a.std():.{digits}f}"


def kappa_cell(values: list[float]) -> str:
    """Median and max: a single cusp between samples makes the mean meaningless."""
    if not values:
        return "–"
    a = np.asarray(values)
    return f"{np.median(a):.2f} (max {a.max():.3g})"


def summarize(runs: list[Run], label: str) -> str:
    solved = [r for r in runs if r.result.success]
    n = len(runs)
    rej = {"out_of_map": 0, "collision": 0, "curvature": 0, "duplicate": 0}
    for r in runs:
        for k in rej:
            rej[k] += r.result.rejections.get(k, 0)
    cand = sum(rej.values()) + sum(r.result.stats["expansions"] for r in runs)
    shares = " / ".join(f"{100 * rej[k] / cand:.0f}" for k in ("collision", "curvature",
                                                                "out_of_map"))
    totals = [r.result.timing.total_ms for r in runs]
    fails = sum(1 for r in solved if r.collides)
    over = sum(1 for r in solved if r.kappa_max is not None and r.kappa_max > 0.5 + 1e-9)
    c2j = [r.c2_jump for r in solved if r.c2_jump is not None]
    tree_rel = max(r.tree_c2_rel for r in runs)
    nodes = np.mean([r.result.nodes for r in runs])
    return (
        f"| {label} | {len(solved)}/{n} ({100 * len(solved) / n:.0f} %) "
        f"| {fmt([r.length for r in solved if r.length], 1)} "
        f"| {kappa_cell([r.kappa_max for r in solved if r.kappa_max is not None])} "
        f"| {over} "
        f"| {(f'{max(c2j):.2g}' if c2j else '–')} | {tree_rel:.1e} "
        f"| {np.median(totals):.1f} | {ms(totals)} "
        f"| {ms([r.result.timing.tree_ms for r in runs])} "
        f"| {ms([r.result.timing.bezier_ms for r in runs])} "
        f"| {shares} | {nodes:.0f} | {fails}/{len(solved)} |"
    )


HEADER = (
    "| variant | SR | length (m) | kappa_max dense, median (max) (1/m) | routes with kappa > 0.5 | "
    "route C2 jump (max) | tree C2 jump (max, rel.) | median ms | total ms | tree ms | "
    "Bézier+curv ms | rejected: collision / curvature / out of map (% of candidates) | "
    "tree nodes | routes failing exact check |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
)


def figures(out: Path) -> list[str]:
    os.environ.setdefault("MPLBACKEND", "Agg")
    from flypath.plotting import plan_figure

    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    made = []
    sc = bundled_scenario("medium")
    prob = Problem.from_scenario(sc)
    res = make_planner("bezier-rrt", continuity="c2").solve(prob, budget=Budget(5000), rng=0)
    fig = plan_figure(sc, res, kappa_max=0.5,
                      title="bezier-rrt, C2 (Algorithm 1 as printed, corrected Q2): tree stalls")
    fig.savefig(figdir / "bezier-rrt-c2-stall.png", dpi=110)
    made.append("figures/bezier-rrt-c2-stall.png")
    for seed, name in ((0, "bezier-rrt-c1-route.png"), (1, "bezier-rrt-c1-corner-cut.png")):
        res = make_planner("bezier-rrt", continuity="c1").solve(prob, budget=Budget(5000),
                                                                rng=seed)
        v = verify_path(prob.world, res.segments)
        fig = plan_figure(sc, res, kappa_max=0.5, verification=v,
                          title=f"bezier-rrt, C1, seed {seed}: "
                                f"{'collides on exact geometry' if v.collides else 'free'}")
        fig.savefig(figdir / name, dpi=110)
        made.append(f"figures/{name}")
    return made


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--out", default="docs/results")
    ap.add_argument("--no-extra", action="store_true",
                    help="skip the 20 000-try and empty-map rows")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    jobs = [(s, c, f, m, seed) for s in SCENES for (c, f, m) in VARIANTS
            for seed in range(args.runs)]
    if not args.no_extra:
        jobs += [(s, c, f, m, seed) for (_, s, c, f, m) in EXTRA for seed in range(args.runs)]
    t0 = time.perf_counter()
    runs = [one(*j) for j in tqdm(jobs, desc="bezier-rrt study", unit="run")]
    wall = time.perf_counter() - t0

    with open(out / "bezier-rrt-runs.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scene", "continuity", "c2_formula", "max_iter", "seed", "status", "collides",
                    "min_clearance_m", "length_m", "kappa_max", "c2_jump", "kappa_jump",
                    "tree_c2_jump", "total_ms", "tree_ms", "bezier_ms", "iterations", "nodes",
                    "rej_collision", "rej_curvature", "rej_out_of_map"])
        for r in runs:
            t = r.result.timing
            w.writerow([r.scene, r.continuity, r.formula, r.max_iter, r.seed,
                        r.result.status.value, r.collides, r.min_clearance, r.length, r.kappa_max,
                        r.c2_jump, r.kappa_jump, r.tree_c2_jump, f"{t.total_ms:.4f}",
                        f"{t.tree_ms:.4f}", f"{t.bezier_ms:.4f}", r.result.iterations,
                        r.result.nodes, r.result.rejections["collision"],
                        r.result.rejections["curvature"], r.result.rejections["out_of_map"]])

    lines = [
        "# bezier-rrt: the paper's Algorithm 1 as printed, measured",
        "",
        f"`python benchmarks/bezier_rrt_study.py --runs {args.runs}` — seeds 0..{args.runs - 1}, "
        "N = 30, kappa_max = 0.5 1/m, d_max = 20 m, goal bias 0, "
        f"{platform.processor() or platform.machine()}, Python {sys.version.split()[0]}, "
        f"{os.cpu_count()} cores; wall time {wall:.0f} s. Per-run rows: `bezier-rrt-runs.csv`.",
        "",
        "Columns: SR = routes found within the budget; length, kappa_max (dense: 2001 samples per "
        "segment), C2 jump over the solved routes; *tree C2 jump* = largest "
        "|B1''(1) - B2''(0)| / max(1, |B1''(1)|) over every parent-child joint in every tree; "
        "times over all runs (ms, mean ± std); rejection shares over all candidate edges; "
        "*failing exact check* = solved routes that hit an obstacle on exact geometry "
        "(dense resampling, `flypath.checking.verify_path`).",
        "",
    ]
    for s in SCENES:
        lines += [f"## {s}", "", HEADER]
        for c, f, m in VARIANTS:
            sel = [r for r in runs if r.scene == s and r.continuity == c and r.formula == f
                   and r.max_iter == m]
            lines.append(summarize(sel, f"{c}{' (printed Q2)' if f == 'paper' else ''}, {m}"))
        lines.append("")
    if not args.no_extra:
        lines += ["## C2 with a larger budget, and with no obstacles at all", "", HEADER]
        for label, s, c, f, m in EXTRA:
            sel = [r for r in runs if r.scene == s and r.continuity == c and r.formula == f
                   and r.max_iter == m]
            lines.append(summarize(sel, f"{label}: {c}{' (printed Q2)' if f == 'paper' else ''}"))
        lines.append("")
    made = figures(out)
    lines += ["## Figures", ""] + [f"![{m}]({m})" for m in made] + [""]
    (out / "bezier-rrt.md").write_text("\n".join(lines))
    print(f"wrote {out / 'bezier-rrt.md'}, {out / 'bezier-rrt-runs.csv'} and {len(made)} figures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
