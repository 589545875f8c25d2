"""Flyable on a real vehicle (issue 14): each preset's routes, their speed profiles against the
time-optimal one and the lower bound over all routes, and the RotorPy flight check, still air
and wind.

    python benchmarks/vehicle_flights.py --out docs/results/vehicles.md \\
        --figures docs/results/vehicles

Per case: the default planner (``flyable``, 5000 iterations, seed 0) plans the scene for the
vehicle (``Problem.from_scenario(..., kappa_max=v.kappa_max, turn_jerk=v.turn_jerk)``; the
``popup`` scene is flown with re-planning, ``simulate_flight``, and its flown route is what the
rest measures); then

- the route's length and the lower bound over all routes (``flypath shortest``:
  :func:`flypath.world.shortest.lower_bound`, the scene's safety margin, pop-ups included);
- the flight time of the jerk-limited profile (``SpeedLimits.for_vehicle``), of the
  time-optimal profile under velocity and acceleration limits alone computed with toppra
  (:func:`toppra_time`), and of flypath's forward/backward passes under the same limits;
- max |dkappa/ds| of the route, peak |j_long| and |j_lat| of the jerk-limited profile;
- the flight check in still air and in :data:`WIND`: for a multirotor ``simulate_route`` at
  the jerk-limited profile (the vehicle's RotorPy model, tilt limit and 0.10 m cross-track
  tolerance), for a fixed-wing ``simulate_fixed_wing`` (the coordinated-turn model, its bank
  limit and its clearance, 2.5 m, as the tolerance).

Needs the ``bench`` and ``sim`` extras (tqdm, toppra; RotorPy). The script prints the
tables; ``--out`` writes them as Markdown, ``--figures`` one figure per
preset (:func:`flypath.plotting.profile.profile_figure`).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flypath.errors import FlypathError
from flypath.geometry import bezier
from flypath.metrics import path_metrics
from flypath.planners import Problem, make_planner
from flypath.planners.base import Budget
from flypath.plotting.curvature import curvature_profile
from flypath.trajectory import SpeedLimits, Trajectory, speed_profile
from flypath.vehicle import Vehicle, get_vehicle
from flypath.world import World, bundled_scenario
from flypath.world.generate import generate_city
from flypath.world.scenario import Scenario
from flypath.world.shortest import lower_bound

PLANNER = "flyable"
MAX_ITER = 5000
SEED = 0
TOPPRA_DS_M = 0.05
"""toppra's grid spacing (m): the same as flypath's accel-only profile (its default ``ds``)."""
WIND: dict[str, Any] = {"speed": 5.0, "direction_deg": 135.0, "gust": 1.0, "seed": 0}
"""The wind of the wind rows: steady 5 m/s towards 135 deg (north-west: across the diagonal
(10, 10) -> (90, 90) of the 100 m scenes), plus gusts of 1 m/s standard deviation."""
WIND_LABEL = "wind 5 m/s to 135 deg + 1 m/s gusts"
RATIO_TARGET = 1.10
CROSS_TRACK_TARGET_M = 0.10
CROSS_TRACK_AIM_M = 0.05
FIXED_WING_TOLERANCE_M = get_vehicle("fixed-wing").clearance_m
"""The fixed-wing flight check's cross-track tolerance: the preset's clearance
(:func:`flypath.sim.fixed_wing.cross_track_tolerance`)."""

SCENES: dict[str, str] = {
    "low": "bundled `low`",
    "medium": "bundled `medium`",
    "high": "bundled `high`",
    "irregular": "bundled `irregular`",
    "popup": "bundled `popup`, flown with re-planning (`flypath fly popup`)",
    "city-1000": "`flypath generate city --size 1000 --seed 0`",
    "city-1000-sparse": "`flypath generate city --size 1000 --block 200 --street 50 --seed 0`",
}
CASES: list[tuple[str, str]] = [
    *[("delivery-quad", s) for s in ("low", "medium", "high", "irregular", "popup",
                                     "city-1000")],
    ("heavy-lift", "low"), ("heavy-lift", "medium"),
    ("fixed-wing", "low"), ("fixed-wing", "medium"), ("fixed-wing", "city-1000-sparse"),
]
FIGURE_SCENE = {"delivery-quad": "medium", "heavy-lift": "medium", "fixed-wing": "low"}
"""The case each preset's figure shows (the first case with a profile if that one has none)."""


