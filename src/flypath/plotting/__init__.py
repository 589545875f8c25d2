"""Figures: the only place matplotlib is imported.

Plotting is passive: every ``plot_*`` takes ``ax=None`` (a new figure's axes then), draws and
returns the artists it made; nothing is shown. Figures are built with
:class:`matplotlib.figure.Figure` directly (no pyplot state), so they work headless.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from flypath.checking import Verification
from flypath.geometry import bezier
from flypath.planners.base import PlanResult, Tree
from flypath.world.obstacles import Circle, Rect, World
from flypath.world.scenario import Scenario

__all__ = [
    "new_axes",
    "plot_world",
    "plot_tree",
    "plot_path",
    "curvature_profile",
    "plot_curvature",
    "plan_figure",
    "plot_rejections",
]


def new_axes(figsize: tuple[float, float] = (6, 6)) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig.add_subplot()


def plot_world(scenario: Scenario, ax: Any = None, *, world: World | None = None) -> list[Any]:
    """Map bounds, obstacles (grey), original polygon footprints (dashed), start and goal.

    ``world``, when given (e.g. inflated by a safety margin), is outlined as well.
    """
    from matplotlib.patches import Polygon as PolygonPatch
    from matplotlib.patches import Rectangle

    ax = ax if ax is not None else new_axes()
    artists: list[Any] = []
    lo, hi = scenario.lo, scenario.hi
    artists.append(ax.add_patch(Rectangle(lo, hi[0] - lo[0], hi[1] - lo[1], fill=False,
                                          edgecolor="black", linewidth=1.0)))
    footprints = scenario.footprints or (None,) * len(scenario.obstacles)
    for obs, fp in zip(scenario.obstacles, footprints, strict=True):
        artists.append(ax.add_patch(_patch(obs, facecolor="0.55", edgecolor="0.3", alpha=0.8)))
        if fp:
            artists.append(ax.add_patch(PolygonPatch(np.array(fp), closed=True, fill=False,
                                                     edgecolor="black", linestyle="--",
                                                     linewidth=0.8)))
    if world is not None and world.obstacles != scenario.obstacles:
        for obs in world.obstacles:
            artists.append(ax.add_patch(_patch(obs, fill=False, edgecolor="tab:red",
                                               linestyle=":", linewidth=0.8)))
    artists.extend(ax.plot(*scenario.start, marker="o", color="tab:green", markersize=8,
                           linestyle="none", label="start"))
    artists.extend(ax.plot(*scenario.goal, marker="*", color="tab:red", markersize=12,
                           linestyle="none", label="goal"))
    ax.set_xlim(lo[0] - 2, hi[0] + 2)
    ax.set_ylim(lo[1] - 2, hi[1] + 2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return artists


def _patch(obs: Rect | Circle, **kw: Any) -> Any:
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Rectangle

    if isinstance(obs, Rect):
        return Rectangle(obs.min, obs.max[0] - obs.min[0], obs.max[1] - obs.min[1], **kw)
    return CirclePatch(obs.center, obs.radius, **kw)


def plot_tree(tree: Tree, ax: Any = None, *, samples: int = 12, **kw: Any) -> list[Any]:
    """The tree's edges as light curves."""
    from matplotlib.collections import LineCollection

    ax = ax if ax is not None else new_axes()
    edges = tree.edges[tree.parents >= 0]
    if edges.shape[0] == 0:
        return []
    pts = bezier.evaluate(edges, np.linspace(0.0, 1.0, samples))
    style: dict[str, Any] = {"colors": "tab:blue", "linewidths": 0.4, "alpha": 0.35,
                             "label": "tree"}
    style.update(kw)
    return [ax.add_collection(LineCollection(list(pts), **style))]


def plot_path(segments: ArrayLike, ax: Any = None, *, samples: int = 60,
              show_control: bool = False, **kw: Any) -> list[Any]:
    """A route of cubic segments; joints as dots; optionally the control polygons."""
    ax = ax if ax is not None else new_axes()
    segs = np.asarray(segments, dtype=float)
    if segs.shape[0] == 0:
        return []
    pts = bezier.evaluate(segs, np.linspace(0.0, 1.0, samples)).reshape(-1, 2)
    style = {"color": "tab:orange", "linewidth": 2.0, "label": "route"}
    style.update(kw)
    artists = list(ax.plot(pts[:, 0], pts[:, 1], **style))
    joints = np.vstack([segs[:, 0], segs[-1:, 3]])
    artists.extend(ax.plot(joints[:, 0], joints[:, 1], ".", color=style["color"], markersize=4))
    if show_control:
        for s in segs:
            artists.extend(ax.plot(s[:, 0], s[:, 1], ":", color="0.4", linewidth=0.6))
    return artists


