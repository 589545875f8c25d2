"""Figures of a simulated flight: old and new routes, pop-ups, detections, the join enlarged
(the paper's Figs. 11-13), and an optional animation."""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from flypath.geometry import bezier
from flypath.plotting.curvature import curvature_profile
from flypath.plotting.routes import plot_path
from flypath.plotting.world import obstacle_patch, plot_world
from flypath.replanning.chain import RouteChain
from flypath.replanning.flight import FlightResult
from flypath.world.scenario import Scenario

__all__ = ["flight_figure", "flight_animation"]


def _draw_popups(result: FlightResult, ax: Any) -> None:
    for i, obs in enumerate(result.popups):
        ax.add_patch(obstacle_patch(obs, facecolor="tab:red", alpha=0.35, edgecolor="tab:red",
                            hatch="//", label="pop-up obstacle" if i == 0 else None))


def _draw_plans(result: FlightResult, ax: Any, samples: int = 60) -> None:
    for i, plan in enumerate(result.plans[:-1] if len(result.plans) > 1 else []):
        segs = np.asarray(plan["segments"], dtype=float)
        if segs.size:
            plot_path(segs.reshape(-1, 4, 2), ax, color="0.45", linewidth=1.0, linestyle="--",
                      samples=samples, label="abandoned plan" if i == 0 else None)


def flight_figure(scenario: Scenario, result: FlightResult, *, kappa_max: float = 0.5,
                  zoom_m: float = 6.0) -> Any:
    """Map with the pop-ups, every abandoned plan (dashed), the flown route, the detection
    points and joins; an enlarged view of the first join; curvature along the flown route."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 9), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[2.2, 1], height_ratios=[3, 1])
    ax = fig.add_subplot(gs[0, 0])
    plot_world(scenario, ax)
    _draw_popups(result, ax)
    _draw_plans(result, ax)
    flown = result.segments
    if flown.shape[0]:
        plot_path(flown, ax, color="tab:orange", label="flown route")
    det = [e for e in result.events]
    for i, e in enumerate(det):
        ax.plot(*e["position"], "v", color="tab:red", markersize=9,
                label="detection" if i == 0 else None)
    for i, j in enumerate(result.joins):
        p = RouteChain(flown).point(j["s"]) if flown.shape[0] else None
        if p is not None:
            ax.plot(*p, "o", color="black", markerfacecolor="none", markersize=10,
                    label="join" if i == 0 else None)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{scenario.name}: flight ({result.status.value}), {len(result.joins)} re-plans")
    axz = fig.add_subplot(gs[0, 1])
    if result.joins and flown.shape[0]:
        j = result.joins[0]
        p = RouteChain(flown).point(j["s"])
        plot_world(scenario, axz)
        _draw_popups(result, axz)
        _draw_plans(result, axz, samples=400)
        plot_path(flown, axz, color="tab:orange", samples=400)
        axz.plot(*p, "o", color="black", markerfacecolor="none", markersize=12)
        axz.set_xlim(p[0] - zoom_m, p[0] + zoom_m)
        axz.set_ylim(p[1] - zoom_m, p[1] + zoom_m)
        turn = (f"turned {math.degrees(j['heading']):.0f} deg on the spot, at rest"
                if j.get("at_rest") else f"heading {j['heading']:.1e} rad")
        axz.set_title(f"first join (t = {j['t']:.1f} s), jumps:\nposition {j['position']:.1e} m, "
                      f"{turn},\ncurvature {j['curvature']:.1e} 1/m", fontsize=8)
    else:
        axz.text(0.5, 0.5, "no re-plan", ha="center", va="center", transform=axz.transAxes)
        axz.set_axis_off()
    axk = fig.add_subplot(gs[1, :])
    if flown.shape[0]:
        s, k = curvature_profile(flown)
        axk.plot(s, np.where(np.isfinite(k), k, np.nan), color="tab:orange", linewidth=1.0)
        chain = RouteChain(flown)
        for j in result.joins:
            axk.axvline(j["s"], color="black", linestyle=":", linewidth=0.8)
        axk.set_xlim(0, chain.length)
    axk.axhline(kappa_max, color="tab:red", linestyle="--", linewidth=0.8)
    axk.set_xlabel("arc length along the flown route s (m) (dotted: joins)")
    axk.set_ylabel("curvature (1/m)")
    axk.set_ylim(bottom=0)
    return fig


def flight_animation(scenario: Scenario, result: FlightResult, path: str | os.PathLike[str], *,
                     speed: float = 5.0, fps: int = 8, every_s: float = 0.5) -> None:
    """An animated GIF of the flight (Pillow writer; the aircraft at cruise speed)."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    flown = result.segments
    if flown.shape[0] == 0:
        raise ValueError("no flown route to animate")
    chain = RouteChain(flown)
    fig = Figure(figsize=(6, 6), layout="constrained")
    ax = fig.add_subplot()
    plot_world(scenario, ax)
    pts = bezier.evaluate(flown, np.linspace(0, 1, 40)).reshape(-1, 2)
    ax.plot(pts[:, 0], pts[:, 1], color="tab:orange", alpha=0.25, linewidth=1)
    trail, = ax.plot([], [], color="tab:orange", linewidth=2)
    dot, = ax.plot([], [], "o", color="black")
    popups = [ax.add_patch(obstacle_patch(o, facecolor="tab:red", alpha=0.35, edgecolor="tab:red"))
              for o in result.popups]
    for p in popups:
        p.set_visible(False)
    times = np.arange(0.0, chain.length / speed + every_s, every_s)
    index = {repr(o.to_dict()): i for i, o in enumerate(result.popups)}
    known_at = [(e["t"], index.get(repr(e["obstacle"]), -1)) for e in result.events]

    def frame(k: int) -> list[Any]:
        s = min(times[k] * speed, chain.length)
        ss = np.linspace(0, s, max(2, int(s)))
        xy = np.array([chain.point(v) for v in ss])
        trail.set_data(xy[:, 0], xy[:, 1])
        p = chain.point(s)
        dot.set_data([p[0]], [p[1]])
        for t_det, i in known_at:
            if i >= 0:
                popups[i].set_visible(times[k] >= t_det)
        ax.set_title(f"t = {times[k]:.1f} s")
        return [trail, dot, *popups]

    anim = FuncAnimation(fig, frame, frames=len(times), blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