def scene(key: str) -> Scenario:
    """A case's scene by its key in :data:`SCENES`."""
    if key == "city-1000":
        return generate_city(1000.0, seed=0)
    if key == "city-1000-sparse":
        return generate_city(1000.0, block=200.0, street=50.0, seed=0)
    return bundled_scenario(key)


def plan(scenario: Scenario, vehicle: Vehicle, replan: bool) -> tuple[np.ndarray, tuple, str]:
    """The route (segments), the pop-ups met and a one-line message; ``replan``: flown with
    re-planning (the flown route)."""
    if replan:
        from flypath.replanning import simulate_flight

        res = simulate_flight(scenario, PLANNER, seed=SEED, speed=vehicle.v_max,
                              kappa_max=vehicle.kappa_max, turn_jerk=vehicle.turn_jerk,
                              decel=vehicle.a_long_max, max_iter=MAX_ITER)
        return res.segments, tuple(res.popups), f"{res.status.value}: {res.message}"
    problem = Problem.from_scenario(scenario, kappa_max=vehicle.kappa_max,
                                    turn_jerk=vehicle.turn_jerk)
    out = make_planner(PLANNER).solve(problem, budget=Budget(max_iter=MAX_ITER), rng=SEED)
    return out.segments, (), out.message


def with_popups(world: World, popups: tuple, margin: float | None = None) -> World:
    """``world`` with the pop-up obstacles added (and the margin ``margin``)."""
    m = world.margin if margin is None else margin
    if not popups:
        return world if margin is None else World.from_obstacles(world.lo, world.hi,
                                                                 world.obstacles, margin=m)
    return World.from_obstacles(world.lo, world.hi, (*world.obstacles, *popups), margin=m)


def lower_bound_length(scenario: Scenario, popups: tuple = ()) -> float:
    """The shortest route ignoring curvature (m) that keeps the scene's margin from every
    obstacle, pop-ups included: a lower bound for every route's length."""
    w = with_popups(scenario.world(), popups)
    length, _ = lower_bound(w.obstacles, scenario.start, scenario.goal, w.lo, w.hi,
                            margin=w.margin)
    return float(length)


def accel_limits(vehicle: Vehicle) -> SpeedLimits:
    """The vehicle's velocity and acceleration limits without its jerk limit."""
    return SpeedLimits(v_max=vehicle.v_max, a_lat_max=vehicle.a_lat_max,
                       a_long_max=vehicle.a_long_max, v_start=vehicle.v_min,
                       v_end=vehicle.v_min, v_min=vehicle.v_min)


