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


# --------------------------------------------------------------------------- benchmark figures
# (flypath.benchmark calls these; they take plain data: labels, routes, numbers)

__all__ += [
    "route_colors",
    "plot_routes",
    "routes_figure",
    "curvature_figure",
    "box_figure",
    "sweep_figure",
    "check_error_figure",
    "density_figure",
]


def route_colors(n: int) -> list[Any]:
    """``n`` distinguishable colours (tab10, then tab20), the same order in every figure."""
    from matplotlib import colormaps

    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return [cmap(i % cmap.N) for i in range(n)]


def plot_routes(scenario: Scenario, routes: Any, ax: Any = None, *,
                world: World | None = None, colors: list[Any] | None = None,
                hits: Any = None, linewidth: float = 1.8) -> list[Any]:
    """Several routes on one map: ``routes`` is a sequence of ``(label, segments)``; ``hits``
    (same order, ``None`` or ``(x, y)``) marks where a route first collides on exact geometry."""
    ax = ax if ax is not None else new_axes()
    artists = plot_world(scenario, ax, world=world)
    colors = colors or route_colors(len(routes))
    for i, (label, segs) in enumerate(routes):
        if segs is None or np.asarray(segs).shape[0] == 0:
            continue
        artists.extend(plot_path(segs, ax, color=colors[i], label=label, linewidth=linewidth))
        hit = hits[i] if hits is not None else None
        if hit is not None:
            artists.extend(ax.plot(hit[0], hit[1], "x", color=colors[i], markersize=11,
                                   markeredgewidth=2.5))
    return artists


def routes_figure(scenario: Scenario, routes: Any, *, world: World | None = None,
                  colors: list[Any] | None = None, hits: Any = None,
                  title: str | None = None) -> Any:
    """One map with a typical route per planner (see :func:`plot_routes`), legend outside."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 7), layout="constrained")
    ax = fig.add_subplot()
    plot_routes(scenario, routes, ax, world=world, colors=colors, hits=hits)
    handles, labels = ax.get_legend_handles_labels()
    for i, (label, segs) in enumerate(routes):  # planners without a route: legend entry only
        if segs is None or np.asarray(segs).shape[0] == 0:
            from matplotlib.lines import Line2D

            handles.append(Line2D([], [], color=(colors or route_colors(len(routes)))[i],
                                  linestyle=":"))
            labels.append(label)
    if hits is not None and any(h is not None for h in hits):
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], marker="x", color="0.2", linestyle="none",
                              markersize=9, markeredgewidth=2))
        labels.append("first collision (exact check)")
    fig.legend(handles, labels, loc="outside right upper", fontsize=8, frameon=False)
    ax.set_title(title or f"{scenario.name}: a typical route per planner")
    return fig


def _corner_marks(segs: np.ndarray, s_ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arc length and corner-curvature estimate (flypath.metrics) of joints with a heading
    jump: the 2-segment chain's ``kappa_jump`` there."""
    from flypath.metrics import HEADING_TOL_RAD, path_metrics

    xs, ks = [], []
    for i in range(segs.shape[0] - 1):
        m = path_metrics(segs[i:i + 2], samples=8)
        if m.heading_jump_rad > HEADING_TOL_RAD:
            xs.append(s_ends[i])
            ks.append(m.kappa_jump)
    return np.asarray(xs), np.asarray(ks)


