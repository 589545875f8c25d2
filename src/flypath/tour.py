r"""Tours: a depot, drop points and a fleet of drones of limited range (issue 19, item 1).

A drone leaves the depot, flies to a few stops, hovers at each to drop its parcel and flies
back to swap its battery: one **sortie**. :func:`plan_tours` chooses the sorties (which stops,
in which order) that visit every stop once and minimise the total flight time (or length),
each sortie within the range or the battery, on the costs of real flyable routes: the
``(N + 1) x (N + 1)`` :class:`flypath.city.Matrix` of the depot and the stops, every cell a
certified ``flyable`` route and its flight time from rest to rest (a stop is a hover, so the
heading may change there: each leg is planned on its own). The sorties are then handed to the
drones, each the next to the drone that is free first (:func:`schedule`).

Solver
    `PyVRP <https://pyvrp.org>`_ (hybrid genetic search, the state of the art on capacitated
    and distance-constrained VRP benchmarks). A sortie is one of PyVRP's routes: the "distance"
    of an edge is the objective (milliseconds of flight, or millimetres), its "duration" is what
    it takes from the sortie's budget (millimetres of range, or millijoules of battery: a stop's
    hover is its service duration), and the vehicle type's ``shift_duration`` is the budget.
    The search starts from the baseline's sorties. Why sorties, not drones, as PyVRP's vehicles:
    PyVRP's multi-trip routes (``reload_depots``) reset a load, while a battery limits the
    energy of each trip, which PyVRP bounds only per route (``shift_duration``). The total flight
    time does not depend on which drone flies a sortie, so this is the problem itself; the drones
    only decide when each sortie ends (:func:`schedule`, the makespan).

Baseline (:func:`nearest_neighbour`)
    From the depot, fly to the nearest unvisited stop (by the objective's cost); when that leg,
    the stop's hover and the way home from it would exceed what is left of the budget, go home
    and start a new sortie from the depot. Drones take the sorties as the solver's do.

Energy (:class:`PowerModel`, estimated, not measured)
    Hover power from momentum theory, :math:`P_h = (m g)^{3/2} / \sqrt{2 \rho A}`, over a
    figure of merit and a drive-train efficiency; forward flight from Glauert's momentum theory
    for an edgewise disc (induced velocity :math:`v_i^2 = (\sqrt{V^4 + 4 v_h^4} - V^2) / 2`,
    thrust :math:`\sqrt{W^2 + D^2}`, drag :math:`c_D V^2`). A sortie's energy is its flight time
    at the larger of hover and cruise power (every leg starts and ends at rest and slows in
    turns: no credit is taken for the lower induced power at speed) plus its hovers at the
    stops at hover power. Climb and descent at the depot and the stops are not modelled (the
    routes are 2-D): the reserve (default 20 %) is to cover them and the weather.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath.errors import FlypathError, OptionError
from flypath.vehicle import G, Vehicle

__all__ = [
    "PowerModel", "POWER_MODELS", "power_model", "SortieLimit", "range_limit", "battery_limit",
    "Costs", "Sortie", "TourPlan", "TourError", "nearest_neighbour", "solve_pyvrp", "schedule",
    "plan_tours", "Leg", "plan_legs", "sortie_use", "OBJECTIVES", "RHO_AIR", "check_points",
    "check_costs", "drone_record", "sortie_mission", "summary_rows", "summary_markdown",
    "write_summary", "tour_stops", "sortie_name", "drone_name",
]

RHO_AIR = 1.225
"""Air density (kg/m³), ISA sea level."""
OBJECTIVES = ("time", "length")


class TourError(FlypathError, ValueError):
    """No tour can cover every stop (a stop without a route, a round trip beyond the range);
    ``bad_input``: a stop or the depot that cannot be one (in a building, off the map)."""

    def __init__(self, message: str, *, bad_input: bool = False) -> None:
        super().__init__(message)
        self.bad_input = bad_input


def check_points(world: Any, ids: Sequence[str], points: ArrayLike) -> None:
    """Every point (the depot first) outside the buildings and their safety margin and on the
    map, else a :class:`TourError` (``bad_input``) naming the first that is not; checked before
    any route is planned."""
    from flypath.checking import points_collide

    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    bad = np.asarray(points_collide(world, pts), dtype=bool).reshape(-1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        what = "the depot" if k == 0 else f"stop {ids[k]!r}"
        raise TourError(f"{what} at {_xy(pts[k])} is inside a building or its safety margin, "
                        f"or off the map", bad_input=True)
    _, first = np.unique(pts, axis=0, return_index=True)
    if first.shape[0] != pts.shape[0]:
        k = int(np.setdiff1d(np.arange(pts.shape[0]), first)[0])
        raise TourError(f"stop {ids[k]!r} at {_xy(pts[k])} is given twice (or is the depot)",
                        bad_input=True)


# -- energy -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PowerModel:
    """Electrical power of a multirotor in hover and cruise, by momentum theory (see the
    module docstring). All fields SI; ``source`` says where each figure comes from."""

    mass_kg: float
    n_rotors: int
    rotor_radius_m: float
    drag_coeff: float
    """Body drag ``D = drag_coeff V^2`` (N s²/m²)."""
    figure_of_merit: float = 0.65
    """Ideal over actual rotor power in hover (0.5-0.7 for small propellers; assumed)."""
    efficiency: float = 0.85
    """Motor, ESC and battery: electrical to shaft power (assumed)."""
    source: str = ""

    @property
    def disc_area_m2(self) -> float:
        return self.n_rotors * math.pi * self.rotor_radius_m**2

    def induced_hover_mps(self, thrust_n: float | None = None) -> float:
        """Hover induced velocity ``sqrt(T / (2 rho A))`` (m/s)."""
        t = self.mass_kg * G if thrust_n is None else thrust_n
        return math.sqrt(t / (2.0 * RHO_AIR * self.disc_area_m2))

    @property
    def hover_w(self) -> float:
        """Electrical power in hover (W)."""
        w = self.mass_kg * G
        return w * self.induced_hover_mps() / self.figure_of_merit / self.efficiency

    def cruise_w(self, speed_mps: float) -> float:
        """Electrical power in level flight at ``speed_mps`` (W): induced (Glauert, the disc
        edgewise) over the figure of merit, plus the body drag's ``D V``."""
        v = float(speed_mps)
        w = self.mass_kg * G
        drag = self.drag_coeff * v * v
        thrust = math.hypot(w, drag)
        vh = self.induced_hover_mps(thrust)
        vi = math.sqrt(0.5 * (math.sqrt(v**4 + 4.0 * vh**4) - v * v))
        return (thrust * vi / self.figure_of_merit + drag * v) / self.efficiency

    def flight_w(self, v_max: float) -> float:
        """The power a sortie's flight time is charged at: the larger of hover and cruise at
        ``v_max`` (W)."""
        return max(self.hover_w, self.cruise_w(v_max))