def toppra_time(segments: np.ndarray, vehicle: Vehicle, ds: float = TOPPRA_DS_M
                ) -> tuple[float, float]:
    r"""The time-optimal flight time (s) of the route under velocity and acceleration limits
    alone, with toppra, and the slowest speed of that profile (m/s).

    The path is its arc length: one "joint" ``q = s``, the geometric path ``q(u) = u``
    (``q' = 1``, ``q'' = 0``). Constraints: ``|q_dot| <= v_max`` (a joint velocity
    constraint) and a second-order constraint ``w = (q_ddot, kappa(q) q_dot^2)`` with
    ``|w_0| <= a_long_max`` and ``|w_1| <= a_lat_max`` (``|kappa(s)|`` interpolated from 400
    samples per segment); collocation on a grid of ``ds`` m, toppra's seidel solver; start
    and end at ``v_min`` (rest for a multirotor). The time is
    :math:`\sum 2 \Delta s / (\dot s_i + \dot s_{i+1})` over the grid (toppra's
    ``ParametrizeConstAccel`` gives the same)."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    s_d, k_d = curvature_profile(segments, samples=400)
    k_d = np.where(np.isfinite(k_d), k_d, 0.0)
    length = float(s_d[-1])

    def inv_dyn(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return np.array([qdd[0], float(np.interp(q[0], s_d, k_d)) * qd[0] ** 2])

    f_mat = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    g_vec = np.array([vehicle.a_long_max] * 2 + [vehicle.a_lat_max] * 2)
    path = toppra.SplineInterpolator([0.0, 0.5 * length, length],
                                     [[0.0], [0.5 * length], [length]])
    velocity = constraint.JointVelocityConstraint(np.array([[-vehicle.v_max, vehicle.v_max]]))
    second = constraint.SecondOrderConstraint(
        inv_dyn, lambda q: f_mat, lambda q: g_vec, dof=1,
        discretization_scheme=constraint.DiscretizationType.Collocation)
    grid = np.linspace(0.0, length, max(2, int(math.ceil(length / ds)) + 1))
    inst = algo.TOPPRA([velocity, second], path, gridpoints=grid, solver_wrapper="seidel")
    _, sd, _ = inst.compute_parameterization(vehicle.v_min, vehicle.v_min)
    if sd is None:
        return math.nan, math.nan
    sd = np.asarray(sd, dtype=float)
    return float(np.sum(2.0 * np.diff(grid) / (sd[1:] + sd[:-1]))), float(sd.min())


@dataclass
class Row:
    """One case's numbers (NaN where there is none) and its flights."""

    vehicle: str
    scene: str
    message: str = ""
    length_m: float = math.nan
    lower_bound_m: float = math.nan
    t_jerk_s: float = math.nan
    t_toppra_s: float = math.nan
    t_accel_s: float = math.nan
    v_min_toppra: float = math.nan
    sharpness_max: float = math.nan
    sharpness_at_m: float = math.nan
    """Arc length (m) where the segment of the largest |dkappa/ds| starts."""
    j_long_peak: float = math.nan
    j_lat_peak: float = math.nan
    a_lat_peak: float = math.nan
    profile_error: str = ""
    sims: dict[str, Any] = field(default_factory=dict)
    wall_s: float = 0.0

    def t_lower_s(self, v_max: float) -> float:
        return self.lower_bound_m / v_max


def profile_row(row: Row, segments: np.ndarray, vehicle: Vehicle
                ) -> tuple[Trajectory | None, Trajectory | None]:
    """Fill ``row`` with the route's and its profiles' numbers; returns the jerk-limited and
    the accel-only profiles (``None`` where flypath finds none)."""
    row.length_m = float(path_metrics(segments).length_m)
    row.sharpness_max = float(path_metrics(segments).sharpness_max)
    per_segment = bezier.max_sharpness(segments)
    k = int(np.argmax(per_segment))
    row.sharpness_at_m = float(bezier.arc_length(segments)[:k].sum())
    row.t_toppra_s, row.v_min_toppra = toppra_time(segments, vehicle)
    accel = jerk = None
    try:
        accel = speed_profile(segments, accel_limits(vehicle))
        row.t_accel_s = accel.duration_s
    except FlypathError as exc:
        row.profile_error = f"accel-only profile: {exc}"
    try:
        jerk = speed_profile(segments, SpeedLimits.for_vehicle(vehicle))
    except FlypathError as exc:
        row.profile_error = (row.profile_error + "; " if row.profile_error else "") + \
            f"jerk-limited profile: {exc}"
        return None, accel
    row.t_jerk_s = jerk.duration_s
    row.j_long_peak = float(np.abs(jerk.j_long).max())
    row.j_lat_peak = float(np.abs(jerk.j_lat).max())
    row.a_lat_peak = float(np.abs(jerk.a_lat).max())
    return jerk, accel