def curvature_figure(items: Any, *, kappa_max: float | None = None,
                     colors: list[Any] | None = None, cap: float = 6.0,
                     title: str | None = None) -> Any:
    """Curvature against arc length, one panel per route: ``items`` is ``(label, segments)``.

    Joints where the heading jumps (polyline corners) are drawn as stems at the metrics' corner
    estimate. The y axis is shared and cut at ``cap`` (1/m) or below; larger values (cusps)
    are drawn at the top edge with their value written beside them.
    """
    from matplotlib.figure import Figure

    n = max(1, len(items))
    colors = colors or route_colors(n)
    fig = Figure(figsize=(9, 1.35 * n + 1.0), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    profiles: list[Any] = []
    top = kappa_max or 0.0
    for _, segs in items:
        if segs is None or np.asarray(segs).shape[0] == 0:
            profiles.append(None)
            continue
        segs = np.asarray(segs, dtype=float)
        s, k = curvature_profile(segs)
        k = np.where(np.isfinite(k), k, np.inf)
        samples = s.shape[0] // segs.shape[0]
        s_ends = s.reshape(segs.shape[0], samples)[:, -1]
        cs, ck = _corner_marks(segs, s_ends)
        profiles.append((s, k, cs, ck))
        finite = k[np.isfinite(k)]
        top = max(top, float(finite.max()) if finite.size else 0.0,
                  float(ck[np.isfinite(ck)].max()) if np.isfinite(ck).any() else 0.0)
    ylim = min(top, cap) * 1.12 or 1.0
    for ax, (label, _), prof, color in zip(axes, items, profiles, colors, strict=False):
        if kappa_max is not None:
            ax.axhline(kappa_max, color="tab:red", linestyle="--", linewidth=0.9)
        if prof is None:
            ax.text(0.5, 0.5, "no route", transform=ax.transAxes, ha="center", va="center",
                    color="0.4")
        else:
            s, k, cs, ck = prof
            ax.plot(s, np.minimum(k, ylim), color=color, linewidth=1.1)
            if cs.size:
                ax.vlines(cs, 0, np.minimum(ck, ylim), color=color, linewidth=1.6, alpha=0.8)
                ax.plot(cs, np.minimum(ck, ylim), "o", color=color, markersize=3)
            over = np.concatenate([k[k > ylim], ck[ck > ylim]]) if cs.size else k[k > ylim]
            if over.size:
                peak = float(over.max())
                ax.text(0.995, 0.96, f"off scale: up to {peak:.3g} 1/m" if np.isfinite(peak)
                        else "off scale: cusp (infinite curvature)",
                        transform=ax.transAxes, ha="right", va="top", fontsize=7, color="0.25")
        ax.set_ylim(0, ylim)
        ax.set_ylabel("κ (1/m)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.text(0.005, 0.96, label, transform=ax.transAxes, ha="left", va="top", fontsize=8,
                fontweight="bold", color=color,
                bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "none", "pad": 1.5})
    axes[-1].set_xlabel("arc length s (m)")
    note = "stems: corner estimate at heading jumps (flypath.metrics)"
    if kappa_max is not None:
        note += f"; dashed: κmax = {kappa_max:g} 1/m"
    fig.suptitle((title + "\n" if title else "") + note, fontsize=9)
    return fig


def box_figure(labels: list[str], panels: Any, *, colors: list[Any] | None = None,
               title: str | None = None, limits: Any = None) -> Any:
    """Horizontal box plots side by side, one row per label: ``panels`` is a sequence of
    ``(axis label, [values per label], log)``. Non-finite values are left out and counted.
    ``limits`` (one per panel, ``None`` or ``(x, label)``) draws a dashed reference line."""
    from matplotlib.figure import Figure

    n = len(labels)
    colors = colors or route_colors(n)
    fig = Figure(figsize=(4.0 * len(panels) + 2.2, 0.45 * n + 1.6), layout="constrained")
    axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]
    pos = np.arange(n)[::-1]
    for ax, (name, values, log) in zip(axes, panels, strict=True):
        data, dropped = [], []
        for v in values:
            a = np.asarray(v, dtype=float)
            keep = a[np.isfinite(a) & ((a > 0) if log else True)]
            data.append(keep)
            dropped.append(int(a.size - keep.size))
        present = [i for i, d in enumerate(data) if d.size]
        if present:
            bp = ax.boxplot([data[i] for i in present], positions=pos[present],
                            orientation="horizontal", widths=0.6, patch_artist=True,
                            showfliers=True, flierprops={"markersize": 3})
            for patch, i in zip(bp["boxes"], present, strict=True):
                patch.set_facecolor(colors[i])
                patch.set_alpha(0.55)
            for med in bp["medians"]:
                med.set_color("black")
        for i, d in enumerate(data):
            if not d.size:
                ax.text(0.02, pos[i], "no route", transform=ax.get_yaxis_transform(),
                        va="center", fontsize=7, color="0.4")
            elif dropped[i]:
                ax.text(0.98, pos[i] + 0.3, f"+{dropped[i]} inf", ha="right",
                        transform=ax.get_yaxis_transform(), fontsize=6, color="0.3")
        finite = np.concatenate(data) if data else np.zeros(0)
        if log and finite.size and finite.min() > 0 and finite.max() / finite.min() > 20:
            from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

            ax.set_xscale("log")
            ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.xaxis.set_minor_formatter(NullFormatter())
            name += " (log)"
        ax.set_xlabel(name)
        ax.grid(axis="x", alpha=0.3)
    for ax, lim in zip(axes, limits or [None] * len(panels), strict=True):
        if lim is not None:
            ax.axvline(lim[0], color="tab:red", linestyle="--", linewidth=0.9, label=lim[1])
            ax.legend(loc="lower right", fontsize=7)
    axes[0].set_yticks(pos, labels, fontsize=8)
    axes[0].set_ylim(-0.7, n - 0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def sweep_figure(key: str, series: Any, *, title: str | None = None,
                 styles: list[dict[str, Any]] | None = None) -> Any:
    """Sweep results against the swept value: ``series`` is a sequence of
    ``(label, x, {panel: (means, stds)})`` with panels ``SR (%)``, ``length (m)``,
    ``κmax (1/m)``, ``total (ms)``; error bars are ± std (cut at 0). ``styles`` (one per
    series) are line keyword arguments (colour, line style, marker). κmax is drawn on a log
    axis (a cusp between samples reads thousands of 1/m)."""
    from matplotlib.figure import Figure

    panels = ["SR (%)", "length (m)", "κmax (1/m)", "total (ms)"]
    fig = Figure(figsize=(10, 7), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    colors = route_colors(len(series))
    styles = styles or [{"color": c, "marker": "o"} for c in colors]
    for (label, x, data), style in zip(series, styles, strict=True):
        xs = np.asarray(x, dtype=float)
        for ax, name in zip(axes, panels, strict=True):
            if name not in data:
                continue
            m, s = (np.asarray(v, dtype=float) for v in data[name])
            ok = np.isfinite(m)
            s = np.where(np.isfinite(s), s, 0.0)
            low = np.minimum(s, m * (0.999 if name.startswith("κ") else 1.0))
            kw = {"marker": "o", "markersize": 4, "capsize": 3, "linewidth": 1.2, **style}
            ax.errorbar(xs[ok], m[ok], yerr=np.vstack([low[ok], s[ok]]), label=label, **kw)
    for ax, name in zip(axes, panels, strict=True):
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[2].set_yscale("log")
    axes[0].set_ylim(-3, 103)
    for ax in axes[2:]:
        ax.set_xlabel(key)
    handles, labels = axes[0].get_legend_handles_labels()
    for ax in axes[1:]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncols=min(3, max(1, len(labels))),
               fontsize=8, frameon=False)
    fig.suptitle(title or f"sweep of {key}", fontsize=10)
    return fig


def check_error_figure(scenes: Any, *, title: str | None = None) -> Any:
    """Collision-check error of the N-sample test, one panel per scene: ``scenes`` is a
    sequence of ``(scene, N values, {curve label: error % per N})``."""
    from matplotlib.figure import Figure

    n = max(1, len(scenes))
    fig = Figure(figsize=(3.6 * n + 1.0, 3.8), layout="constrained")
    axes = fig.subplots(1, n, sharey=True, squeeze=False)[0]
    styles = {"vs N=200": "-", "vs exact": "--"}
    for ax, (scene, ns, curves) in zip(axes, scenes, strict=True):
        colors = {"false accepts": "tab:red", "false rejects": "tab:blue"}
        for label, ys in curves.items():
            kind = "false accepts" if label.startswith("false accepts") else "false rejects"
            style = next((v for k, v in styles.items() if k in label), "-")
            ax.plot(ns, ys, style, marker="o", markersize=4, color=colors[kind], label=label)
        ax.axhline(1.0, color="0.5", linewidth=0.8, linestyle=":")
        ax.set_title(scene, fontsize=9)
        ax.set_xlabel("N (samples per segment)")
        ax.set_xticks(list(ns))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("% of random segments")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=4, fontsize=8, frameon=False)
    fig.suptitle(title or "N-sample collision test against dense checks (dotted: 1 %)",
                 fontsize=10)
    return fig


