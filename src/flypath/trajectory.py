r"""From route to trajectory: a speed profile along a route and time-stamped samples.

Along the route the speed is limited by the cruise ceiling and by the lateral acceleration the
aircraft may pull in a turn (the paper's §4.6 check, :math:`a_{lat} = v^2 \kappa`):

.. math:: v(s) \le v_{lim}(s) = \min\left(v_{max}, \sqrt{a_{lat,max} / \kappa(s)}\right),

then a **forward pass** :math:`v_{i+1} \le \sqrt{v_i^2 + 2 a_{long,max} \Delta s}` (it cannot
speed up faster than the longitudinal limit) and a **backward pass**
:math:`v_i \le \sqrt{v_{i+1}^2 + 2 a_{long,max} \Delta s}` (it must be able to brake for what comes)
give the fastest profile within all three limits, starting and ending at the given speeds
(default: from and to a hover). Time follows from :math:`\Delta t = 2 \Delta s / (v_i + v_{i+1})`.
The samples carry position, velocity :math:`v \mathbf{t}`, acceleration
:math:`a_{long} \mathbf{t} + v^2 \kappa \mathbf{n}`, heading and signed curvature. A polyline
corner (a heading jump at a joint) can only be flown exactly by stopping there: the profile
comes to rest at every corner.

With a **jerk limit** (``SpeedLimits.j_max``, as :meth:`SpeedLimits.for_vehicle` gives) the
passes' profile is the ceiling of linear programmes in :math:`x = v^2` on samples every
:data:`LP_SPACING_M`: acceleration, longitudinal jerk (the change of acceleration between two
intervals over the least time between their midpoints) and lateral jerk
(:math:`d(v^2 \kappa)/dt`) within their limits, the speed taken at its ceiling in those bounds,
each next round under the last solution grown by :data:`LP_GROWTH` (climbing, then
tightening); solved by HiGHS (``highspy``). ``docs/vehicles.md`` says exactly what holds.
``j_long`` and ``j_lat`` report both jerks per sample.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath._files import atomic_open
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.vehicle import Vehicle

__all__ = ["SpeedLimits", "Trajectory", "speed_profile", "duration_bound",
           "lateral_acceleration_at", "CSV_COLUMNS"]

Float = NDArray[np.float64]
Ceiling = Callable[[Float, Float], Float]
"""A speed ceiling along a route: ``(s, kappa) -> v`` at arc lengths ``s`` (m), ``kappa`` the
largest curvature near each (1/m)."""
CSV_COLUMNS = ("t", "s", "x", "y", "vx", "vy", "ax", "ay", "speed", "heading", "curvature",
               "a_lat", "a_long", "j_long", "j_lat")


@dataclass(frozen=True)
class SpeedLimits:
    """Limits of the aircraft (SI units).

    Attributes
    ----------
    v_max : float
        Cruise ceiling (m/s).
    a_lat_max : float
        Largest lateral acceleration in turns (m/s²).
    a_long_max : float
        Largest longitudinal acceleration and deceleration (m/s²).
    v_start, v_end : float
        Speed at the start and at the goal (m/s); 0 = from and to a hover.
    j_max : float or None
        Jerk limit (m/s³), longitudinal and lateral; ``None``: no jerk limit (the forward and
        backward passes alone).
    v_min : float
        Slowest speed (m/s) anywhere: 0 for a multirotor, the minimum airspeed of a fixed-wing
        (which then also starts and ends at it or faster).
    """

    v_max: float = 10.0
    a_lat_max: float = 5.0
    a_long_max: float = 2.0
    v_start: float = 0.0
    v_end: float = 0.0
    j_max: float | None = None
    v_min: float = 0.0

    def __post_init__(self) -> None:
        for name in ("v_max", "a_lat_max", "a_long_max"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise OptionError(name, v, "must be a finite number > 0")
        j = self.j_max
        if j is not None and not (isinstance(j, int | float) and math.isfinite(j) and j > 0):
            raise OptionError("j_max", j, "must be a finite number > 0, or None")
        if not (isinstance(self.v_min, int | float) and 0 <= self.v_min <= self.v_max):
            raise OptionError("v_min", self.v_min, f"must lie in [0, v_max = {self.v_max}]")
        for name in ("v_start", "v_end"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v)
                    and self.v_min <= v <= self.v_max):
                raise OptionError(name, v, f"must lie in [v_min = {self.v_min}, v_max = "
                                           f"{self.v_max}]")

    @classmethod
    def for_vehicle(cls, vehicle: Vehicle) -> SpeedLimits:
        """The vehicle's limits, jerk included; a vehicle that cannot hover starts and ends at
        its minimum speed."""
        return cls(v_max=vehicle.v_max, a_lat_max=vehicle.a_lat_max,
                   a_long_max=vehicle.a_long_max, v_start=vehicle.v_min, v_end=vehicle.v_min,
                   j_max=vehicle.j_max, v_min=vehicle.v_min)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Time-stamped samples ``(n,)`` / ``(n, 2)`` along a route."""

    t: Float
    s: Float
    position: Float
    velocity: Float
    acceleration: Float
    speed: Float
    heading: Float
    curvature: Float
    a_lat: Float
    a_long: Float
    limits: SpeedLimits
    j_long: Float
    j_lat: Float

    @property
    def duration_s(self) -> float:
        return float(self.t[-1])

    def write_csv(self, path: str | os.PathLike[str]) -> None:
        """One row per sample, columns :data:`CSV_COLUMNS` (SI units, heading in rad)."""
        cols = np.column_stack([self.t, self.s, self.position, self.velocity, self.acceleration,
                                self.speed, self.heading, self.curvature, self.a_lat,
                                self.a_long, self.j_long, self.j_lat])
        with atomic_open(path, newline="") as fh:
            w = csv.writer(fh)
            w.writerow(CSV_COLUMNS)
            w.writerows([[f"{v:.9g}" for v in row] for row in cols])


