"""The benchmark's figures, drawn with :mod:`flypath.plotting` (the only matplotlib user).

Per scenario:

* ``routes_SCENE.png``: a typical route per planner on the map, where *typical* is the
  median-length route (lower median) among the runs with a route; an x marks where a route first
  collides on exact geometry.
* ``route_SCENE_PLANNER.png``: that run planned again here (so its tree shows) with
  :func:`flypath.plotting.plan_figure`: map, tree, route, curvature panel, and an enlarged view
  where the route cuts an obstacle. For a planner with colliding routes whose typical route is
  free, ``route_SCENE_PLANNER_collision.png`` shows its median-length colliding route as well;
  for a planner without any route, ``route_SCENE_PLANNER_no-route.png`` shows its first run's
  tree and rejection counts (why it failed).
* ``curvature_SCENE.png``: curvature against arc length of those routes, one panel per planner.
* ``box_SCENE.png``: box plots of length, kappa_max and total time per planner.

Over several scenarios, ``density.png`` shows one planner's typical route on each (the paper's
Fig. 14).
"""

from __future__ import annotations

import logging
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from flypath.benchmark.runner import RunRecord, RunTask, replan
from flypath.checking import verify_path

__all__ = ["typical_record", "colliding_record", "bench_figures", "slug", "DPI"]

log = logging.getLogger(__name__)
DPI = 110


def slug(text: str) -> str:
    """A file-name-safe form of a planner spec (``bezier-rrt:continuity=c1`` ->
    ``bezier-rrt_continuity-c1``)."""
    return re.sub(r"[^A-Za-z0-9._\-]+", "-", text.replace(":", "_")).strip("-")