def fly(segments: np.ndarray, world: World, vehicle: Vehicle, wind: bool) -> Any:
    """The flight check of the route at the vehicle's jerk-limited profile: RotorPy for a
    multirotor, the coordinated-turn model for a vehicle that cannot hover."""
    from flypath.sim import Wind, simulate_route

    if not vehicle.can_hover:
        from flypath.sim.fixed_wing import simulate_fixed_wing

        return simulate_fixed_wing(segments, world, vehicle=vehicle,
                                   wind=Wind(**WIND) if wind else None)

    return simulate_route(segments, world, limits=SpeedLimits.for_vehicle(vehicle),
                          vehicle=vehicle, wind=Wind(**WIND) if wind else None)


def run_case(vehicle_name: str, key: str, simulate: bool) -> tuple[Row, dict[str, Any]]:
    """One case: its row, and what its figure needs."""
    t0 = time.perf_counter()
    vehicle = get_vehicle(vehicle_name)
    sc = scene(key)
    if vehicle.margin_for(sc.safety_margin) > sc.safety_margin:  # as `flypath plan` does
        sc = sc.with_safety_margin(vehicle.clearance_m)
    row = Row(vehicle_name, key)
    segments, popups, row.message = plan(sc, vehicle, replan=bool(sc.events))
    art: dict[str, Any] = {"scenario": sc, "segments": segments, "popups": popups}
    if segments.shape[0] == 0:
        row.wall_s = time.perf_counter() - t0
        return row, art
    row.lower_bound_m = lower_bound_length(sc, popups)
    jerk, accel = profile_row(row, segments, vehicle)
    art.update(jerk=jerk, accel=accel)
    if simulate and jerk is not None and (vehicle.rotorpy or not vehicle.can_hover):
        world = with_popups(sc.world(0.0), popups, margin=0.0)
        for label, wind in (("still", False), ("wind", True)):
            row.sims[label] = fly(segments, world, vehicle, wind)
    row.wall_s = time.perf_counter() - t0
    return row, art


# ------------------------------------------------------------------------------ reporting


def _f(v: float, fmt: str = ".1f") -> str:
    return "–" if not math.isfinite(v) else format(v, fmt)


def profile_table(rows: list[Row], vehicle: Vehicle) -> list[str]:
    out = ["| scene | route (m) | lower bound (m) | jerk-limited (s) | toppra v+a (s) | "
           "flypath v+a (s) | toppra vs flypath | ratio jerk / toppra | lower bound / v_max (s) "
           "| ratio to it | max \\|dκ/ds\\| (1/m²) | peak \\|j_long\\| (m/s³) | "
           "peak \\|j_lat\\| (m/s³) |",
           "|---|" + "---:|" * 12]
    for r in rows:
        t_low = r.t_lower_s(vehicle.v_max)
        agree = (r.t_toppra_s - r.t_accel_s) / r.t_accel_s
        out.append(
            f"| {r.scene} | {_f(r.length_m)} | {_f(r.lower_bound_m)} | {_f(r.t_jerk_s, '.2f')} "
            f"| {_f(r.t_toppra_s, '.2f')} | {_f(r.t_accel_s, '.2f')} | {_f(100 * agree, '+.2g')}"
            f" % | {_f(r.t_jerk_s / r.t_toppra_s, '.3f')} | {_f(t_low, '.2f')} | "
            f"{_f(r.t_jerk_s / t_low, '.2f')} | {_f(r.sharpness_max, '.3g')} | "
            f"{_f(r.j_long_peak, '.2f')} | {_f(r.j_lat_peak, '.2f')} |")
    return out