def _dense(segments: Float, per_segment: int) -> tuple[Float, Float, Float, Float]:
    """Arc length, points, unit tangents and signed curvature on a dense parameter grid."""
    t = np.linspace(0.0, 1.0, per_segment + 1)
    pts = bezier.evaluate(segments, t)
    d1 = bezier.derivative(segments, t, 1)
    kap = bezier.curvature(segments, t, signed=True)
    speed = np.hypot(d1[..., 0], d1[..., 1])
    ds = 0.5 * (speed[:, 1:] + speed[:, :-1]) * np.diff(t)
    # one grid for the whole chain: drop each segment's first point after the first segment
    s_seg = np.concatenate([np.zeros((segments.shape[0], 1)), np.cumsum(ds, axis=1)], axis=1)
    offsets = np.concatenate([[0.0], np.cumsum(s_seg[:, -1])[:-1]])
    s = (s_seg + offsets[:, None])
    keep = np.ones_like(s, dtype=bool)
    keep[1:, 0] = False
    with np.errstate(invalid="ignore", divide="ignore"):
        tan = d1 / speed[..., None]
    tan = np.where(np.isfinite(tan), tan, np.nan)
    s, pts, tan, kap = s[keep], pts[keep], tan[keep], kap[keep]
    # vanishing speed (a straight cubic with a double end point): borrow the neighbour's tangent
    bad = ~np.isfinite(tan).all(axis=1)
    if bad.any():
        idx = np.arange(len(s))
        good = idx[~bad]
        nearest = good[np.clip(np.searchsorted(good, idx[bad]), 0, len(good) - 1)]
        tan[bad] = tan[nearest]
        kap[bad] = 0.0
    kap = np.where(np.isfinite(kap), kap, 0.0)
    return s, pts, tan, kap


