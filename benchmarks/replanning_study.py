"""Re-planning in flight on the `popup` scene (both events): 50 seeds per planner.

    python benchmarks/replanning_study.py --runs 50 --out docs/results

writes ``replanning.md``, ``replanning-runs.csv`` and ``figures/flight-popup-<planner>.png``.
Every flown route is checked on exact geometry against all obstacles, pop-ups included.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

from flypath.checking import verify_path
from flypath.metrics import path_metrics
from flypath.replanning import simulate_flight
from flypath.replanning.replanner import DEFAULT_REPLAN_ITERATIONS, DEFAULT_REPLAN_LATENCY_S
from flypath.world import World, bundled_scenario

PLANNERS = ["flyable", "g2-bezier-rrt"]
KEEP = "## Repeatable flights"
"""The section of ``replanning.md`` from this heading on is kept as it is."""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--out", default="docs/results")
    args = ap.parse_args(argv)
    out = Path(args.out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    scene = bundled_scenario("popup")
    w = scene.world()
    rows = []
    examples = {}
    for planner in PLANNERS:
        for seed in tqdm(range(args.runs), desc=planner, unit="flight"):
            res = simulate_flight(scene, planner, seed=seed)
            everything = World.from_obstacles(w.lo, w.hi, (*w.obstacles, *res.popups))
            v = verify_path(everything, res.segments)
            m = path_metrics(res.segments)
            lat = [p["latency_ms"] for p in res.plans[1:]]
            its = [p["iterations"] for p in res.plans[1:]]
            moving = [j for j in res.joins if not j.get("at_rest")]
            rows.append({
                "planner": planner, "seed": seed, "status": res.status.value,
                "detections": len(res.events), "replans": len(res.joins),
                "collides": v.collides, "min_clearance_m": v.min_clearance_m,
                "kappa_max": v.kappa_max, "kappa_jump": m.kappa_jump,
                # a turn on the spot at rest is a corner by design, counted apart
                "turns_at_rest": sum(bool(j.get("at_rest")) for j in res.joins),
                "join_position": max((j["position"] for j in moving), default=0.0),
                "join_heading": max((j["heading"] for j in moving), default=0.0),
                "join_curvature": max((j["curvature"] for j in moving), default=0.0),
                "latency_max_ms": max(lat, default=float("nan")),
                "latencies_ms": ";".join(f"{x:.3f}" for x in lat),
                "replan_iterations": ";".join(str(x) for x in its),
                "length_m": m.length_m, "flight_time_s": res.flight_time_s,
            })
            if seed == 0:
                examples[planner] = res
    with open(out / "replanning-runs.csv", "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    load = os.getloadavg()[0]
    lines = [
        "# Re-planning in flight: the `popup` scene",
        "",
        f"`python benchmarks/replanning_study.py --runs {args.runs}`: seeds 0..{args.runs - 1}, "
        f"cruise 5 m/s, sensor range 15 m, re-plan budget {DEFAULT_REPLAN_ITERATIONS} "
        f"iterations (repeatable: the same flights on every run), latency allowance "
        f"{DEFAULT_REPLAN_LATENCY_S:g} s, time step 0.1 s; latencies measured on "
        f"{platform.machine()}, {os.cpu_count()} cores (1-min load average {load:.1f} at the "
        "end of the run; the latencies grow with the load). Both events of the scene; "
        "flown routes "
        "checked on exact geometry (2001 samples per segment) against all obstacles, pop-ups "
        "included. Join jumps: position, heading and signed curvature between the kept route "
        "and the new plan, over the joins flown in motion (a turn on the spot at rest, after "
        "a stop short of the pop-up, is a corner by design and counted apart). Rows: "
        "`replanning-runs.csv`.",
        "",
        "| planner | reached goal | flown route collides | re-plans (mean) | turns at rest "
        "| max join jump: position / heading / curvature | kappa_max on the flown route "
        "| curvature jump (max, all joints) | re-plan iterations median / max "
        "| re-plan latency median / max (ms) | flown length (m) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for p in PLANNERS:
        sel = [r for r in rows if r["planner"] == p]
        lat = [float(x) for r in sel for x in r["latencies_ms"].split(";") if x]
        its = [int(x) for r in sel for x in r["replan_iterations"].split(";") if x]
        reached = sum(r["status"] == "reached_goal" for r in sel)
        lines.append(
            f"| {p} | {reached}/{len(sel)} | {sum(r['collides'] for r in sel)} "
            f"| {np.mean([r['replans'] for r in sel]):.2f} "
            f"| {sum(r['turns_at_rest'] for r in sel)} "
            f"| {max(r['join_position'] for r in sel):.1e} / "
            f"{max(r['join_heading'] for r in sel):.1e} / "
            f"{max(r['join_curvature'] for r in sel):.1e} "
            f"| {max(r['kappa_max'] for r in sel):.4f} | {max(r['kappa_jump'] for r in sel):.1e} "
            f"| {np.median(its):.0f} / {max(its)} | {np.median(lat):.1f} / {max(lat):.1f} "
            f"| {np.mean([r['length_m'] for r in sel]):.1f} ± "
            f"{np.std([r['length_m'] for r in sel]):.1f} |")
    os.environ.setdefault("MPLBACKEND", "Agg")
    from flypath.plotting.flight import flight_figure

    lines += ["", "## Figures (seed 0)", ""]
    for p, res in examples.items():
        name = f"figures/flight-popup-{p}.png"
        flight_figure(scene, res).savefig(out / name, dpi=100)
        lines.append(f"![{p}]({name})")
    lines.append("")
    md = out / "replanning.md"
    old = md.read_text() if md.exists() else ""
    keep = old[old.find(KEEP):] if KEEP in old else ""  # written by repeatable_flights.py
    md.write_text("\n".join(lines) + ("\n" + keep if keep else ""))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