def no_sim_reason(row: Row, vehicle: Vehicle) -> str:
    """Why a case has no flight check."""
    if not vehicle.rotorpy and vehicle.can_hover:
        return "no RotorPy model"
    if not math.isfinite(row.length_m):
        return "no route"
    if not math.isfinite(row.t_jerk_s):
        return "no jerk-limited profile"
    return "skipped (--no-sim)"


def sim_table(rows: list[Row], vehicle: Vehicle) -> list[str]:
    out = ["| scene | air | status | cross-track max (m) | max tilt (deg) | tilt limit (deg) | "
           "time at a rotor / bank limit | largest command ratio | simulated flight (s) |",
           "|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if not r.sims:
            out.append(f"| {r.scene} | – | not simulated: {no_sim_reason(r, vehicle)} | – | – "
                       f"| – | – | – | – |")
            continue
        for label, s in r.sims.items():
            air = "still" if label == "still" else WIND_LABEL
            out.append(f"| {r.scene} | {air} | {s.status} | {s.cross_track_max_m:.4f} | "
                       f"{s.tilt_max_deg:.1f} | {s.tilt_limit_deg:g} | "
                       f"{100 * s.saturation_share:.1f} % | {s.cmd_max_ratio:.2f} | "
                       f"{s.flight_time_s:.1f} |")
    return out


def _label(r: Row, air: str = "") -> str:
    return f"{r.vehicle} {r.scene}" + (f" ({air})" if air else "")


def _check(rows: list[Row], test: Any) -> tuple[list[str], list[str]]:
    """Cases meeting and missing a target: ``test(row)`` gives ``(ok, shown)`` pairs for each
    of its items (``None``: not applicable)."""
    met: list[str] = []
    missed: list[str] = []
    for r in rows:
        for label, ok, shown in test(r):
            (met if ok else missed).append(f"{label}: {shown}")
    return met, missed


def _targets(rows: list[Row]) -> list[tuple[str, Any]]:
    def ratio(r: Row) -> list[tuple[str, bool, str]]:
        if not math.isfinite(r.length_m):
            return [(_label(r), False, "no route")]
        if not math.isfinite(r.t_jerk_s):
            return [(_label(r), False, "no jerk-limited profile")]
        q = r.t_jerk_s / r.t_toppra_s
        return [(_label(r), q <= RATIO_TARGET, f"{q:.3f}")]

    def agree(r: Row) -> list[tuple[str, bool, str]]:
        if not (math.isfinite(r.t_toppra_s) and math.isfinite(r.t_accel_s)):
            return []
        d = abs(r.t_toppra_s - r.t_accel_s) / r.t_accel_s
        return [(_label(r), d <= 0.02, f"{100 * d:.2g} %")]

    def sharp(r: Row) -> list[tuple[str, bool, str]]:
        if not math.isfinite(r.length_m):
            return []
        sigma = get_vehicle(r.vehicle).sigma_max
        return [(_label(r), r.sharpness_max <= sigma * (1 + 1e-6),
                 f"{r.sharpness_max:.3g} (σ_max {sigma:.3g})")]

    def jerk(r: Row) -> list[tuple[str, bool, str]]:
        if not math.isfinite(r.t_jerk_s):
            return []
        j = get_vehicle(r.vehicle).j_max
        peak = max(r.j_long_peak, r.j_lat_peak)
        return [(_label(r), peak <= 1.01 * j, f"{peak:.2f} (j_max {j:g})")]

    def sims(pick: Any, multirotor: bool = False) -> Any:
        def test(r: Row) -> list[tuple[str, bool, str]]:
            if multirotor and not get_vehicle(r.vehicle).can_hover:
                return []
            return [(_label(r, k), *pick(s)) for k, s in r.sims.items()]
        return test

    return [
        (f"flight time ≤ {RATIO_TARGET:.2f} × toppra's velocity + acceleration optimum", ratio),
        ("toppra and flypath's forward/backward passes agree within 2 %", agree),
        ("max \\|dκ/ds\\| ≤ the vehicle's σ_max", sharp),
        ("profile's peak \\|j_long\\|, \\|j_lat\\| ≤ j_max (finite differences, 1 % slack)",
         jerk),
        ("flight check passed (status reached_goal)",
         sims(lambda s: (s.passed, s.status))),
        ("0 % of the time at a rotor (fixed-wing: bank) limit",
         sims(lambda s: (s.saturation_share == 0.0, f"{100 * s.saturation_share:.1f} %"))),
        ("tilt within the vehicle's limit",
         sims(lambda s: (s.tilt_max_deg <= s.tilt_limit_deg,
                         f"{s.tilt_max_deg:.1f} / {s.tilt_limit_deg:g} deg"))),
        (f"cross-track max ≤ the flight's tolerance ({CROSS_TRACK_TARGET_M:.2f} m; fixed-wing "
         f"{FIXED_WING_TOLERANCE_M:.1f} m)",
         sims(lambda s: (s.cross_track_max_m <= s.cross_track_tolerance_m,
                         f"{s.cross_track_max_m:.4f} m"))),
        (f"cross-track max ≤ {CROSS_TRACK_AIM_M:.2f} m (the aim; multirotors)",
         sims(lambda s: (s.cross_track_max_m <= CROSS_TRACK_AIM_M,
                         f"{s.cross_track_max_m:.4f} m"), multirotor=True)),
    ]


def targets_table(rows: list[Row]) -> list[str]:
    out = ["| target | met | not met |", "|---|---:|---|"]
    for name, test in _targets(rows):
        met, missed = _check(rows, test)
        total = len(met) + len(missed)
        out.append(f"| {name} | {len(met)} of {total} | "
                   f"{'; '.join(missed) if missed else 'none'} |")
    return out


def agreement_line(rows: list[Row]) -> str:
    """How closely toppra and flypath's forward/backward passes agree, and where routes were
    found."""
    d = [(r.t_toppra_s - r.t_accel_s) / r.t_accel_s for r in rows
         if math.isfinite(r.t_toppra_s) and math.isfinite(r.t_accel_s)]
    big = [x for x in d if abs(x) > 1e-6]
    side = ("" if not big else
            " Where they differ by more than 1e-6, flypath's time is the longer: it caps each "
            "interval's speed by the largest curvature of the dense samples in it, toppra takes "
            "the curvature at the grid point." if all(x < 0 for x in big) else
            f" Beyond 1e-6 toppra is the faster on {sum(x < 0 for x in big)} routes and the "
            f"slower on {sum(x > 0 for x in big)}.")
    fw = [r.scene for r in rows if r.vehicle == "fixed-wing" and math.isfinite(r.length_m)]
    return (f"toppra and flypath's forward/backward passes (the same 0.05 m grid; the same "
            f"discretisation x_(i+1) - x_i = 2 u_i Δs) agree within "
            f"{100 * max(map(abs, d), default=0):.2g} % over {len(d)} routes.{side} The "
            f"fixed-wing ({1 / get_vehicle('fixed-wing').kappa_max:.1f} m turn radius) found a "
            f"route on: {', '.join(fw) if fw else 'none'}.")


def _machine() -> str:
    try:
        rev = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True,
                             text=True, check=False, cwd=Path(__file__).parent).stdout.strip()
    except OSError:
        rev = ""
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    return (f"{platform.machine()}, {os.cpu_count()} cores (shared; load average "
            f"{load:.1f} at the end), Python {sys.version.split()[0]}"
            + (f", flypath at `{rev}`" if rev else ""))