def speed_profile(segments: ArrayLike, limits: SpeedLimits | None = None, *,
                  ds: float = 0.05, ceiling: Ceiling | None = None) -> Trajectory:
    """The fastest speed profile along a route within ``limits`` (see the module docstring),
    sampled every ``ds`` metres of arc length (and at the end). ``ceiling(s, kappa)``, where
    given, is one more speed ceiling at the arc lengths ``s`` (the largest curvature near each
    in ``kappa``): a 3-D route's climbs and the jerk across its plane
    (:func:`flypath.route3d.flight_ceiling`)."""
    limits = limits or SpeedLimits()
    s, pos, heading, kap, v_lim = _sampled(segments, limits, ds, ceiling)
    v = _accel_profile(s, v_lim, limits)
    if limits.j_max is not None:
        v = _jerk_profile(s, v, kap, limits)
    t = _times(s, v, limits)
    tangent = np.column_stack([np.cos(heading), np.sin(heading)])
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    # longitudinal acceleration from v dv/ds (central differences in s)
    a_long = np.gradient(0.5 * v * v, s)
    a_lat = v * v * kap
    vel = v[:, None] * tangent
    acc = a_long[:, None] * tangent + a_lat[:, None] * normal
    return Trajectory(t=t, s=s, position=pos, velocity=vel, acceleration=acc, speed=v,
                      heading=np.arctan2(np.sin(heading), np.cos(heading)), curvature=kap,
                      a_lat=a_lat, a_long=a_long, limits=limits,
                      j_long=_jerk(t, v * v, np.diff(s), 0.0), j_lat=_jerk(t, v * v * kap))


def duration_bound(segments: ArrayLike, limits: SpeedLimits | None = None, *,
                   ds: float = 0.05, ceiling: Ceiling | None = None) -> float:
    """A lower bound (s) of ``speed_profile(segments, limits, ds=ds, ceiling=ceiling)``'s
    duration, a fraction of its cost where there is a jerk limit: the time at the passes'
    speeds on the same samples (raised to ``v_min`` where they are below it), which every
    round of the jerk-limited profile stays under (within 0.5 % of it on city routes)."""
    limits = limits or SpeedLimits()
    s, _, _, _, v_lim = _sampled(segments, limits, ds, ceiling)
    v = _accel_profile(s, v_lim, limits)
    if limits.j_max is not None:
        v = np.sqrt(np.maximum(v * v, _x_floor(len(s), limits)))
    return float(_times(s, v, limits)[-1])


def _sampled(segments: ArrayLike, limits: SpeedLimits, ds: float, ceiling: Ceiling | None
             ) -> tuple[Float, ...]:
    """:func:`_grid` of the checked ``segments`` every ``ds`` (with a jerk limit, no closer
    than the linear programmes' samples)."""
    segs = np.asarray(segments, dtype=float)
    if segs.ndim != 3 or segs.shape[1:] != (4, 2) or segs.shape[0] == 0:
        raise ValueError(f"a route needs segments (m >= 1, 4, 2), got {segs.shape}")
    if not (math.isfinite(ds) and ds > 0):
        raise OptionError("ds", ds, "must be a finite number > 0 (m)")
    if limits.j_max is not None:
        ds = max(ds, LP_SPACING_M, _length(segs) / (LP_NODES - 1))
    return _grid(segs, limits, ds, ceiling)


def _x_floor(n: int, limits: SpeedLimits) -> Float:
    """The least ``x = v^2`` of the jerk-limited profile's ``n`` samples: ``v_min^2``, from
    ``v_start`` and to ``v_end``."""
    x_lo = np.full(n, limits.v_min**2)
    x_lo[0], x_lo[-1] = limits.v_start**2, limits.v_end**2
    return x_lo


def _times(s: Float, v: Float, limits: SpeedLimits) -> Float:
    """The time at each sample flying the speeds ``v`` at the arc lengths ``s``."""
    vs = v[:-1] + v[1:]
    if (vs <= 0).any():
        raise OptionError("v_start", limits.v_start, "the profile never moves")
    return np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s) / vs)])


