"""A route flown by a vehicle: the route on the map coloured by speed, the speed profile along it
with its limits, lateral acceleration and jerk with their limits, and the simulated
cross-track error over time."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from flypath.plotting.routes import plot_path
from flypath.plotting.world import plot_world
from flypath.sim.rotorpy_check import SimResult
from flypath.trajectory import Trajectory
from flypath.world.obstacles import World
from flypath.world.scenario import Scenario

__all__ = ["profile_figure", "speed_ceiling"]

AIM_CROSS_TRACK_M = 0.05
"""The cross-track error aimed at (m), drawn beside the flight check's tolerance."""


def speed_ceiling(trajectory: Trajectory) -> np.ndarray:
    r"""The speed ceiling along the profile's samples: :math:`\min(v_{max},
    \sqrt{a_{lat,max} / |\kappa|})` (m/s)."""
    lim = trajectory.limits
    k = np.abs(trajectory.curvature)
    with np.errstate(divide="ignore"):
        return np.minimum(lim.v_max, np.sqrt(lim.a_lat_max / k))


def profile_figure(scenario: Scenario | None, segments: ArrayLike, trajectory: Trajectory,
                   sim: SimResult | None = None, *, wind_sim: SimResult | None = None,
                   compare: Trajectory | None = None, world: World | None = None,
                   title: str | None = None, wind_label: str = "wind",
                   no_sim: str = "not simulated") -> Any:
    """The route on the map coloured by the profile's speed; along the route the speed (and
    ``compare``'s, e.g. the profile under velocity and acceleration limits alone) under its
    ceiling, the lateral and longitudinal acceleration and the lateral and longitudinal jerk
    within the limits of ``trajectory.limits``; the simulated cross-track error over time of
    ``sim`` (and ``wind_sim``, the same route in wind) against the tolerance. Without ``sim``
    the last panel says ``no_sim`` (why there is no flight)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(14, 10.5), layout="constrained")
    gs = fig.add_gridspec(4, 2, width_ratios=[1.0, 1.45], height_ratios=[1, 1, 1, 1.1])
    _map_panel(fig, fig.add_subplot(gs[:3, 0]), scenario, segments, trajectory, world)
    ax_v = fig.add_subplot(gs[0, 1])
    _speed_panel(ax_v, trajectory, compare)
    _accel_panel(fig.add_subplot(gs[1, 1], sharex=ax_v), trajectory)
    _jerk_panel(fig.add_subplot(gs[2, 1], sharex=ax_v), trajectory)
    _track_panel(fig.add_subplot(gs[3, :]), sim, wind_sim, wind_label, no_sim)
    if title:
        fig.suptitle(title)
    return fig


def _map_panel(fig: Any, ax: Any, scenario: Scenario | None, segments: ArrayLike,
               trajectory: Trajectory, world: World | None) -> None:
    from matplotlib.collections import LineCollection

    if scenario is not None:
        plot_world(scenario, ax, world=world)
    plot_path(segments, ax, samples=40, color="0.6", linewidth=3.0, label="route")
    pts = trajectory.position.reshape(-1, 1, 2)
    pieces = list(np.concatenate([pts[:-1], pts[1:]], axis=1))
    lines = LineCollection(pieces, cmap="viridis",
                           linewidths=2.0, zorder=4)
    lines.set_array(0.5 * (trajectory.speed[:-1] + trajectory.speed[1:]))
    lines.set_clim(trajectory.limits.v_min, trajectory.limits.v_max)
    ax.add_collection(lines)
    fig.colorbar(lines, ax=ax, shrink=0.6, label="speed of the profile (m/s)")
    ax.set_aspect("equal")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"route {trajectory.s[-1]:.1f} m, flown in {trajectory.duration_s:.1f} s")


def _speed_panel(ax: Any, trajectory: Trajectory, compare: Trajectory | None) -> None:
    lim = trajectory.limits
    ax.plot(trajectory.s, speed_ceiling(trajectory), color="tab:red", linestyle=":",
            linewidth=1.0, label="ceiling min(v_max, sqrt(a_lat_max / |kappa|))")
    if compare is not None:
        ax.plot(compare.s, compare.speed, color="tab:gray", linestyle="--", linewidth=1.0,
                label=f"velocity + acceleration limits only ({compare.duration_s:.1f} s)")
    jerk = "jerk-limited" if lim.j_max is not None else "accel-limited"
    ax.plot(trajectory.s, trajectory.speed, color="tab:blue", linewidth=1.4,
            label=f"{jerk} profile ({trajectory.duration_s:.1f} s)")
    if lim.v_min > 0:
        ax.axhline(lim.v_min, color="tab:red", linestyle="--", linewidth=0.8,
                   label=f"v_min {lim.v_min:g} m/s")
    ax.set_ylim(0.0, 1.15 * lim.v_max)
    ax.set_ylabel("speed (m/s)")
    ax.legend(loc="lower center", fontsize=7, ncol=2)
    ax.set_title(f"speed along the route (v_max {lim.v_max:g} m/s)")


def _accel_panel(ax: Any, trajectory: Trajectory) -> None:
    lim = trajectory.limits
    ax.plot(trajectory.s, trajectory.a_lat, color="tab:orange", linewidth=1.2,
            label="lateral v^2 kappa")
    ax.plot(trajectory.s, trajectory.a_long, color="tab:green", linewidth=0.9,
            label="longitudinal")
    for value, color in ((lim.a_lat_max, "tab:orange"), (lim.a_long_max, "tab:green")):
        for sign in (1.0, -1.0):
            ax.axhline(sign * value, color=color, linestyle="--", linewidth=0.8)
    top = 1.2 * max(lim.a_lat_max, lim.a_long_max)
    ax.set_ylim(-top, top)
    ax.set_ylabel("acceleration (m/s²)")
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    ax.set_title(f"acceleration: limits ±{lim.a_lat_max:.3g} lateral, ±{lim.a_long_max:g} "
                 f"longitudinal (dashed); peak |lateral| {np.abs(trajectory.a_lat).max():.2f}")


def _jerk_panel(ax: Any, trajectory: Trajectory) -> None:
    lim = trajectory.limits
    ax.plot(trajectory.s, trajectory.j_lat, color="tab:purple", linewidth=1.2, label="lateral")
    ax.plot(trajectory.s, trajectory.j_long, color="tab:brown", linewidth=0.9,
            label="longitudinal")
    peak = max(float(np.abs(trajectory.j_lat).max()), float(np.abs(trajectory.j_long).max()))
    if lim.j_max is not None:
        for sign in (1.0, -1.0):
            ax.axhline(sign * lim.j_max, color="tab:red", linestyle="--", linewidth=0.8)
        peak = min(peak, 3.0 * lim.j_max)
        limit = f"limit ±{lim.j_max:g} m/s³ (dashed)"
    else:
        limit = "no jerk limit"
    top = 1.2 * max(peak, lim.j_max or 0.0, 1e-3)
    ax.set_ylim(-top, top)
    ax.set_xlabel("arc length s (m)")
    ax.set_ylabel("jerk (m/s³)")
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    ax.set_title(f"jerk: {limit}; peak |lateral| {np.abs(trajectory.j_lat).max():.2f}, "
                 f"|longitudinal| {np.abs(trajectory.j_long).max():.2f}")


def _track_panel(ax: Any, sim: SimResult | None, wind_sim: SimResult | None,
                 wind_label: str, no_sim: str) -> None:
    if sim is None:
        ax.text(0.5, 0.5, no_sim, ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        return
    runs = [("still air", sim, "tab:blue")]
    if wind_sim is not None:
        runs.append((wind_label, wind_sim, "tab:cyan"))
    for label, res, color in runs:
        ax.plot(res.time, 100.0 * res.cross_track, color=color, linewidth=1.0,
                label=f"{label}: max {100 * res.cross_track_max_m:.1f} cm, {res.status}")
    tol = sim.cross_track_tolerance_m
    ax.axhline(100.0 * tol, color="tab:red", linestyle="--", linewidth=0.9,
               label=f"tolerance {100 * tol:g} cm")
    if AIM_CROSS_TRACK_M < tol <= 4 * AIM_CROSS_TRACK_M:  # the multirotors' aim
        ax.axhline(100.0 * AIM_CROSS_TRACK_M, color="tab:orange", linestyle=":",
                   linewidth=0.9, label=f"aim {100 * AIM_CROSS_TRACK_M:g} cm")
    worst = max(r.cross_track_max_m for _, r, _ in runs)
    ax.set_ylim(0.0, 100.0 * 1.15 * max(tol, worst))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("cross-track error (cm)")
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    model = sim.params.get("model") or "RotorPy (SE3 controller)"
    ax.set_title(f"simulated in {model} at this profile: cross-track error")