def _vehicle_line(v: Vehicle) -> str:
    floor = f"{v.v_min:g}-" if v.v_min else ""
    return (f"{v.description}: {floor}{v.v_max:g} m/s, a_lat {v.a_lat_max:.3g}, a_long "
            f"{v.a_long_max:g} m/s², jerk {v.j_max:g} m/s³, tilt {v.tilt_max_deg:g}°, "
            f"kappa_max {v.kappa_max:.3g} 1/m, v_turn {v.v_turn:.3g} m/s, "
            f"σ_max {v.sigma_max:.3g} 1/m²")


METHOD = """\
Columns. *route*: the planned route's length (for `popup` the flown route, re-planned twice
around the pop-ups). *lower bound*: `flypath shortest` (visibility graph around the obstacles
offset by the margin the route keeps: the scene's safety margin, or the vehicle's clearance
where larger (the fixed-wing's 2.5 m), pop-ups included): no route is shorter. *jerk-limited*:
the duration of `speed_profile(route, SpeedLimits.for_vehicle(v))` (linear programmes in v²
with velocity, lateral/longitudinal acceleration and jerk rows, HiGHS). *toppra v+a*: the
time-optimal profile of the same route under velocity and acceleration limits alone, computed
with toppra 0.6 (TOPP-RA): the path is its arc length, one joint q = s with q(u) = u;
|q̇| ≤ v_max as a joint-velocity constraint; a second-order constraint w = (q̈, κ(q) q̇²) with
|w₀| ≤ a_long and |w₁| ≤ a_lat (|κ| interpolated from 400 samples per segment); collocation
on a 0.05 m grid, seidel solver; from and to rest (the fixed-wing from and to v_min = 12 m/s;
toppra has no speed floor, and its profile never went below v_min, so the floor binds
nowhere). *flypath v+a*: flypath's own forward/backward passes under the same limits
(`SpeedLimits` without `j_max`, 0.05 m grid); *toppra vs flypath* their relative difference.
*ratio jerk / toppra*: target ≤ 1.10. *lower bound / v_max*: the flight time no route can
beat (it ignores even the start and stop); *ratio to it*: jerk-limited time over that.
*max |dκ/ds|*: of the route (dense samples); *peak |j_long|, |j_lat|*: of the jerk-limited
profile (finite differences on its grid).

Flight check: `simulate_route(route, scene.world(0), limits=SpeedLimits.for_vehicle(v),
vehicle=v, wind=...)`, i.e. `flypath simulate ROUTE --vehicle NAME [--wind 5,135 --gust 1]`:
RotorPy, the vehicle's model (delivery-quad: PX4 SIH quadrotor; heavy-lift: flypath's 10 kg
quadrotor of thrust-to-weight 1.8), SE3 controller with the integral term a vehicle is flown
with (`VEHICLE_POSITION_INTEGRAL`, 6 1/s³), the true obstacles (pop-ups included) for
clearance; it fails a flight that saturates a rotor, exceeds the vehicle's tilt, leaves 0.10 m
cross-track or misses the goal. *time at a rotor / bank limit*: share of simulator steps with a
rotor command at a rotor-speed limit (fixed-wing: the bank command beyond the bank limit);
*largest command ratio*: rotor speed command over the maximum (fixed-wing: bank command over
the limit). The fixed-wing flies in flypath's coordinated-turn model
(`flypath.sim.fixed_wing.simulate_fixed_wing`, `flypath simulate ROUTE --vehicle fixed-wing`:
a point mass in coordinated turns, bank lag 0.3 s and at most 60°/s, path-following guidance;
not a 6-DOF aircraft), with the preset's clearance (2.5 m, the room its routes keep) as the
cross-track tolerance, arriving at the route's start
established on it (crabbed into the wind).
The wind rows fly the same route and profile in steady 5 m/s towards 135° (north-west, across
the diagonal of the 100 m scenes) plus gusts of 1 m/s standard deviation (three sinusoids per
axis, seed 0)."""


