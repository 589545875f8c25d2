"""The figure of a 3-D route (``flypath plan3d``): the plan view in the layer at its cruise
altitude, coloured by altitude; the altitude profile over the roofs beneath it; a 3-D view of
the route among the buildings near it."""

from __future__ import annotations

from typing import Any

import numpy as np

from flypath.plotting.world import plot_world

NEAR_M = 40.0
"""The 3-D view draws the buildings within this distance of the route (m)."""


def _prisms(ax: Any, scene: Any, xy: np.ndarray, top: float) -> None:
    """Buildings within :data:`NEAR_M` of the route as prisms (walls to ``top``)."""
    import shapely
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from flypath.route3d import footprint_geometry

    line = shapely.LineString(xy)
    faces, colors = [], []
    for i, o in enumerate(scene.obstacles):
        g = footprint_geometry(o)
        if g.geom_type == "Point":
            g = g.buffer(o.radius, 16)
        if g.distance(line) > NEAR_M:
            continue
        h = scene.height_of(i)
        z = top if h is None else h
        ring = np.asarray(g.exterior.coords)
        for a, b in zip(ring[:-1], ring[1:], strict=True):
            faces.append([(a[0], a[1], 0), (b[0], b[1], 0), (b[0], b[1], z), (a[0], a[1], z)])
            colors.append("0.65" if h is not None else "0.35")
        faces.append([(x, y, z) for x, y in ring[:-1]])
        colors.append("0.8" if h is not None else "0.45")
    ax.add_collection3d(Poly3DCollection(faces, facecolors=colors, edgecolors="0.5",
                                         linewidths=0.2, alpha=0.35))


def route3d_figure(plan: Any, *, title: str | None = None) -> Any:
    """Plan view, altitude profile and 3-D view of ``plan``'s route (a
    :class:`~flypath.plan3d.Plan3D` with a route)."""
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    from flypath.route3d import Roofs, roof_floor, sample_route
    from flypath.world.scenario import DEFAULT_ALTITUDE_BAND

    route, scene = plan.route, plan.scene
    if route is None or scene is None:
        raise ValueError("no route to draw")
    smp = sample_route(route, 200)
    pts, s = smp.points, smp.s
    lo, hi = scene.altitude_band or DEFAULT_ALTITUDE_BAND
    fig = Figure(figsize=(14, 8.5), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[1.15, 1], height_ratios=[1, 1.3])
    ax = fig.add_subplot(gs[:, 0])
    plot_world(scene.at_altitude(route.cruise_m), ax)
    seg = np.stack([pts[:-1, :2], pts[1:, :2]], axis=1)
    lc = LineCollection(list(seg), cmap="viridis", linewidths=2.2)
    lc.set_array(0.5 * (pts[1:, 2] + pts[:-1, 2]))
    lc.set_clim(0, hi)
    ax.add_collection(lc)
    fig.colorbar(lc, ax=ax, shrink=0.6, label="altitude (m)")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or f"{scene.name}: 3-D route, cruise {route.cruise_m:g} m over the "
                          f"dashed buildings; start {route.start_z:g} m, goal "
                          f"{route.goal_z:g} m", fontsize=10)

    axp = fig.add_subplot(gs[0, 1])
    roofs = Roofs.of_scene(scene, scene.safety_margin)
    floor = roof_floor(roofs, pts[:, :2], scene.safety_margin)
    beneath = np.where(floor > 0, floor, np.nan)
    axp.fill_between(s, 0, beneath, color="0.75", step="mid",
                     label=f"roofs within {scene.safety_margin:g} m, plus the margin")
    axp.plot(s, pts[:, 2], color="tab:blue", linewidth=2, label="route")
    axp.plot([0, 0], [route.start_z, route.profile.z[0]], color="tab:blue", linestyle=":")
    axp.plot([s[-1], s[-1]], [route.profile.z[-1], route.goal_z], color="tab:blue",
             linestyle=":", label="vertical take-off and landing")
    for z, name in ((lo, "band floor"), (hi, "ceiling")):
        axp.axhline(z, color="0.4", linestyle="--", linewidth=0.8)
        axp.text(s[-1], z, f" {name} {z:g} m", va="bottom", ha="right", fontsize=7)
    axp.set_xlabel("horizontal distance (m)")
    axp.set_ylabel("altitude (m)")
    axp.set_ylim(0, hi * 1.08)
    axp.legend(loc="lower center", fontsize=7)
    v = plan.verification
    axp.set_title(f"{plan.length_m:.0f} m in 3-D, trip {plan.trip_s:.0f} s; kappa <= "
                  f"{v.kappa_max:.3f}, climb slope <= {v.climb_slope_max:.2f}, descent <= "
                  f"{v.descent_slope_max:.2f}", fontsize=9)

    ax3 = fig.add_subplot(gs[1, 1], projection="3d")
    _prisms(ax3, scene, pts[:, :2], hi)
    ax3.plot(pts[:, 0], pts[:, 1], pts[:, 2], color="tab:blue", linewidth=2)
    for xy, za, zb in ((pts[0, :2], route.start_z, route.profile.z[0]),
                       (pts[-1, :2], route.profile.z[-1], route.goal_z)):
        ax3.plot([xy[0], xy[0]], [xy[1], xy[1]], [za, zb], color="tab:blue", linestyle=":")
    span = np.ptp(pts[:, :2], axis=0).max() / 2 + NEAR_M
    mid = (pts[:, :2].max(axis=0) + pts[:, :2].min(axis=0)) / 2
    ax3.set_xlim(mid[0] - span, mid[0] + span)
    ax3.set_ylim(mid[1] - span, mid[1] + span)
    ax3.set_zlim(0, hi)
    ax3.set_box_aspect((1, 1, 0.35))
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.set_title(f"buildings within {NEAR_M:g} m of the route", fontsize=9)
    return fig
