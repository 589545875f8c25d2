"""The map: bounds, obstacles as their true shapes, the safety margin around them, footprints the
paper's rule reduced, no-fly zones, the keep-in boundary, start and goal."""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from flypath.plotting.axes import new_axes
from flypath.world.obstacles import Circle, Obstacle, Rect, World
from flypath.world.scenario import Scenario

__all__ = ["plot_world", "obstacle_patch", "geometry_patch"]


def geometry_patch(geom: Any, **kw: Any) -> Any:
    """A patch for a shapely polygon (holes left open) or multipolygon."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    verts: list[Any] = []
    codes: list[Any] = []
    for part in shapely.get_parts(geom):
        for ring in (part.exterior, *part.interiors):
            xy = np.asarray(ring.coords)
            verts.extend(xy)
            codes.extend([Path.MOVETO] + [Path.LINETO] * (len(xy) - 2) + [Path.CLOSEPOLY])
    return PathPatch(Path(np.asarray(verts).reshape(-1, 2), codes), **kw)


def obstacle_patch(obs: Obstacle, **kw: Any) -> Any:
    """A patch of an obstacle's true shape."""
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Rectangle

    if isinstance(obs, Rect):
        return Rectangle(obs.min, obs.max[0] - obs.min[0], obs.max[1] - obs.min[1], **kw)
    if isinstance(obs, Circle):
        return CirclePatch(obs.center, obs.radius, **kw)
    return geometry_patch(obs.geometry(), **kw)


def _geometry(obs: Obstacle) -> Any:
    if isinstance(obs, Rect):
        return shapely.box(*obs.min, *obs.max)
    if isinstance(obs, Circle):
        return shapely.Point(*obs.center).buffer(obs.radius, quad_segs=32)
    return obs.geometry()


_STYLE = {"obstacle": {"facecolor": "0.55", "edgecolor": "0.3", "alpha": 0.8},
          "zone": {"facecolor": "tab:red", "edgecolor": "tab:red", "alpha": 0.18,
                   "hatch": "//", "label": "no-fly zone"},
          "outside": {"facecolor": "tab:blue", "edgecolor": "none", "alpha": 0.10,
                      "label": "outside the operating area"}}


def _put(ax: Any, patch: Any) -> Any:
    """``patch`` on ``ax`` as one of many (a city's buildings): clipped to the axes like any
    patch, but out of the layout's bounding boxes and without a data-limit update each (the
    map's bounds set the limits), which cost a figure of a city seconds."""
    patch.set_in_layout(False)
    return ax.add_artist(patch)


def plot_world(scenario: Scenario, ax: Any = None, *, world: World | None = None) -> list[Any]:
    """Map bounds, obstacles as their true shapes (grey; the footprints the paper's rule
    reduced, dashed), no-fly zones (red, hatched), the outside of the keep-in boundary (blue),
    start and goal; and, when ``world`` has a safety margin, the margin around every obstacle
    (red dotted: the exact offset the checks use)."""
    from matplotlib.patches import Rectangle

    ax = ax if ax is not None else new_axes()
    artists: list[Any] = []
    lo, hi = scenario.lo, scenario.hi
    artists.append(ax.add_patch(Rectangle(lo, hi[0] - lo[0], hi[1] - lo[1], fill=False,
                                          edgecolor="black", linewidth=1.0)))
    for k, obs in enumerate(scenario.below):  # a layer's: flown over (drawn first, beneath)
        artists.append(_put(ax, obstacle_patch(
            obs, facecolor="0.92", edgecolor="0.6", linestyle="--", linewidth=0.8,
            **({} if k else {"label": f"flown over at {scenario.cruise_altitude:g} m"}))))
    shown = world if world is not None else scenario.world()
    labelled: set[str] = set()
    for obs, kind in zip(shown.obstacles, shown.kinds, strict=True):
        style = dict(_STYLE.get(kind, _STYLE["obstacle"]))
        if style.get("label") in labelled:
            style.pop("label")
        labelled.add(str(style.get("label")))
        artists.append(_put(ax, obstacle_patch(obs, **style)))
    for fp in scenario.reduced_from or ():
        if fp is not None:
            artists.append(_put(ax, geometry_patch(fp.geometry(), fill=False,
                                                   edgecolor="black", linestyle="--",
                                                   linewidth=0.8)))
    if shown.margin > 0:
        grown = shapely.union_all([_geometry(o).buffer(shown.margin, quad_segs=16)
                                   for o in shown.obstacles])
        if not grown.is_empty:
            artists.append(_put(ax, geometry_patch(
                grown, fill=False, edgecolor="tab:red", linestyle=":", linewidth=0.8,
                label=f"safety margin {shown.margin:g} m")))
    if scenario.boundary is not None:
        artists.append(_put(ax, geometry_patch(scenario.boundary.geometry(), fill=False,
                                               edgecolor="tab:blue", linewidth=1.2,
                                               label="operating area")))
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