def density_figure(items: Any, *, world_of: Any = None, title: str | None = None) -> Any:
    """One panel per scene with a route (the paper's Fig. 14): ``items`` is a sequence of
    ``(scenario, segments or None, caption)``."""
    from matplotlib.figure import Figure

    n = max(1, len(items))
    fig = Figure(figsize=(4.6 * n, 5.2), layout="constrained")
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, (scenario, segs, caption) in zip(axes, items, strict=True):
        plot_world(scenario, ax, world=world_of(scenario) if world_of else None)
        if segs is not None and np.asarray(segs).shape[0]:
            plot_path(segs, ax, color="tab:orange")
        else:
            ax.text(0.5, 0.5, "no route", transform=ax.transAxes, ha="center", color="0.3")
        ax.set_title(caption, fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


__all__ += ["plot_corners"]


def plot_corners(segments: ArrayLike, ax: Any, *, color: Any = "tab:orange") -> list[Any]:
    """Polyline corners on a curvature-against-arc-length axis (as :func:`plot_curvature`
    draws): a stem at each joint where the heading jumps, at the corner estimate of
    :mod:`flypath.metrics`; widens the y axis to show them."""
    segs = np.asarray(segments, dtype=float)
    if segs.shape[0] < 2:
        return []
    s, _ = curvature_profile(segs)
    s_ends = s.reshape(segs.shape[0], -1)[:, -1]
    cs, ck = _corner_marks(segs, s_ends)
    if cs.size == 0:
        return []
    artists = [ax.vlines(cs, 0, ck, color=color, linewidth=1.6, alpha=0.8)]
    artists.extend(ax.plot(cs, ck, "o", color=color, markersize=3,
                           label="corner (metrics estimate)"))
    top = float(np.nanmax(ck[np.isfinite(ck)])) if np.isfinite(ck).any() else 1.0
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, max(hi, 1.1 * top))
    ax.legend(loc="best", fontsize=8)
    return artists