def _length(segs: Float) -> float:
    return float(bezier.arc_length(segs).sum())


def _jerk(t: Float, q: Float, h: Float | None = None, edge: float | None = None) -> Float:
    """Per sample, the rate of change (per second) of ``q``'s derivative: with ``h`` the
    arc-length steps, the longitudinal jerk from ``q = v^2`` (the acceleration ``dq/ds / 2``
    is constant on each interval; its change between two intervals over the time between
    their midpoints; ``edge``: the acceleration before the start and after the goal);
    without, ``dq/dt`` itself (the lateral acceleration's rate, ``q = v^2 kappa``), centred."""
    if h is None:
        return np.gradient(q, t) if len(t) > 2 else np.zeros_like(q)
    a = np.diff(q) / (2.0 * h)
    dt = np.diff(t)
    a_ext = np.concatenate([[edge], a, [edge]]) if edge is not None else np.concatenate(
        [[a[0]], a, [a[-1]]])
    dt_ext = np.concatenate([[dt[0]], dt, [dt[-1]]])
    return np.diff(a_ext) / (0.5 * (dt_ext[:-1] + dt_ext[1:]))


def _grid(segs: Float, limits: SpeedLimits, ds: float, ceiling: Ceiling | None = None
          ) -> tuple[Float, ...]:
    """Arc length every ``ds``, position, heading and signed curvature there, and the speed
    ceiling: ``v_max``, the lateral-acceleration cap, ``ceiling`` and a standstill at polyline
    corners."""
    s_d, p_d, t_d, k_d = _dense(segs, 400)
    length = float(s_d[-1])
    n = max(2, int(math.ceil(length / ds)) + 1)
    s = np.linspace(0.0, length, n)
    pos = np.column_stack([np.interp(s, s_d, p_d[:, 0]), np.interp(s, s_d, p_d[:, 1])])
    heading = np.interp(s, s_d, np.unwrap(np.arctan2(t_d[:, 1], t_d[:, 0])))
    # the curvature limit over each interval: the largest |kappa| of the dense samples in it,
    # so that a narrow peak between two profile samples still caps the speed
    kap = np.interp(s, s_d, k_d)
    k_abs = np.abs(k_d)
    bins = np.clip(np.searchsorted(s, s_d, side="right") - 1, 0, n - 1)
    k_cap = np.zeros(n)
    np.maximum.at(k_cap, bins, k_abs)
    np.maximum.at(k_cap, np.clip(bins + 1, 0, n - 1), k_abs)
    with np.errstate(divide="ignore"):
        v_lim = np.minimum(limits.v_max, np.sqrt(limits.a_lat_max / k_cap))
    if ceiling is not None:
        v_lim = np.minimum(v_lim, ceiling(s, k_cap))
    # a corner (heading jump at a joint) can only be flown exactly from a standstill
    for s_corner in _corner_positions(segs):
        v_lim[int(np.argmin(np.abs(s - s_corner)))] = 0.0
    if limits.v_min > 0 and float(v_lim.min()) < limits.v_min:
        at = float(s[int(np.argmin(v_lim))])
        raise OptionError("route", f"s = {at:.1f} m", f"needs a speed below the vehicle's "
                                                     f"v_min {limits.v_min:g} m/s there (a "
                                                     f"corner or a turn too tight for it)")
    return s, pos, heading, kap, v_lim


