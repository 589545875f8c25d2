"""The figure of a tour (:mod:`flypath.tour`): the sorties on the map, coloured per drone
(one line style per sortie), the depot and the stops, and each drone's timeline."""

from __future__ import annotations

from typing import Any

import numpy as np

from flypath.geometry import bezier
from flypath.plotting.axes import route_colors
from flypath.plotting.world import plot_world
from flypath.world.obstacles import World
from flypath.world.scenario import Scenario

__all__ = ["plot_tour", "plot_timeline", "tour_figure"]

STYLES = ("-", "--", "-.", ":")
"""Line style of a drone's 1st, 2nd, ... sortie (then again)."""


def plot_tour(scenario: Scenario, plan: Any, legs: Any, costs: Any, ax: Any, *,
              world: World | None = None, title: str | None = None) -> list[Any]:
    """The map, every sortie's legs (colour: drone; style: its sortie), the depot (black
    square) and the stops (dots in their drone's colour)."""
    artists = plot_world(scenario, ax, world=world)
    for a in list(artists):  # a tour has a depot and stops, not the scene's start and goal
        if getattr(a, "get_label", lambda: "")() in ("start", "goal"):
            a.remove()
            artists.remove(a)
    colors = route_colors(plan.drones)
    t = np.linspace(0.0, 1.0, 24)
    for s in sorted(plan.sorties, key=lambda s: (s.drone, s.index)):
        segs = np.concatenate([leg.segments for leg in legs[(s.drone, s.index)]])
        pts = bezier.evaluate(segs, t).reshape(-1, 2)
        label = f"d{s.drone + 1}" if s.index == 0 else None
        artists.extend(ax.plot(pts[:, 0], pts[:, 1], STYLES[s.index % len(STYLES)],
                               color=colors[s.drone], linewidth=1.4, label=label))
        p = costs.points[list(s.stops)]
        artists.extend(ax.plot(p[:, 0], p[:, 1], "o", color=colors[s.drone], markersize=4.5,
                               markeredgecolor="black", markeredgewidth=0.4))
    d = costs.points[0]
    artists.extend(ax.plot(d[0], d[1], "s", color="black", markersize=9, label="depot",
                           linestyle="none"))
    if title:
        ax.set_title(title, fontsize=10)
    return artists


def plot_timeline(plan: Any, ax: Any, *, title: str | None = None) -> list[Any]:
    """Each drone's sorties over time: flight and hover as one bar per sortie, numbered; the
    gaps are battery swaps."""
    colors = route_colors(plan.drones)
    artists: list[Any] = []
    for s in plan.sorties:
        artists.append(ax.barh(s.drone, s.end_s - s.start_s, left=s.start_s, height=0.6,
                               color=colors[s.drone], edgecolor="black", linewidth=0.5))
        artists.append(ax.text((s.start_s + s.end_s) / 2, s.drone, str(s.index + 1),
                               ha="center", va="center", fontsize=7))
    ax.set_yticks(range(plan.drones), [f"d{d + 1}" for d in range(plan.drones)])
    ax.invert_yaxis()
    ax.set_xlabel("time (s): sorties (flight and hovers), numbered; gaps: battery swaps")
    ax.set_xlim(0, max(plan.makespan_s, 1.0) * 1.02)
    if title:
        ax.set_title(title, fontsize=10)
    return artists


def tour_figure(scenario: Scenario, plan: Any, legs: Any, costs: Any, *,
                world: World | None = None, baseline: Any = None, baseline_legs: Any = None,
                title: str | None = None) -> Any:
    """The tour on the map over its timeline; with ``baseline`` (and its legs), the two side
    by side, the timelines on a shared time axis."""
    from matplotlib.figure import Figure

    two = baseline is not None and baseline_legs is not None
    fig = Figure(figsize=(13 if two else 7.5, 9.2 if two else 9.5), layout="constrained")
    gs = fig.add_gridspec(2, 2 if two else 1, height_ratios=[3.4, 1])
    unit = "s" if plan.objective == "time" else "m"

    def name(p: Any) -> str:
        what = "PyVRP" if p.method == "pyvrp" else "nearest-neighbour baseline"
        return (f"{what}: {len(p.sorties)} sorties, total {p.total():.0f} {unit}, makespan "
                f"{p.makespan_s:.0f} s")

    ax = fig.add_subplot(gs[0, 0])
    plot_tour(scenario, plan, legs, costs, ax, world=world, title=name(plan))
    tl = fig.add_subplot(gs[1, 0])
    plot_timeline(plan, tl)
    if two:
        bx = fig.add_subplot(gs[0, 1], sharex=ax, sharey=ax)
        plot_tour(scenario, baseline, baseline_legs, costs, bx, world=world,
                  title=name(baseline))
        bt = fig.add_subplot(gs[1, 1], sharex=tl)
        plot_timeline(baseline, bt)
        end = max(plan.makespan_s, baseline.makespan_s, 1.0) * 1.02
        tl.set_xlim(0, end)
    handles, labels = ax.get_legend_handles_labels()
    keep = [(h, lab) for h, lab in zip(handles, labels, strict=True)
            if lab.startswith("d") or lab == "depot"]
    from matplotlib.lines import Line2D

    shown = [plan, baseline] if two else [plan]
    most = max((s.index + 1 for p in shown for s in p.sorties), default=1)
    for k in range(min(most, len(STYLES))):
        keep.append((Line2D([], [], color="0.3", linestyle=STYLES[k], linewidth=1.4),  # type: ignore[arg-type]
                     f"sortie {k + 1}" + ("+" if k == len(STYLES) - 1 < most - 1 else "")))
    if keep:
        fig.legend([h for h, _ in keep], [lab for _, lab in keep], loc="outside right upper",
                   fontsize=8, frameon=False)
    fig.suptitle(title or f"{scenario.name}: {costs.n_stops} stops, {plan.drones} drones, "
                          f"{plan.limit.describe()}", fontsize=11)
    return fig
