"""The simulated flight check's figure: flown track over the route, an enlarged view of the
largest cross-track error, cross-track error and tilt over time."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from flypath.plotting.routes import plot_path
from flypath.plotting.world import plot_world
from flypath.sim.rotorpy_check import SimResult
from flypath.world.obstacles import World
from flypath.world.scenario import Scenario

__all__ = ["sim_figure"]


def sim_figure(scenario: Scenario | None, segments: ArrayLike, result: SimResult, *,
               world: World | None = None, zoom_m: float | None = None) -> Any:
    """The flown track over the route on the map; an enlarged view around the largest
    cross-track error; cross-track error and tilt over time."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    segs = np.asarray(segments, dtype=float)
    fig = Figure(figsize=(12, 8.5), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[1.6, 1], height_ratios=[2.6, 1])
    worst = result.position[result.worst_index, :2]
    half = zoom_m if zoom_m is not None else \
        min(15.0, max(1.0, 5.0 * result.cross_track_max_m))
    axes = [fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])]
    fixed_wing = result.fixed_wing
    sim, tilt, limit = (("coordinated-turn model", "bank", "bank command beyond its limit")
                        if fixed_wing else ("RotorPy", "tilt", "rotor limit"))
    for k, ax in enumerate(axes):
        if scenario is not None:
            plot_world(scenario, ax, world=world)
        plot_path(segs, ax, samples=200 if k else 60, linewidth=2.0 if k == 0 else 3.0,
                  label="route")
        ax.plot(result.position[:, 0], result.position[:, 1], color="tab:blue",
                linewidth=1.0 if k == 0 else 1.5, label=f"flown ({sim})")
        ax.plot(*worst, "x", color="tab:red", markersize=9,
                label=f"largest cross-track error {result.cross_track_max_m:.3f} m")
        ax.set_aspect("equal")
    main, zoom = axes
    main.add_patch(Rectangle((float(worst[0] - half), float(worst[1] - half)), 2 * half,
                             2 * half, fill=False, edgecolor="tab:red", linewidth=0.8))
    main.legend(loc="upper left", fontsize=8)
    p = result.params
    control = "path following" if fixed_wing else "SE3 controller"
    main.set_title(f"{sim}: {p.get('vehicle', '')}, {control}, "
                   f"{p.get('profile', '')} profile, v_max {p.get('v_max', float('nan')):g} m/s")
    zoom.set_xlim(worst[0] - half, worst[0] + half)
    zoom.set_ylim(worst[1] - half, worst[1] + half)
    zoom.set_title(f"enlarged: ±{half:.2f} m around the largest cross-track error")
    ax3 = fig.add_subplot(gs[1, :])
    ax3.plot(result.time, 100.0 * result.cross_track, color="tab:blue")
    ax3.set_xlabel("time (s)")
    ax3.set_ylabel("cross-track error (cm)", color="tab:blue")
    tw = ax3.twinx()
    tw.plot(result.time, result.tilt_deg, color="tab:gray", linewidth=0.8)
    tw.set_ylabel(f"{tilt} (deg)", color="tab:gray")
    clr = "none" if not math.isfinite(result.min_clearance_m) else \
        f"{result.min_clearance_m:.2f} m"
    ax3.set_title(f"cross-track max {result.cross_track_max_m:.3f} m, mean "
                  f"{result.cross_track_mean_m:.3f} m; min clearance {clr}; max {tilt} "
                  f"{result.tilt_max_deg:.1f} deg; {limit} {100 * result.saturation_share:.1f}"
                  f" % of the time")
    return fig