def _accel_profile(s: Float, v_lim: Float, limits: SpeedLimits) -> Float:
    """The forward and backward passes: the fastest speeds within ``v_lim`` and the
    longitudinal acceleration limit, from ``v_start`` to ``v_end``."""
    # in x = v^2 a pass is x[i+1] = min(cap[i+1], x[i] + 2 a ds_i): with the running sum
    # c_i of 2 a ds, x[i] = c_i + min over j <= i of (cap[j] - c_j), a running minimum
    x = v_lim * v_lim
    x[0] = min(x[0], limits.v_start**2)
    x[-1] = min(x[-1], limits.v_end**2)
    c = np.concatenate([[0.0], np.cumsum(2.0 * limits.a_long_max * np.diff(s))])
    cap = x
    x = np.minimum(c + np.minimum.accumulate(x - c), cap)  # forward: accelerate no faster
    r = c[-1] - c  # backward: be able to brake for what comes
    x = np.minimum(r + np.minimum.accumulate((x - r)[::-1])[::-1], x)
    return np.sqrt(np.maximum(x, 0.0))


LP_SPACING_M = 0.25
"""Sample spacing (m) of a jerk-limited profile, at least (and at most :data:`LP_NODES`
samples): its linear programmes have a variable per sample."""
LP_NODES = 4000
LP_GROWTH = (1.5, 1.5, 1.3, 1.15, 1.07, 1.03, 1.01)
"""Per round of the jerk-limited profile, how much above the last round's speeds the next
ceiling lies: large steps climb from the first round's cautious profile, small ones then
tighten the jerk bounds (which take the speed at its ceiling) around the speeds flown."""


def _jerk_profile(s: Float, v_acc: Float, kap: Float, limits: SpeedLimits) -> Float:
    r"""The jerk-limited profile (module docstring): linear programmes in ``x = v^2`` on the
    samples, the first under the accel-only speeds, each next one under the last one's speeds
    grown by :data:`LP_GROWTH` (never above the accel-only speeds), so that the jerk bounds,
    which take the speed at its ceiling, hold for each solution; the last is kept. Where even
    the first is infeasible (a vehicle that cannot slow below ``v_min``, whose ceilings make
    the bounds too tight), the rounds start from just above ``v_min`` instead; a round whose
    grown ceiling is infeasible is solved again under :func:`_held_where_binding`'s."""
    lp = _JerkLP()
    x_acc = v_acc**2
    x_lo = _x_floor(len(s), limits)
    floor_x = np.maximum((0.05 * limits.v_max) ** 2, x_lo)
    try:
        x = lp.solve(s, kap, np.maximum(x_acc, x_lo), x_lo, limits)
    except OptionError:
        if limits.v_min <= 0:
            raise
        # from the floor: the route flown at v_min throughout (infeasible only when the
        # vehicle cannot fly it at all)
        x = lp.solve(s, kap, x_lo, x_lo, limits)
    for growth in LP_GROWTH:
        ceiling = np.maximum(np.minimum(x_acc, growth**2 * np.maximum(x, floor_x)), x_lo)
        try:
            x_new = lp.solve(s, kap, ceiling, x_lo, limits)
        except OptionError:
            # grown everywhere, the jerk rows (which take the speed at its ceiling) leave no
            # room, as where a fixed-wing must hold v_min through a spiral: grow only where the
            # last solution still meets them, and that programme has it as a feasible point
            ceiling = _held_where_binding(s, kap, x, ceiling, limits)
            try:
                x_new = lp.solve(s, kap, ceiling, x_lo, limits)
            except OptionError:  # only where the solver's tolerances disagree with ours
                continue  # the last solution stands
        x = x_new
    return np.sqrt(np.maximum(x, 0.0))