def markdown(rows: list[Row], args: argparse.Namespace, wall_s: float,
             figures: dict[str, str]) -> str:
    lines = ["# Flyable on a real vehicle: profiles and flight checks per preset", "",
             f"`python benchmarks/vehicle_flights.py --out {args.out}"
             + (f" --figures {args.figures}" if args.figures else "") + "` on " + _machine()
             + f"; {wall_s:.0f} s in all. Planner `{PLANNER}` ({MAX_ITER} iterations, seed "
             f"{SEED}) for each vehicle (`flypath plan SCENE --vehicle NAME`).", "",
             "Scenes: " + "; ".join(f"*{k}*: {v}" for k, v in SCENES.items()) + ".", "",
             METHOD, "", "## Targets", ""]
    lines += targets_table(rows)
    lines += ["", agreement_line(rows)]
    for name in dict.fromkeys(r.vehicle for r in rows):
        v = get_vehicle(name)
        mine = [r for r in rows if r.vehicle == name]
        lines += ["", f"## {name}", "", _vehicle_line(v) + ".", ""]
        lines += profile_table(mine, v) + [""] + sim_table(mine, v)
        notes = [f"- {r.scene}: {r.profile_error}" for r in mine if r.profile_error]
        notes += [f"- {r.scene}: the route's largest \\|dκ/ds\\| {r.sharpness_max:.3g} 1/m² "
                  f"({r.sharpness_max / v.sigma_max:.0f} × σ_max) is on the segment starting at "
                  f"s = {r.sharpness_at_m:.1f} m" for r in mine
                  if r.sharpness_max > v.sigma_max * (1 + 1e-6)]
        notes += [f"- {r.scene}: no route ({r.message})" for r in mine
                  if not math.isfinite(r.length_m)]
        if notes:
            lines += ["", *notes]
        if name in figures:
            lines += ["", f"![{name}]({figures[name]})"]
    return "\n".join(lines) + "\n"