POWER_MODELS: dict[str, PowerModel] = {
    "delivery-quad": PowerModel(
        mass_kg=1.0, n_rotors=4, rotor_radius_m=0.12, drag_coeff=0.01,
        source="mass 1 kg and body drag c_D = 0.01 N s^2/m^2: RotorPy's px4_sihsim_quadx (PX4 "
               "SIH_MASS); rotor radius 0.12 m (9.5 in propellers) estimated: the largest "
               "common size that fits the 0.34 m between adjacent motors of its 0.17 m arm "
               "offsets; figure of merit 0.65 and drive-train efficiency 0.85 assumed"),
    "heavy-lift": PowerModel(
        mass_kg=10.0, n_rotors=6, rotor_radius_m=0.2667, drag_coeff=0.1,
        source="mass 10 kg (the preset's); disc area of the DJI M600's six 21 in (0.533 m) "
               "propellers; body drag c_D = 0.1 N s^2/m^2 estimated (RotorPy's 0.01 for the "
               "1 kg quadrotor scaled by about the frontal area); figure of merit 0.65 and "
               "efficiency 0.85 assumed"),
}
"""Power models of the multirotor presets (estimated: see each ``source``)."""


def power_model(vehicle: Vehicle | None) -> PowerModel:
    """The power model of a preset (by its name); a :class:`TourError`-free
    :class:`~flypath.errors.OptionError` for a vehicle without one."""
    if vehicle is None:
        raise OptionError("battery", "point", "the point model has no mass or rotors: give "
                                              "--range-m, or a vehicle preset")
    if not vehicle.can_hover:
        raise OptionError("vehicle", vehicle.name, "a stop is a hover-and-drop: the vehicle "
                                                   "must hover")
    if vehicle.name not in POWER_MODELS:
        raise OptionError("battery", vehicle.name, f"no power model for this vehicle (have: "
                                                   f"{', '.join(POWER_MODELS)}): give --range-m")
    return POWER_MODELS[vehicle.name]