def curvature_profile(segments: ArrayLike, samples: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Arc length ``s`` (m) and unsigned curvature (1/m) along a route, ``(m * samples,)`` each.

    Arc length is integrated with the trapezoid rule on the same samples.
    """
    segs = np.asarray(segments, dtype=float)
    t = np.linspace(0.0, 1.0, samples)
    d1 = bezier.derivative(segs, t, 1)
    speed = np.hypot(d1[..., 0], d1[..., 1])
    ds = np.concatenate([np.zeros((segs.shape[0], 1)),
                         np.cumsum(0.5 * (speed[:, 1:] + speed[:, :-1]) * np.diff(t), axis=1)],
                        axis=1)
    offsets = np.concatenate([[0.0], np.cumsum(ds[:, -1])[:-1]])
    s = (ds + offsets[:, None]).ravel()
    k = bezier.curvature(segs, t).ravel()
    return s, k


def plot_curvature(segments: ArrayLike, ax: Any = None, *, kappa_max: float | None = None,
                   **kw: Any) -> list[Any]:
    """Curvature against arc length, with the ``kappa_max`` line."""
    ax = ax if ax is not None else new_axes((7, 2.5))
    segs = np.asarray(segments, dtype=float)
    artists: list[Any] = []
    if segs.shape[0]:
        s, k = curvature_profile(segs)
        style = {"color": "tab:orange", "linewidth": 1.2, "label": "curvature"}
        style.update(kw)
        artists.extend(ax.plot(s, np.where(np.isfinite(k), k, np.nan), **style))
    if kappa_max is not None:
        artists.append(ax.axhline(kappa_max, color="tab:red", linestyle="--", linewidth=1.0,
                                  label=f"kappa_max = {kappa_max:g} 1/m"))
    ax.set_xlabel("arc length s (m)")
    ax.set_ylabel("curvature (1/m)")
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper right", fontsize=8)
    return artists


def plan_figure(scenario: Scenario, result: PlanResult, *, world: World | None = None,
                kappa_max: float | None = None, title: str | None = None,
                verification: Verification | None = None) -> Any:
    """Map, obstacles, the tree (light), the route, start and goal, over a curvature panel.

    With a failed ``verification`` the first collision found on exact geometry is marked, with
    an enlarged view of it.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 9.5), layout="constrained")
    gs = fig.add_gridspec(2, 1, height_ratios=[3.2, 1])
    ax = fig.add_subplot(gs[0])
    plot_world(scenario, ax, world=world)
    if result.tree is not None:
        plot_tree(result.tree, ax)
    plot_path(result.segments, ax)
    if verification is not None and verification.first_hit_point is not None:
        hx, hy = verification.first_hit_point
        ax.plot(hx, hy, "x", color="red", markersize=12, markeredgewidth=2.5,
                label=f"collision (depth {-verification.min_clearance_m:.2f} m)")
        inset = ax.inset_axes((0.68, 0.02, 0.3, 0.3))
        plot_world(scenario, inset, world=world)
        plot_path(result.segments, inset, samples=400)
        inset.plot(hx, hy, "x", color="red", markersize=10, markeredgewidth=2)
        half = 1.5
        inset.set_xlim(hx - half, hx + half)
        inset.set_ylim(hy - half, hy + half)
        inset.set_xlabel("")
        inset.set_ylabel("")
        inset.tick_params(labelsize=6)
        ax.indicate_inset_zoom(inset, edgecolor="red")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or f"{scenario.name}: {result.planner} ({result.status.value})")
    if not result.success and result.tree is not None:
        ax.text(0.5, 0.01, f"{result.iterations} iterations, tree of {len(result.tree)} nodes",
                transform=ax.transAxes, ha="center", va="bottom", fontsize=9)
    axk = fig.add_subplot(gs[1])
    if result.segments.shape[0]:
        plot_curvature(result.segments, axk, kappa_max=kappa_max)
    else:
        plot_rejections(result, axk)
    return fig


def plot_rejections(result: PlanResult, ax: Any = None) -> list[Any]:
    """Bar chart of rejected candidates by reason (what stopped a search)."""
    ax = ax if ax is not None else new_axes((7, 2.5))
    items = [(k.replace("_", " "), v) for k, v in result.rejections.items()]
    if "expansions" in result.stats:
        items.append(("accepted", int(result.stats["expansions"])))
    names = [k for k, _ in items]
    values = [v for _, v in items]
    bars = ax.barh(names, values, color="tab:gray")
    ax.bar_label(bars, fmt="%d", fontsize=8, padding=2)
    ax.set_xlabel(f"candidate edges ({result.iterations} iterations, no route)")
    ax.invert_yaxis()
    return [bars]
