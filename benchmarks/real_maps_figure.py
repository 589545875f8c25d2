"""The real street maps' longest problems as ``flypath plan`` routes them: one figure.

    python benchmarks/real_maps_figure.py --out docs/results/real-maps/routes.png

Each of the two Moving AI maps of ``benchmarks/data/realmaps`` (Boston, London; imported at
2 m cells as ``benchmarks/real_maps.py`` imports them) with ``flyable``'s first route (seed 0)
for each of its ``--problems`` longest official problems, planned as ``flypath plan`` plans
them (the default vehicle), each exactly verified; a problem with no route is marked by a
cross at its start and goal. The table of the same problems is ``real_maps.py``'s.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import real_maps as rm  # benchmarks/ on the path (run as a script)
from matplotlib.figure import Figure
from tqdm import tqdm

from flypath._files import atomic_savefig
from flypath.checking import verify_path
from flypath.geometry import bezier
from flypath.planners import Budget, make_planner
from flypath.plotting.axes import route_colors
from flypath.plotting.routes import plot_path
from flypath.plotting.world import plot_world


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=10, help="longest problems per map")
    ap.add_argument("--out", default="docs/results/real-maps/routes.png")
    args = ap.parse_args()
    fig = Figure(figsize=(13.0, 6.8), layout="constrained")
    for i, name in enumerate(rm.MAPS):
        ax = fig.add_subplot(1, len(rm.MAPS), i + 1)
        problems = rm.map_scenes(name, args.problems)
        colors = route_colors(len(problems))
        found = 0
        for k, (_, sc) in enumerate(tqdm(problems, desc=name, unit="problem")):
            if k == 0:
                plot_world(sc, ax)
            problem = rm.planned_problem(sc)
            res = make_planner("flyable").solve(
                problem, budget=Budget(max_iter=5000, stop_at_first=True), rng=0)
            if res.success and verify_path(problem.world, res.segments).ok:
                found += 1
                length = float(bezier.arc_length(res.segments).sum())
                plot_path(res.segments, ax, color=colors[k], linewidth=1.4,
                          label=f"{k}: {length:.0f} m")
            else:
                for p in (sc.start, sc.goal):
                    ax.plot(*p, "x", color="tab:red", markersize=9, markeredgewidth=2)
        ax.set_title(f"{name}: {found} of {len(problems)} longest problems, flyable "
                     "(default vehicle)", fontsize=9)
        ax.legend(loc="lower left", fontsize=6, ncol=2, title="problem: route length",
                  title_fontsize=6)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_savefig(fig, out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