@dataclass(frozen=True)
class SortieLimit:
    """What one sortie may use: ``kind`` ``"range"`` (``budget`` metres of route, hovers
    free) or ``"energy"`` (``budget`` joules: flight time at ``flight_w``, each stop's hover at
    ``hover_w``)."""

    kind: str
    budget: float
    flight_w: float = 0.0
    hover_w: float = 0.0
    battery_wh: float = 0.0
    reserve: float = 0.0
    source: str = ""

    def __post_init__(self) -> None:
        if self.kind not in ("range", "energy"):
            raise OptionError("limit", self.kind, "must be 'range' or 'energy'")
        if not (math.isfinite(self.budget) and self.budget > 0):
            raise OptionError("limit", self.budget, "must be a finite number > 0")

    @property
    def unit(self) -> str:
        return "m" if self.kind == "range" else "J"

    def leg_use(self, length_m: NDArray[np.float64], time_s: NDArray[np.float64]
                ) -> NDArray[np.float64]:
        """What each leg takes from the budget."""
        return length_m.copy() if self.kind == "range" else time_s * self.flight_w

    def stop_use(self, service_s: float) -> float:
        """What a stop's hover takes from the budget."""
        return 0.0 if self.kind == "range" else service_s * self.hover_w

    def describe(self) -> str:
        if self.kind == "range":
            return f"range {self.budget:.0f} m per sortie"
        return (f"battery {self.battery_wh:g} Wh, {100 * self.reserve:.0f} % reserve: "
                f"{self.budget / 3600:.1f} Wh per sortie at {self.flight_w:.0f} W flying, "
                f"{self.hover_w:.0f} W hovering")


def range_limit(range_m: float) -> SortieLimit:
    """The simple form: at most ``range_m`` metres of route per sortie."""
    if not (math.isfinite(range_m) and range_m > 0):
        raise OptionError("range-m", range_m, "must be a finite number > 0 (m)")
    return SortieLimit("range", float(range_m))


def battery_limit(vehicle: Vehicle | None, battery_wh: float, reserve: float = 0.2
                  ) -> SortieLimit:
    """A battery of ``battery_wh`` watt-hours, ``reserve`` of it kept: the energy per sortie,
    with the vehicle's power model (:data:`POWER_MODELS`)."""
    if not (math.isfinite(battery_wh) and battery_wh > 0):
        raise OptionError("battery", battery_wh, "must be a finite number > 0 (Wh)")
    if not (math.isfinite(reserve) and 0 <= reserve < 1):
        raise OptionError("reserve", reserve, "must lie in [0, 1)")
    pm = power_model(vehicle)
    assert vehicle is not None
    return SortieLimit("energy", battery_wh * 3600.0 * (1.0 - reserve),
                       flight_w=pm.flight_w(vehicle.v_max), hover_w=pm.hover_w,
                       battery_wh=float(battery_wh), reserve=float(reserve), source=pm.source)


# -- costs --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Costs:
    """The depot (index 0) and the stops (1..N): their ids, points, and the route matrix's
    lengths and flight times (``inf`` where there is no route; 0 on the diagonal)."""

    ids: tuple[str, ...]
    points: NDArray[np.float64]
    length_m: NDArray[np.float64]
    time_s: NDArray[np.float64]
    status: NDArray[np.str_]

    @classmethod
    def from_matrix(cls, m: Any) -> Costs:
        """From a :class:`flypath.city.Matrix` whose point 0 is the depot."""
        ln = np.where(np.isnan(m.length_m), np.inf, m.length_m).astype(float)
        tm = np.where(np.isnan(m.time_s), np.inf, m.time_s).astype(float)
        return cls(tuple(m.ids), np.asarray(m.points, dtype=float), ln, tm,
                   np.asarray(m.status).astype(str))

    @property
    def n_stops(self) -> int:
        return int(self.points.shape[0]) - 1

    def objective(self, name: str) -> NDArray[np.float64]:
        if name not in OBJECTIVES:
            raise OptionError("objective", name, f"must be one of {', '.join(OBJECTIVES)}")
        return self.time_s if name == "time" else self.length_m