def _median_of(records: list[RunRecord]) -> RunRecord | None:
    if not records:
        return None
    ordered = sorted(records, key=lambda r: (r.length, r.run))
    return ordered[(len(ordered) - 1) // 2]


def typical_record(records: Sequence[RunRecord]) -> RunRecord | None:
    """The median-length run among those with a route (lower median; ties by run number)."""
    return _median_of([r for r in records if r.solved])


def colliding_record(records: Sequence[RunRecord]) -> RunRecord | None:
    """The median-length run among those whose route collides on exact geometry."""
    return _median_of([r for r in records if r.solved and r.collided])


def _save(fig: object, path: Path) -> None:
    fig.savefig(path, dpi=DPI)  # type: ignore[attr-defined]


def bench_figures(
    records: Sequence[RunRecord],
    tasks: Sequence[RunTask],
    out: str | os.PathLike[str],
    *,
    density_planner: str | None = None,
) -> dict[str, list[tuple[str, str]]]:
    """Write the figures of the module docstring into ``out``; returns, per scenario, the
    ``(caption, file name)`` pairs (the key ``""`` holds the figures over all scenarios)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from flypath import plotting

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    task_of = {(t.planner, t.scenario.name, t.run): t for t in tasks}
    planners: list[str] = []
    scenes: list[str] = []
    for r in records:
        if r.planner not in planners:
            planners.append(r.planner)
        if r.scenario not in scenes:
            scenes.append(r.scenario)
    colors = plotting.route_colors(len(planners))
    made: dict[str, list[tuple[str, str]]] = {}
    typical: dict[tuple[str, str], RunRecord | None] = {}
    scenario_objs = {}
    for scene in scenes:
        files: list[tuple[str, str]] = []
        routes: list[tuple[str, Any]] = []
        hits: list[Any] = []
        scenario = problem = None
        for p in planners:
            recs = [r for r in records if r.scenario == scene and r.planner == p]
            rec = typical_record(recs)
            typical[(scene, p)] = rec
            chosen: list[tuple[str, RunRecord]] = []
            if rec is None:
                routes.append((f"{p}: no route in {len(recs)} runs", None))
                hits.append(None)
                chosen.append(("none", recs[0]))  # show why: the first run's tree
            else:
                chosen.append(("typical", rec))
                bad = colliding_record(recs)
                if bad is not None and not rec.collided:
                    chosen.append(("collision", bad))
            n_routes = sum(1 for x in recs if x.solved)
            n_bad = sum(1 for x in recs if x.solved and x.collided)
            for kind, r in chosen:
                task = task_of[(r.planner, r.scenario, r.run)]
                scenario, problem, result = replan(task)
                same = (result.segments.shape[0] == 0 if r.route is None
                        else np.array_equal(result.segments, r.route))
                if not same:
                    log.warning("re-planning %s on %s seed %s gave another route than the "
                                "benchmark run: the planner is not deterministic", r.planner,
                                r.scenario, r.seed)
                v = verify_path(problem.world, result.segments) if result.success else None
                what = {
                    "typical": f"typical: median length of {n_routes} routes",
                    "collision": f"median-length colliding route of {n_bad}",
                    "none": f"no route in {len(recs)} runs; run {r.run} shown",
                }[kind]
                title = f"{scene}: {p}\nseed {r.seed}, {what}"
                if r.solved:
                    title += (f"\n{r.length:.1f} m, κmax {r.kappa_max:.2f} 1/m"
                              + (", collides on exact geometry" if r.collided else ""))
                fig = plotting.plan_figure(scenario, result, world=problem.world,
                                           kappa_max=problem.kappa_max, title=title,
                                           verification=v)
                if result.segments.shape[0]:
                    plotting.plot_corners(result.segments, fig.axes[-1])
                suffix = {"typical": "", "collision": "_collision", "none": "_no-route"}[kind]
                fname = f"route_{slug(scene)}_{slug(p)}{suffix}.png"
                _save(fig, out / fname)
                files.append((f"{scene}: {p}, {what}", fname))
                if kind == "typical":
                    routes.append((f"{p}: {r.length:.1f} m (seed {r.seed})", result.segments))
                    hits.append(v.first_hit_point if v is not None and v.collides else None)
        if scenario is None:
            for r in records:
                if r.scenario == scene:
                    scenario, problem, _ = replan(task_of[(r.planner, r.scenario, r.run)])
                    break
        assert scenario is not None and problem is not None
        scenario_objs[scene] = (scenario, problem)
        fig = plotting.routes_figure(scenario, routes, world=problem.world, colors=colors,
                                     hits=hits, title=f"{scene}: a typical (median-length) "
                                                      "route per planner")
        _save(fig, out / f"routes_{slug(scene)}.png")
        files.insert(0, (f"{scene}: typical routes", f"routes_{slug(scene)}.png"))

        fig = plotting.curvature_figure(
            [(p, segs) for p, (_, segs) in zip(planners, routes, strict=True)],
            kappa_max=problem.kappa_max,
            colors=colors, title=f"{scene}: curvature along the typical routes")
        _save(fig, out / f"curvature_{slug(scene)}.png")
        files.insert(1, (f"{scene}: curvature along the typical routes",
                         f"curvature_{slug(scene)}.png"))

        panel_recs = [[r for r in records if r.scenario == scene and r.planner == p]
                      for p in planners]
        panels = [
            ("length (m), routes", [[r.length for r in rs if r.solved] for rs in panel_recs],
             False),
            ("κmax (1/m), routes", [[r.kappa_max for r in rs if r.solved]
                                          for rs in panel_recs], True),
            ("total planning time (ms), all runs", [[r.total_ms for r in rs]
                                                         for rs in panel_recs], True),
        ]
        fig = plotting.box_figure(planners, panels, colors=colors,
                                  title=f"{scene}: {len(panel_recs[0])} runs per planner",
                                  limits=[None, (problem.kappa_max,
                                                 f"κmax limit {problem.kappa_max:g}"), None])
        _save(fig, out / f"box_{slug(scene)}.png")
        files.insert(2, (f"{scene}: length, κmax and time", f"box_{slug(scene)}.png"))
        made[scene] = files

    if len(scenes) > 1:
        chosen_p = density_planner or _density_planner(planners, scenes, typical)
        items = []
        for scene in scenes:
            scenario, problem = scenario_objs[scene]
            rec = typical.get((scene, chosen_p)) if chosen_p else None
            segs = None
            if rec is not None:
                segs = replan(task_of[(rec.planner, rec.scenario, rec.run)])[2].segments
            caption = (f"{scene} ({len(scenario.obstacles)} obstacles)"
                       + (f"\n{rec.length:.1f} m, seed {rec.seed}" if rec is not None else ""))
            items.append((scenario, segs, caption))
        fig = plotting.density_figure(
            items, world_of=lambda sc: scenario_objs[sc.name][1].world,
            title=f"{chosen_p or 'no planner'}: a typical route on each scene (paper Fig. 14)")
        _save(fig, out / "density.png")
        made[""] = [(f"{chosen_p}: a typical route on each scene", "density.png")]
    return made


def _density_planner(planners: Sequence[str], scenes: Sequence[str],
                     typical: Mapping[tuple[str, str], RunRecord | None]) -> str | None:
    """The paper's method if it found routes on every scene, else the first ``bezier-rrt``
    spec, else the first planner, that did (else the one with routes on the most scenes)."""
    def score(p: str) -> int:
        return sum(1 for s in scenes if typical.get((s, p)) is not None)

    ranked = sorted(planners, key=lambda p: (
        -score(p), p != "bezier-rrt:continuity=c2", not p.startswith("bezier-rrt"),
        planners.index(p)))
    return ranked[0] if ranked else None