def save_figure(name: str, row: Row, art: dict[str, Any], folder: Path) -> str:
    from flypath.plotting.profile import profile_figure

    sc = art["scenario"]
    fig = profile_figure(sc, art["segments"], art["jerk"], row.sims.get("still"),
                         wind_sim=row.sims.get("wind"), compare=art["accel"],
                         world=with_popups(sc.world(), art["popups"]), wind_label=WIND_LABEL,
                         no_sim="not simulated: " + no_sim_reason(row, get_vehicle(name)),
                         title=f"{name} on {row.scene}: {PLANNER} seed {SEED}, jerk-limited "
                               f"profile" + (", flight check" if row.sims else ""))
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.png"
    fig.savefig(path, dpi=100)
    return str(path)


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="Markdown file to write")
    ap.add_argument("--figures", default=None, help="folder of the per-preset figures")
    ap.add_argument("--cases", nargs="*", default=None,
                    help="only these cases, as VEHICLE:SCENE or VEHICLE")
    ap.add_argument("--no-sim", action="store_true", help="skip the simulated flights")
    args = ap.parse_args(argv)
    cases = [c for c in CASES if args.cases is None or f"{c[0]}:{c[1]}" in args.cases
             or c[0] in args.cases]
    t0 = time.perf_counter()
    rows: list[Row] = []
    arts: list[dict[str, Any]] = []
    for vehicle, key in (bar := tqdm(cases, desc="cases", unit="case")):
        bar.set_postfix_str(f"{vehicle} {key}")
        row, art = run_case(vehicle, key, not args.no_sim)
        rows.append(row)
        arts.append(art)
    figures: dict[str, str] = {}
    if args.figures:
        for name in dict.fromkeys(r.vehicle for r in rows):
            mine = [(r, a) for r, a in zip(rows, arts, strict=True)
                    if r.vehicle == name and a.get("jerk") is not None]
            pick = [p for p in mine if p[0].scene == FIGURE_SCENE.get(name)] or mine
            if pick:
                path = save_figure(name, *pick[0], Path(args.figures))
                out_dir = Path(args.out).parent if args.out else Path(".")
                figures[name] = os.path.relpath(path, out_dir)
    text = markdown(rows, args, time.perf_counter() - t0, figures)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