def check_costs(costs: Costs, limit: SortieLimit, service_s: float) -> NDArray[np.float64]:
    """Every stop reachable from the depot and back within one sortie, else a
    :class:`TourError` naming the first stop that is not. Returns each leg's use of the
    budget ``(N + 1, N + 1)`` (``inf`` without a route)."""
    n = costs.n_stops
    if n < 1:
        raise TourError("no stops to visit")
    use = limit.leg_use(costs.length_m, costs.time_s)
    for k in range(1, n + 1):
        sid = costs.ids[k]
        st_out, st_back = str(costs.status[0, k]), str(costs.status[k, 0])
        if st_out in ("invalid_goal",) or st_back in ("invalid_start",):
            raise TourError(f"stop {sid!r} at {_xy(costs.points[k])} is inside a building or "
                            f"its safety margin, or off the map", bad_input=True)
        if st_out == "same_point":
            raise TourError(f"stop {sid!r} is at the depot", bad_input=True)
        if not (math.isfinite(use[0, k]) and math.isfinite(use[k, 0])):
            raise TourError(f"stop {sid!r} at {_xy(costs.points[k])}: no flyable route from "
                            f"the depot and back ({st_out}, {st_back})")
        need = use[0, k] + use[k, 0] + limit.stop_use(service_s)
        if need > limit.budget:
            raise TourError(f"stop {sid!r} at {_xy(costs.points[k])}: its round trip from the "
                            f"depot needs {_amount(need, limit)}, above the "
                            f"{_amount(limit.budget, limit)} of one sortie")
    return use


def _xy(p: ArrayLike) -> str:
    a = np.asarray(p, dtype=float)
    return f"({a[0]:.1f}, {a[1]:.1f})"


def _amount(x: float, limit: SortieLimit) -> str:
    return f"{x:.0f} m" if limit.kind == "range" else f"{x / 3600:.2f} Wh"


# -- plans --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Sortie:
    """One sortie: ``stops`` are indices into the costs' points (1..N), in flying order."""

    drone: int
    index: int
    """The sortie's number among its drone's (0, 1, ...)."""
    stops: tuple[int, ...]
    length_m: float
    flight_s: float
    service_s: float
    use: float
    """What it takes from the budget (m or J)."""
    start_s: float = 0.0
    end_s: float = 0.0

    @property
    def nodes(self) -> tuple[int, ...]:
        """Depot, stops, depot (indices into the costs' points)."""
        return (0, *self.stops, 0)


@dataclass(frozen=True, eq=False)
class TourPlan:
    """Sorties covering every stop once, each within the limit, and their drones."""

    method: str
    """``pyvrp`` or ``nearest-neighbour``."""
    sorties: tuple[Sortie, ...]
    drones: int
    objective: str
    limit: SortieLimit
    service_s: float
    swap_s: float
    solve_s: float
    """Wall time of the solver (s)."""
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def total_flight_s(self) -> float:
        return float(sum(s.flight_s for s in self.sorties))

    @property
    def total_length_m(self) -> float:
        return float(sum(s.length_m for s in self.sorties))

    @property
    def makespan_s(self) -> float:
        """When the last drone is back at the depot (s)."""
        return max((s.end_s for s in self.sorties), default=0.0)

    def total(self) -> float:
        """The objective: total flight time (s) or length (m)."""
        return self.total_flight_s if self.objective == "time" else self.total_length_m

    def of_drone(self, d: int) -> list[Sortie]:
        return sorted((s for s in self.sorties if s.drone == d), key=lambda s: s.index)

    def visits(self) -> list[int]:
        """Every stop visited, in sortie order."""
        return [k for s in self.sorties for k in s.stops]


def sortie_use(route: Sequence[int], use: NDArray[np.float64], limit: SortieLimit,
               service_s: float) -> float:
    """What a sortie (its stops, indices 1..N) takes from the budget: its legs and hovers."""
    nodes = np.array([0, *route, 0])
    return float(use[nodes[:-1], nodes[1:]].sum()) + len(route) * limit.stop_use(service_s)


def nearest_neighbour(costs: Costs, limit: SortieLimit, *, service_s: float = 0.0,
                      objective: str = "time") -> list[list[int]]:
    """The baseline's sorties (see the module docstring): greedy nearest unvisited stop by the
    objective's cost; a new sortie from the depot when the next leg, its hover and the way home
    from it would exceed what is left. Ties go to the lowest index."""
    use = check_costs(costs, limit, service_s)
    cost = costs.objective(objective)
    n = costs.n_stops
    left = np.ones(n + 1, dtype=bool)
    left[0] = False
    sorties: list[list[int]] = []
    here, used = 0, 0.0
    cur: list[int] = []
    stop = limit.stop_use(service_s)
    while left.any():
        c = np.where(left, cost[here], np.inf)
        nxt = int(np.argmin(c))
        fits = math.isfinite(c[nxt]) and \
            used + use[here, nxt] + stop + use[nxt, 0] <= limit.budget
        if here != 0 and not fits:
            sorties.append(cur)
            here, used, cur = 0, 0.0, []
            continue
        # from the depot every stop's round trip fits (check_costs)
        used += use[here, nxt] + stop
        cur.append(nxt)
        left[nxt] = False
        here = nxt
    if cur:
        sorties.append(cur)
    return sorties