def _held_where_binding(s: Float, kap: Float, x: Float, ceiling: Float,
                        limits: SpeedLimits) -> Float:
    """``ceiling`` lowered to ``x`` (the last round's solution) on the nodes of every row
    ``x`` breaks with the speeds at ``ceiling``, until it breaks none, so that ``x`` is a
    feasible point under the result: lowering a ceiling only loosens the jerk rows (their
    bounds take the speed at it), and ``x`` met them under its own round's ceiling, which is
    no lower than ``x``."""
    out = ceiling.copy()
    for _ in range(len(s)):
        start, index, value, bound = _jerk_rows(s, kap, np.sqrt(out), limits)
        rows = np.repeat(np.arange(len(bound)), np.diff(start))
        ax = np.bincount(rows, weights=value * x[index], minlength=len(bound))
        bad = np.abs(ax) > bound * (1.0 - 1e-9)
        nodes = np.unique(index[bad[rows]])
        nodes = nodes[out[nodes] > x[nodes]]
        if not nodes.size:
            break
        out[nodes] = x[nodes]
    return out


class _JerkLP:
    """The jerk-limited profile's linear programmes (:func:`_jerk_profile`), one after
    another on the same samples: a round keeps the last one's rows (their columns and values
    depend only on the samples and the curvature; the ceilings, the rows' bounds and the
    weights change), so HiGHS's dual simplex starts from the last round's basis (about five
    times faster a round than from scratch; the same optimum). A programme with other rows, or
    after one that was not solved, is built afresh."""

    def __init__(self) -> None:
        self.solver: Any = None
        self.rows: tuple[bytes, bytes, bytes] | None = None

    def solve(self, s: Float, kap: Float, x_hi: Float, x_lo: Float,
              limits: SpeedLimits) -> Float:
        """One round: the largest time-weighted ``x`` within ``[x_lo, x_hi]`` and the rows of
        :func:`_jerk_rows` (which take the speed at ``sqrt(x_hi)``), solved by HiGHS (dual
        simplex, through its own Python bindings ``highspy``)."""
        import highspy

        x_hi = x_hi.copy()
        x_hi[0], x_hi[-1] = x_lo[0], x_lo[-1]
        start, index, value, bound = _jerk_rows(s, kap, np.sqrt(x_hi), limits)
        h = np.diff(s)
        # maximise sum(w x): w is the flight time's sensitivity to x at the ceiling
        # (d(ds / v) / dx = -ds / (2 v^3)), so slow stretches count most, as in the time
        v_ref = np.maximum(np.sqrt(x_hi), 0.1 * limits.v_max)
        weight = (np.concatenate([[0.0], h]) + np.concatenate([h, [0.0]])) / v_ref**3
        rows = (start.tobytes(), index.tobytes(), value.tobytes())
        solver = self.solver
        if solver is not None and rows == self.rows:
            n, m = len(s), len(bound)
            cols = np.arange(n, dtype=np.int32)
            done = (solver.changeColsBounds(n, cols, x_lo, x_hi),
                    solver.changeColsCost(n, cols, -weight),
                    solver.changeRowsBounds(m, np.arange(m, dtype=np.int32), -bound, bound))
            if any(st != highspy.HighsStatus.kOk for st in done):
                solver = None  # not taken: built afresh
        if solver is None or rows != self.rows:
            lp = highspy.HighsLp()
            lp.num_col_, lp.num_row_ = len(s), len(bound)
            lp.col_cost_, lp.col_lower_, lp.col_upper_ = -weight, x_lo, x_hi
            lp.row_lower_, lp.row_upper_ = -bound, bound
            lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
            lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = start, index, value
            solver = highspy.Highs()
            solver.setOptionValue("output_flag", False)
            solver.setOptionValue("solver", "simplex")
            solver.passModel(lp)
            self.solver, self.rows = solver, rows
        solver.run()
        status = solver.getModelStatus()
        if status != highspy.HighsModelStatus.kOptimal:
            self.solver = self.rows = None  # the next round starts afresh
            raise OptionError("route", f"{len(s)} profile nodes",
                              f"no speed profile within the jerk limit {limits.j_max:g} m/s^3 "
                              f"({solver.modelStatusToString(status)})")
        return np.clip(np.asarray(solver.getSolution().col_value), x_lo, x_hi)


