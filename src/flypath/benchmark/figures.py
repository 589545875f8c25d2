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

from flypath._files import atomic_savefig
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
    atomic_savefig(fig, path, dpi=DPI)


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
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figs = _Figures(records, tasks, out)
    made = {scene: figs.scene(scene) for scene in figs.scenes}
    if len(figs.scenes) > 1:
        made[""] = figs.density(density_planner)
    return made


class _Figures:
    """The benchmark's figures, scene by scene (see :func:`bench_figures`)."""

    def __init__(self, records: Sequence[RunRecord], tasks: Sequence[RunTask], out: Path) -> None:
        from flypath import plotting

        self.plotting = plotting
        self.records, self.out = records, out
        self.task_of = {(t.planner, t.scenario.name, t.run): t for t in tasks}
        self.planners = list(dict.fromkeys(r.planner for r in records))
        self.scenes = list(dict.fromkeys(r.scenario for r in records))
        self.colors = plotting.route_colors(len(self.planners))
        self.typical: dict[tuple[str, str], RunRecord | None] = {}
        self.problems: dict[str, tuple[Any, Any]] = {}

    def runs(self, scene: str, planner: str) -> list[RunRecord]:
        return [r for r in self.records if r.scenario == scene and r.planner == planner]

    def scene(self, scene: str) -> list[tuple[str, str]]:
        """Per planner the typical route (and a colliding one, or why there is none), then the
        routes, curvature and box figures of the scene."""
        files: list[tuple[str, str]] = []
        routes: list[tuple[str, Any]] = []
        hits: list[Any] = []
        for p in self.planners:
            recs = self.runs(scene, p)
            rec = typical_record(recs)
            self.typical[(scene, p)] = rec
            if rec is None:
                routes.append((f"{p}: no route in {len(recs)} runs", None))
                hits.append(None)
                chosen = [("none", recs[0])]  # show why: the first run's tree
            else:
                bad = colliding_record(recs)
                chosen = [("typical", rec)] + (
                    [("collision", bad)] if bad is not None and not rec.collided else [])
            for kind, r in chosen:
                caption, fname, segs, hit = self.route_figure(kind, r, recs)
                files.append((caption, fname))
                if kind == "typical":
                    routes.append((f"{p}: {r.length:.1f} m (seed {r.seed})", segs))
                    hits.append(hit)
        return self.summary_figures(scene, routes, hits) + files

    def route_figure(self, kind: str, r: RunRecord, recs: list[RunRecord]
                     ) -> tuple[str, str, Any, Any]:
        """One run planned again and drawn: (caption, file, route, first collision)."""
        scenario, problem, result = replan(self.task_of[(r.planner, r.scenario, r.run)])
        self.problems.setdefault(r.scenario, (scenario, problem))
        same = (result.segments.shape[0] == 0 if r.route is None
                else np.array_equal(result.segments, r.route))
        if not same:
            log.warning("re-planning %s on %s seed %s gave another route than the benchmark "
                        "run: the planner is not deterministic", r.planner, r.scenario, r.seed)
        v = verify_path(problem.world, result.segments) if result.success else None
        n_routes = sum(1 for x in recs if x.solved)
        n_bad = sum(1 for x in recs if x.solved and x.collided)
        what = {"typical": f"typical: median length of {n_routes} routes",
                "collision": f"median-length colliding route of {n_bad}",
                "none": f"no route in {len(recs)} runs; run {r.run} shown"}[kind]
        title = f"{r.scenario}: {r.planner}\nseed {r.seed}, {what}"
        if r.solved:
            title += (f"\n{r.length:.1f} m, κmax {r.kappa_max:.2f} 1/m"
                      + (", collides on exact geometry" if r.collided else ""))
        fig = self.plotting.plan_figure(scenario, result, world=problem.world,
                                        kappa_max=problem.kappa_max, title=title,
                                        verification=v)
        if result.segments.shape[0]:
            self.plotting.plot_corners(result.segments, fig.axes[-1])
        suffix = {"typical": "", "collision": "_collision", "none": "_no-route"}[kind]
        fname = f"route_{slug(r.scenario)}_{slug(r.planner)}{suffix}.png"
        _save(fig, self.out / fname)
        hit = v.first_hit_point if v is not None and v.collides else None
        return f"{r.scenario}: {r.planner}, {what}", fname, result.segments, hit

    def summary_figures(self, scene: str, routes: list[tuple[str, Any]], hits: list[Any]
                        ) -> list[tuple[str, str]]:
        """The typical routes on one map, their curvature, and box plots of length, κmax and
        time."""
        plotting = self.plotting
        scenario, problem = self.problems[scene]
        fig = plotting.routes_figure(scenario, routes, world=problem.world, colors=self.colors,
                                     hits=hits, title=f"{scene}: a typical (median-length) "
                                                      "route per planner")
        _save(fig, self.out / f"routes_{slug(scene)}.png")
        fig = plotting.curvature_figure(
            [(p, segs) for p, (_, segs) in zip(self.planners, routes, strict=True)],
            kappa_max=problem.kappa_max, colors=self.colors,
            title=f"{scene}: curvature along the typical routes")
        _save(fig, self.out / f"curvature_{slug(scene)}.png")
        recs = [self.runs(scene, p) for p in self.planners]
        panels = [
            ("length (m), routes", [[r.length for r in rs if r.solved] for rs in recs], False),
            ("κmax (1/m), routes", [[r.kappa_max for r in rs if r.solved] for rs in recs], True),
            ("total planning time (ms), all runs", [[r.total_ms for r in rs] for rs in recs],
             True),
        ]
        fig = plotting.box_figure(self.planners, panels, colors=self.colors,
                                  title=f"{scene}: {len(recs[0])} runs per planner",
                                  limits=[None, (problem.kappa_max,
                                                 f"κmax limit {problem.kappa_max:g}"), None])
        _save(fig, self.out / f"box_{slug(scene)}.png")
        return [(f"{scene}: typical routes", f"routes_{slug(scene)}.png"),
                (f"{scene}: curvature along the typical routes", f"curvature_{slug(scene)}.png"),
                (f"{scene}: length, κmax and time", f"box_{slug(scene)}.png")]

    def density(self, planner: str | None) -> list[tuple[str, str]]:
        """A typical route of one planner on each scene (the paper's Fig. 14)."""
        chosen_p = planner or _density_planner(self.planners, self.scenes, self.typical)
        items = []
        for scene in self.scenes:
            scenario, _ = self.problems[scene]
            rec = self.typical.get((scene, chosen_p)) if chosen_p else None
            segs = None
            if rec is not None:
                segs = replan(self.task_of[(rec.planner, rec.scenario, rec.run)])[2].segments
            caption = (f"{scene} ({len(scenario.obstacles)} obstacles)"
                       + (f"\n{rec.length:.1f} m, seed {rec.seed}" if rec is not None else ""))
            items.append((scenario, segs, caption))
        fig = self.plotting.density_figure(
            items, world_of=lambda sc: self.problems[sc.name][1].world,
            title=f"{chosen_p or 'no planner'}: a typical route on each scene (paper Fig. 14)")
        _save(fig, self.out / "density.png")
        return [(f"{chosen_p}: a typical route on each scene", "density.png")]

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