_SCALE = {"time": 1000.0, "length": 1000.0}
"""The objective in PyVRP's integers: milliseconds, millimetres."""
_USE_SCALE = {"range": 1000.0, "energy": 1000.0}
"""The budget in PyVRP's integers: millimetres, millijoules."""


def solve_pyvrp(costs: Costs, limit: SortieLimit, *, service_s: float = 0.0,
                objective: str = "time", seed: int = 0, time_limit_s: float = 5.0,
                max_iterations: int | None = None,
                initial: list[list[int]] | None = None) -> tuple[list[list[int]], dict[str, Any]]:
    """PyVRP's sorties (see the module docstring): the search stops after ``max_iterations``
    (deterministic for a ``seed``) or ``time_limit_s``, whichever is first; ``initial``
    sorties (the baseline's) seed it. Leg uses are rounded up and the budget down, so that a
    sortie PyVRP finds feasible is feasible."""
    try:
        import pyvrp
        from pyvrp.stop import MaxIterations, MaxRuntime, MultipleCriteria
    except ImportError:
        raise OptionError("solver", "pyvrp", "tours need PyVRP: pip install 'flypath[tours]'") \
            from None
    use = check_costs(costs, limit, service_s)
    cost = costs.objective(objective)
    n = costs.n_stops
    big = 1 << 40  # PyVRP's own default for a missing edge is 2^44
    cs = _SCALE[objective]
    us = _USE_SCALE[limit.kind]
    dist = np.where(np.isfinite(cost), np.rint(cost * cs), big).astype(np.int64)
    dur = np.where(np.isfinite(use), np.ceil(use * us), big).astype(np.int64)
    np.fill_diagonal(dist, 0)
    np.fill_diagonal(dur, 0)
    budget = int(math.floor(limit.budget * us))
    svc = int(math.ceil(limit.stop_use(service_s) * us))
    m = pyvrp.Model()
    locs = [m.add_location(float(x), float(y), name=costs.ids[k])
            for k, (x, y) in enumerate(costs.points)]
    m.add_depot(locs[0], name=costs.ids[0])
    for k in range(1, n + 1):
        m.add_client(locs[k], service_duration=svc, name=costs.ids[k])
    m.add_vehicle_type(num_available=n, shift_duration=budget, unit_distance_cost=1,
                       unit_duration_cost=0)
    for i in range(n + 1):
        for j in range(n + 1):
            if i != j:
                m.add_edge(locs[i], locs[j], distance=int(dist[i, j]), duration=int(dur[i, j]))
    data = m.data()
    stops: list[Any] = [MaxRuntime(time_limit_s)]
    if max_iterations is not None:
        stops.append(MaxIterations(max_iterations))
    crit = stops[0] if len(stops) == 1 else MultipleCriteria(stops)
    init = None if initial is None else pyvrp.Solution(data, [[k - 1 for k in r] for r in initial])
    t0 = time.perf_counter()
    res = m.solve(crit, seed=seed, display=False, initial_solution=init)
    wall = time.perf_counter() - t0
    best = res.best
    if not best.is_feasible() or not best.is_complete():
        raise TourError("PyVRP found no feasible tour covering every stop")
    # PyVRP numbers its clients from 0: client k - 1 is stop k (the costs' point k)
    routes = [[int(a.idx) + 1 for a in r.schedule() if a.is_client()] for r in best.routes()]
    routes = [r for r in routes if r]
    return routes, {"solve_s": wall, "iterations": int(res.num_iterations),
                    "pyvrp_cost": int(res.cost()), "pyvrp": _version("pyvrp")}