def _jerk_rows(s: Float, kap: Float, v_ub: Float, limits: SpeedLimits
               ) -> tuple[NDArray[np.int32], NDArray[np.int32], Float, Float]:
    """The programme's rows ``-b <= A x <= b``, row-wise (``start, index, value, b``):
    acceleration, longitudinal jerk (the change of acceleration between two intervals) and
    lateral jerk (difference of ``x kappa``), each within its limit over the least time it can
    take with the speed at its ceiling ``v_ub``; rows whose bound is infinite are left out."""
    m = len(s)
    h = np.diff(s)
    j = float(limits.j_max or math.inf)
    i1 = np.arange(m - 1)
    i2 = np.arange(1, m - 1)
    hl, hr = h[:-1], h[1:]
    with np.errstate(divide="ignore"):
        v_mid = np.maximum(v_ub[:-1], v_ub[1:])
        lat_b = np.where(v_mid > 0, j * h / v_mid, np.inf)
        # the speed between the two intervals' midpoints is at most the largest ceiling of
        # their three nodes (x is linear between nodes), so they are at least this far apart
        v3 = np.maximum(np.maximum(v_ub[:-2], v_ub[1:-1]), v_ub[2:])
        long_b = np.where(v3 > 0, j * (hl + hr) / v3, np.inf)
        # the acceleration is 0 before the start and after the goal: the first and last
        # intervals' accelerations, reached within half an interval, change by j dt at most
        v_end = np.maximum(v_ub[[0, m - 1]], v_ub[[1, m - 2]])
        end_b = np.where(v_end > 0, j * h[[0, -1]] ** 2 / v_end, np.inf)
    pair = np.column_stack([i1, i1 + 1])
    blocks = [  # (columns, values, bound) per row
        (pair, np.column_stack([-np.ones(m - 1), np.ones(m - 1)]), 2.0 * limits.a_long_max * h),
        (pair, np.column_stack([-kap[:-1], kap[1:]]), lat_b),
        (np.column_stack([i2 - 1, i2, i2 + 1]),
         np.column_stack([1.0 / hl, -(1.0 / hl + 1.0 / hr), 1.0 / hr]), long_b),
        (np.array([[0, 1], [m - 2, m - 1]]), np.array([[-1.0, 1.0], [-1.0, 1.0]]), end_b),
    ]
    index, value, bound = [], [], []
    for cols, vals, b in blocks:
        keep = np.isfinite(b)
        index.append(cols[keep].ravel())
        value.append(vals[keep].ravel())
        bound.append(b[keep])
    sizes = np.concatenate([np.full(int(np.isfinite(b).sum()), cols.shape[1])
                            for cols, _, b in blocks])
    start = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int32)
    return (start, np.concatenate(index).astype(np.int32), np.concatenate(value),
            np.concatenate(bound))


def _corner_positions(segs: Float) -> list[float]:
    """Arc lengths of the joints where the heading jumps (polyline corners)."""
    if segs.shape[0] < 2:
        return []
    a = segs[:-1, 3] - segs[:-1, 2]
    b = segs[1:, 1] - segs[1:, 0]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    ang = np.abs(np.arctan2(cross, (a * b).sum(axis=1)))
    ends = np.cumsum(bezier.arc_length(segs))[:-1]
    return [float(e) for e, g in zip(ends, ang, strict=True) if g > 1e-9]


def lateral_acceleration_at(segments: ArrayLike, speed: float, samples: int = 1000) -> float:
    r"""The paper's flyability check (§4.6): the largest :math:`a_{lat} = v^2 \kappa` (m/s²)
    along the route flown at constant ``speed`` (curvature on ``samples`` points per segment;
    polyline corners, where the curvature is unbounded, give ``inf``)."""
    segs = np.asarray(segments, dtype=float)
    if _corner_positions(segs):
        return math.inf
    k = bezier.curvature(segs, np.linspace(0.0, 1.0, samples + 1))
    worst = float(np.max(k)) if k.size else 0.0
    return speed * speed * worst