def _version(dist: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:  # pragma: no cover
        return "unknown"


def schedule(routes: list[list[int]], costs: Costs, limit: SortieLimit, *, drones: int,
             service_s: float = 0.0, swap_s: float = 0.0) -> list[Sortie]:
    """Hand the sorties to ``drones`` drones: longest first (by duration, hovers included),
    each to the drone that is back first (lowest number on a tie), which flies it after a
    battery swap of ``swap_s`` (none before its first)."""
    if drones < 1:
        raise OptionError("drones", drones, "must be >= 1")
    use = limit.leg_use(costs.length_m, costs.time_s)
    info = []
    for r in routes:
        nodes = np.array([0, *r, 0])
        ln = float(costs.length_m[nodes[:-1], nodes[1:]].sum())
        fl = float(costs.time_s[nodes[:-1], nodes[1:]].sum())
        info.append((r, ln, fl, len(r) * service_s, sortie_use(r, use, limit, service_s)))
    order = sorted(range(len(info)), key=lambda k: (-(info[k][2] + info[k][3]), k))
    free = [0.0] * drones
    count = [0] * drones
    out = []
    for k in order:
        r, ln, fl, sv, u = info[k]
        d = min(range(drones), key=lambda i: (free[i], i))
        start = free[d] + (swap_s if count[d] else 0.0)
        end = start + fl + sv
        out.append(Sortie(d, count[d], tuple(r), ln, fl, sv, u, start, end))
        free[d] = end
        count[d] += 1
    return sorted(out, key=lambda s: (s.drone, s.index))


def plan_tours(costs: Costs, limit: SortieLimit, *, drones: int, service_s: float = 0.0,
               objective: str = "time", swap_s: float = 120.0, seed: int = 0,
               time_limit_s: float = 5.0, max_iterations: int | None = None
               ) -> tuple[TourPlan, TourPlan]:
    """The solver's plan and the baseline's, on the same costs (see the module docstring).
    The solver starts from the baseline's sorties; where its plan is not better in the
    objective (in floating point: PyVRP compares rounded integers), it is the baseline's,
    and ``stats["kept_baseline"]`` says so."""
    if not (math.isfinite(service_s) and service_s >= 0):
        raise OptionError("service-s", service_s, "must be a finite number >= 0 (s)")
    if not (math.isfinite(swap_s) and swap_s >= 0):
        raise OptionError("swap-s", swap_s, "must be a finite number >= 0 (s)")
    costs.objective(objective)
    t0 = time.perf_counter()
    base = nearest_neighbour(costs, limit, service_s=service_s, objective=objective)
    base_s = time.perf_counter() - t0
    routes, stats = solve_pyvrp(costs, limit, service_s=service_s, objective=objective,
                                seed=seed, time_limit_s=time_limit_s,
                                max_iterations=max_iterations, initial=base)

    def plan(method: str, rs: list[list[int]], wall: float, st: dict[str, Any]) -> TourPlan:
        return TourPlan(method, tuple(schedule(rs, costs, limit, drones=drones,
                                               service_s=service_s, swap_s=swap_s)),
                        drones, objective, limit, service_s, swap_s, wall, st)

    baseline = plan("nearest-neighbour", base, base_s, {})
    solved = plan("pyvrp", routes, float(stats["solve_s"]), stats)
    if solved.total() > baseline.total():
        solved = plan("pyvrp", base, float(stats["solve_s"]), {**stats, "kept_baseline": True})
    _check_plan(solved, costs)
    _check_plan(baseline, costs)
    return solved, baseline


def _check_plan(plan: TourPlan, costs: Costs) -> None:
    """Every stop once, every sortie within the limit (the invariants, checked always)."""
    seen = sorted(plan.visits())
    if seen != list(range(1, costs.n_stops + 1)):
        raise TourError(f"{plan.method}: the sorties do not visit every stop exactly once")
    for s in plan.sorties:
        if s.use > plan.limit.budget * (1 + 1e-12):
            raise TourError(f"{plan.method}: sortie {s.drone}-{s.index} needs "
                            f"{_amount(s.use, plan.limit)}, above the limit")


# -- legs on exact geometry -------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Leg:
    """One leg of a sortie as flown: its certified route, verified on exact geometry."""

    frm: int
    to: int
    segments: NDArray[np.float64]
    length_m: float
    time_s: float
    verification: Any


def plan_legs(city: Any, costs: Costs, sortie: Sortie, *, seed: int = 0,
              samples: int = 2000) -> list[Leg]:
    """Re-plan the sortie's legs with the city (the matrix's queries: the same generator,
    :func:`flypath.city.pair_seed`, so the same routes) and verify each on exact geometry
    (:func:`flypath.checking.verify_path`). A leg without a route, or one that fails the check,
    is a :class:`TourError`."""
    from flypath.checking import verify_path
    from flypath.city import pair_seed
    from flypath.geometry import bezier

    out = []
    nodes = sortie.nodes
    for a, b in zip(nodes[:-1], nodes[1:], strict=True):
        res = city.route(costs.points[a], costs.points[b], rng=pair_seed(seed, a, b))
        if not res.success:
            raise TourError(f"leg {costs.ids[a]} -> {costs.ids[b]}: no route on re-planning "
                            f"({res.status.value})")
        segs = np.asarray(res.segments, dtype=float)
        ver = verify_path(city.world, segs, samples)
        if ver.collides:
            raise TourError(f"leg {costs.ids[a]} -> {costs.ids[b]}: fails the exact check "
                            f"(segment {ver.first_hit_segment})")
        out.append(Leg(a, b, segs, float(bezier.arc_length(segs).sum()),
                       city.flight_time(segs), ver))
    return out

# -- outputs ------------------------------------------------------------------------------------


def sortie_name(drone: int, index: int) -> str:
    """``d1-s1``: drone and sortie, both counted from 1."""
    return f"d{drone + 1}-s{index + 1}"


def drone_name(drone: int) -> str:
    return f"d{drone + 1}"


def _chain(legs: Sequence[Leg]) -> NDArray[np.float64]:
    return np.concatenate([leg.segments for leg in legs]) if legs else np.zeros((0, 4, 2))


def drone_record(plan: TourPlan, drone: int, legs: dict[tuple[int, int], list[Leg]],
                 costs: Costs, *, scenario: str, vehicle: Vehicle | None, seed: int,
                 kappa_max: float, margin_m: float) -> dict[str, Any]:
    """The route file (``flypath-route/1``, docs/formats.md) of one drone: its sorties' legs
    end to end (each leg a certified route from rest to rest: joined at the stops, where the
    aircraft hovers, and at the depot, where it lands for a new battery), and in ``tour`` the
    depot, each sortie's stops, segment ranges, legs and times."""
    from flypath import formats
    from flypath.metrics import path_metrics
    from flypath.path import finite_or_none

    sorties = plan.of_drone(drone)
    all_legs = [leg for s in sorties for leg in legs[(s.drone, s.index)]]
    segs = _chain(all_legs)
    mets = [path_metrics(leg.segments) for leg in all_legs]
    clear = min((leg.verification.min_clearance_m for leg in all_legs), default=math.inf)
    zone = min((leg.verification.min_zone_clearance_m for leg in all_legs), default=math.inf)
    entries = []
    k = 0
    for s in sorties:
        first = k
        stops, leg_rows = [], []
        for leg in legs[(s.drone, s.index)]:
            m = leg.segments.shape[0]
            leg_rows.append({"from": costs.ids[leg.frm], "to": costs.ids[leg.to],
                             "segments": [k, k + m], "length_m": leg.length_m,
                             "flight_time_s": leg.time_s,
                             "min_clearance_m": finite_or_none(leg.verification.min_clearance_m)})
            k += m
            if leg.to != 0:
                stops.append({"id": costs.ids[leg.to], "xy": costs.points[leg.to].tolist(),
                              "segment": k, "hover_s": plan.service_s})
        entries.append({"sortie": sortie_name(s.drone, s.index), "segments": [first, k],
                        "stops": stops, "legs": leg_rows, "length_m": s.length_m,
                        "flight_time_s": s.flight_s, "hover_s": s.service_s,
                        "use": s.use, "use_unit": plan.limit.unit, "start_s": s.start_s,
                        "end_s": s.end_s})
    return {
        "format": formats.format_tag("route"), "scenario": scenario, "planner": "flyable",
        "seed": seed, "success": True, "status": "solved", "segments": segs.tolist(),
        "metrics": {"length_m": float(sum(m.length_m for m in mets)),
                    "kappa_max": float(max((m.kappa_max for m in mets), default=0.0)),
                    "smoothness_rad": float(sum(m.smoothness_rad for m in mets)),
                    "c1_jump": float(max((m.c1_jump for m in mets), default=0.0)),
                    "c2_jump": float(max((m.c2_jump for m in mets), default=0.0))},
        "timing_ms": {"total": 1e3 * plan.solve_s},
        "params": {"kappa_max": kappa_max, "safety_margin": margin_m},
        "verification": {"collides": False, "min_clearance_m": finite_or_none(clear),
                         "safety_margin_m": margin_m,
                         "min_zone_clearance_m": finite_or_none(zone),
                         "samples_per_segment": max((leg.verification.samples_per_segment
                                                     for leg in all_legs), default=0),
                         "per": "leg"},
        "flyability": {"flight_time_s": float(sum(s.flight_s for s in sorties)),
                       "vehicle": None if vehicle is None else vehicle.to_dict()},
        "tour": {"drone": drone_name(drone), "method": plan.method, "objective": plan.objective,
                 "depot": costs.points[0].tolist(), "limit": plan.limit.describe(),
                 "service_s": plan.service_s, "swap_s": plan.swap_s, "sorties": entries},
    }


def sortie_mission(legs: Sequence[Leg], costs: Costs, origin: Any, *, alt: float,
                   tolerance: float, autopilot: str, service_s: float, limits: Any) -> Any:
    """The sortie as one mission (:func:`flypath.export.build_mission`: home at the depot,
    take-off, the waypoints of its legs, land at the depot), each stop a ``NAV_WAYPOINT``
    with ``param1`` (hold time, PX4 and ArduPilot alike) ``service_s`` and the corner
    tolerance as its acceptance radius: the aircraft stops and hovers there."""
    from flypath.export import build_mission
    from flypath.mission import MAV_CMD, MAV_FRAME, MissionItem

    segs = _chain(legs)
    m = build_mission(segs, origin, alt=alt, tolerance=tolerance, autopilot=autopilot,
                      end="land", limits=limits)
    stops = np.array([costs.points[leg.to] for leg in legs[:-1]]).reshape(-1, 2)
    hold: set[int] = set()
    for p in stops:
        hit = np.flatnonzero((m.waypoints == p).all(axis=1))
        if not hit.size:  # pragma: no cover - a stop is a segment's end, always a waypoint
            raise TourError(f"stop {_xy(p)} is not among the sortie's waypoints")
        hold.update(int(h) for h in hit if 0 < h < m.waypoints.shape[0] - 1)
    items, wp = [], 0
    rel = MAV_FRAME["global_relative_alt"]
    for it in m.items:
        if it.command == MAV_CMD["waypoint"] and it.frame == rel:
            wp += 1
            if wp in hold:
                it = MissionItem(it.command, it.frame, (float(service_s), tolerance / 2, 0.0,
                                                        it.params[3]), it.lat, it.lon, it.alt)
        items.append(it)
    return m, items


def summary_rows(plan: TourPlan, costs: Costs) -> list[dict[str, Any]]:
    """One row per sortie: drone, sortie, stops, length, flight and hover time, budget used,
    start and end."""
    rows = []
    for s in sorted(plan.sorties, key=lambda s: (s.drone, s.index)):
        used = s.use if plan.limit.kind == "range" else s.use / 3600.0
        rows.append({"drone": drone_name(s.drone), "sortie": sortie_name(s.drone, s.index),
                     "stops": len(s.stops), "stop_ids": " ".join(costs.ids[k] for k in s.stops),
                     "length_m": round(s.length_m, 1), "flight_s": round(s.flight_s, 1),
                     "hover_s": round(s.service_s, 1),
                     "used": round(used, 2 if plan.limit.kind == "energy" else 1),
                     "used_unit": "m" if plan.limit.kind == "range" else "Wh",
                     "used_pct": round(100.0 * s.use / plan.limit.budget, 1),
                     "start_s": round(s.start_s, 1), "end_s": round(s.end_s, 1)})
    return rows


def summary_markdown(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    if not rows:
        return ""
    keys = list(rows[0])
    out = ["| " + " | ".join(keys) + " |", "|" + "|".join("---" for _ in keys) + "|"]
    out += ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(out) + "\n"


def write_summary(path: Any, rows: list[dict[str, Any]], head: str = "") -> None:
    """``.md``: ``head`` then the Markdown table; anything else: CSV. Whole or not at all."""
    import csv
    import os

    from flypath._files import atomic_open

    if os.fspath(path).lower().endswith(".md"):
        with atomic_open(path) as fh:
            fh.write(head + ("\n" if head else "") + summary_markdown(rows))
        return
    with atomic_open(path, newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else [], lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def tour_stops(path: Any) -> tuple[tuple[str, ...], NDArray[np.float64]]:
    """The stops of a CSV file: as :func:`flypath.city.read_points` (header ``x,y`` or
    ``id,x,y``); ids ``s1 .. sN`` for a file without them."""
    from flypath.city import read_points

    ids, pts = read_points(path)
    if all(i == str(k) for k, i in enumerate(ids)):
        ids = tuple(f"s{k + 1}" for k in range(len(ids)))
    if "depot" in ids:
        raise OptionError("stops", path, "'depot' is the depot's id: give the stop another")
    return ids, pts
