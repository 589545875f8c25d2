r"""Many routes over one city: what ``flyable`` rebuilds for every query, built once.

:class:`City` holds a world and a vehicle and answers route queries
(:meth:`City.route`, :meth:`City.matrix`) with exactly the routes ``flyable`` gives for the same
``Problem`` (same segments, bit for bit: tested), through the same search, smoothing, repair
rounds, certified check and ``g2-bezier-rrt`` fallback. What it keeps between queries:

* the obstacles as arrays and shapely polygons (``flyable``'s ``_Shapes``), which footprints are
  large, the certified segment check (``SegmentChecker``: its spatial index and kernel);
* the **visibility structure**: every search polygon's convex pieces and seams, built by
  :func:`~flypath.spatial.visibility.search_shapes` (a constrained Delaunay decomposition per
  non-convex footprint: the largest per-query cost of ``flyable`` on a generated city), kept
  per obstacle and per polygon: an obstacle whose inflation a query does not change (all but
  the few near its endpoints or grown by a repair round) reuses its pieces. A city of
  :data:`~flypath.spatial.navmesh.MESH_POLYGONS` obstacles or
  :data:`~flypath.spatial.navmesh.MESH_VERTICES` vertices or more keeps none: its queries
  search a navigation mesh of their polygons, as ``flyable`` does, and the city keeps the mesh
  of the default inflation (every obstacle at the margin plus ``options.inflation_for`` its
  obstacle count: what the
  first attempt of every query whose ends are not near an obstacle searches), built on the
  first such query and reused by the next; a query whose first polygons differ gets a mesh of
  its own, and its repair rounds cut their grown polygons out of the mesh, as in ``flyable``;
* for the repair rounds' "which obstacle does this failing segment come closest to", each
  obstacle's box, so that exact distances are taken only to the obstacles whose box is not
  farther than the nearest one found (the same obstacle and point as the distances to all of
  them: ties go to the lowest index either way).

Nothing is skipped: every attempt's polyline is the exact visibility search over the query's
own polygons (the pieces are those :func:`search_shapes` gives for them), and every segment of
every route passes the certified check.

Why a module, not a subpackage: one class, its matrix and its files, on ``flyable``'s pieces;
the Dask code is two functions beside it. It sits above ``planners`` (it imports ``flyable``,
``trajectory`` and ``vehicle``) and below ``cli``.

Dask (:meth:`City.matrix` with ``scheduler``): the city is scattered once to every worker
(``broadcast``: each worker unpickles it once and keeps it for all its tasks), the ``N (N - 1)``
queries go out in chunks of consecutive pairs, and the results equal a local run's (the
queries' seeds come from the matrix seed and the pair, never from which worker ran them).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from flypath._dask import dask_client
from flypath._files import atomic_open, read_regular
from flypath.checking import SegmentChecker
from flypath.errors import OptionError, ScenarioError
from flypath.geometry import bezier
from flypath.geometry.polygons import convex_decomposition
from flypath.planners.base import (
    DEFAULT_KAPPA_MAX,
    Budget,
    PlanResult,
    PlanStatus,
    Problem,
    empty_result,
    endpoint_status,
)
from flypath.planners.flyable import (
    LARGE_FOOTPRINT_M,
    Flyable,
    FlyableOptions,
    _caps,
    _polygons,
    _Search,
    _shape_boxes,
    _Shapes,
    _subset,
)
from flypath.planners.search import BudgetClock
from flypath.spatial import visibility as _vis
from flypath.spatial.index import GridIndex
from flypath.spatial.navmesh import MESH_POLYGONS, NavMesh, mesh_key, meshed
from flypath.spatial.visibility import Polygons, Polyline
from flypath.trajectory import SpeedLimits, speed_profile
from flypath.vehicle import DEFAULT_VEHICLE, Vehicle, load_vehicle
from flypath.world import Scenario, World

__all__ = ["City", "Matrix", "POINT_LIMITS", "SAME", "pair_seed", "read_points", "MATRIX_FORMAT"]

POINT_LIMITS = SpeedLimits(v_max=10.0, a_lat_max=5.0, a_long_max=2.0)
"""The flight-time limits of the point model (``vehicle=None``), as ``flypath plan --vehicle
point``: no jerk limit."""

MATRIX_FORMAT = "flypath-matrix/1"
"""The ``format`` of a matrix JSON file (:meth:`Matrix.write`)."""

SAME = "same_point"
"""The status of a matrix's diagonal (and of two points that are the same): length 0, time 0."""


KEPT_LANDMARKS = 4
"""Landmarks of the mesh :meth:`City.keep_mesh` keeps (as ``flypath shortest --mesh``)."""


def pair_seed(seed: int, i: int, j: int) -> np.random.Generator:
    """The generator of query ``i -> j`` of a matrix with ``seed`` (only the ``g2-bezier-rrt``
    fallback draws from it): the same wherever the query runs."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i, j)))


@dataclass(frozen=True, eq=False)
class Matrix:
    """The ``N x N`` route matrix of :meth:`City.matrix`: row ``i`` from point ``i``, column
    ``j`` to point ``j``.

    ``length_m``: the certified route's length (m), NaN where there is none; ``time_s``: the
    flight time of the fastest speed profile within the vehicle's limits (s), NaN where there is
    no route; ``status``: the planner's status (``solved``, ``no_path``, ``invalid_start``,
    ``invalid_goal``; :data:`SAME` on the diagonal, where length and time are 0);
    ``iterations``: the search rounds each route took; ``wall_s``: the matrix's wall time;
    ``where``: where it ran.
    """

    points: NDArray[np.float64]
    ids: tuple[str, ...]
    length_m: NDArray[np.float64]
    time_s: NDArray[np.float64]
    status: NDArray[np.str_]
    iterations: NDArray[np.int64]
    wall_s: float = 0.0
    where: str = "local"
    plan_s: NDArray[np.float64] | None = None
    """Each route's planning time (s; not its flight time), where it ran."""

    def __len__(self) -> int:
        return int(self.points.shape[0])

    @property
    def solved(self) -> int:
        """Routes found (off the diagonal)."""
        return int((self.status == PlanStatus.SOLVED.value).sum())

    def write(self, path: str | os.PathLike[str], **meta: Any) -> None:
        """Write the matrix whole or not at all: ``.json`` (:data:`MATRIX_FORMAT`: ids, points,
        the ``N x N`` arrays with ``null`` where there is no route, and ``meta``), else CSV with
        one row per ordered pair ``from,to,length_m,time_s,status,iterations`` (the diagonal
        left out; empty length and time where there is no route)."""
        if os.fspath(path).lower().endswith(".json"):
            def grid(a: NDArray[np.float64]) -> list[list[float | None]]:
                return [[None if math.isnan(x) else float(x) for x in row] for row in a]

            doc = {"format": MATRIX_FORMAT, **meta, "ids": list(self.ids),
                   "points": self.points.tolist(), "length_m": grid(self.length_m),
                   "time_s": grid(self.time_s), "status": self.status.tolist(),
                   "iterations": self.iterations.tolist()}
            with atomic_open(path) as fh:
                json.dump(doc, fh, allow_nan=False)
                fh.write("\n")
            return
        with atomic_open(path, newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["from", "to", "length_m", "time_s", "status", "iterations"])
            n = len(self)
            for i in range(n):
                for j in range(n):
                    if i == j:
                        continue
                    ln, tm = self.length_m[i, j], self.time_s[i, j]
                    w.writerow([self.ids[i], self.ids[j], "" if math.isnan(ln) else repr(float(ln)),
                                "" if math.isnan(tm) else repr(float(tm)), self.status[i, j],
                                int(self.iterations[i, j])])

    def same_results(self, other: Matrix) -> bool:
        """True when two matrices agree on everything but the wall time: lengths and times bit
        for bit (NaN where both have none), statuses, iterations."""
        return (np.array_equal(self.points, other.points) and self.ids == other.ids
                and np.array_equal(self.length_m, other.length_m, equal_nan=True)
                and np.array_equal(self.time_s, other.time_s, equal_nan=True)
                and np.array_equal(self.status, other.status)
                and np.array_equal(self.iterations, other.iterations))


@dataclass(eq=False)
class _CityCache:
    """What the queries share; every entry is a pure function of its key."""

    pieces: dict[bytes, tuple[list[NDArray[np.float64]], NDArray[np.float64]]] = \
        field(default_factory=dict)
    """Per non-convex search polygon (key: its rings' vertices and ring sizes): its convex
    pieces and seams."""


class City:
    """A world and a vehicle, prepared once for many ``flyable`` queries.

    Parameters
    ----------
    world : World or Scenario
        The city (a scenario's world carries its safety margin).
    vehicle : Vehicle, str or None
        The aircraft (a preset's name or a :class:`~flypath.vehicle.Vehicle`; default
        :data:`~flypath.vehicle.DEFAULT_VEHICLE`): its curvature limit and lateral-jerk limit go
        into every query as ``flypath plan --vehicle`` does, and its speed limits into the
        flight times; its ``clearance_m``, where more than the world's margin, is the margin
        its routes keep (as ``flypath plan --vehicle``). ``None``: the point model (the
        scenario's ``kappa_max``, else 0.5; no jerk limit; :data:`POINT_LIMITS`).
    kappa_max : float, optional
        Curvature limit (1/m) instead of the vehicle's.
    options : FlyableOptions, optional
        ``flyable``'s options.
    limits : SpeedLimits, optional
        Flight-time limits instead of the vehicle's.
    """

    def __init__(self, world: World | Scenario, vehicle: Vehicle | str | None = DEFAULT_VEHICLE,
                 *, kappa_max: float | None = None, options: FlyableOptions | None = None,
                 limits: SpeedLimits | None = None) -> None:
        scenario_kappa = None
        if isinstance(world, Scenario):
            scenario_kappa = world.kappa_max
            clear = 0.0 if vehicle is None else load_vehicle(vehicle).clearance_m
            if world.cruise_altitude is not None and clear > world.safety_margin:
                raise ScenarioError("vehicle.clearance_m", clear, (
                    f"more than the margin of the layer at {world.cruise_altitude:g} m "
                    f"({world.safety_margin:g} m), which chose the roofs it flies over: take "
                    f"the layer of the scenario with that margin"))
            world = world.world()
        self.vehicle = None if vehicle is None else load_vehicle(vehicle)
        if self.vehicle is not None and self.vehicle.margin_for(world.margin) > world.margin:
            world = world.inflated(self.vehicle.clearance_m - world.margin)  # its clearance
        self.world = world
        if kappa_max is None:
            kappa_max = self.vehicle.kappa_max if self.vehicle is not None else \
                (scenario_kappa if scenario_kappa is not None else DEFAULT_KAPPA_MAX)
        if not (math.isfinite(kappa_max) and kappa_max > 0):
            raise OptionError("kappa_max", kappa_max, "must be a finite number > 0 (1/m)")
        self.kappa_max = float(kappa_max)
        self.turn_jerk = None if self.vehicle is None else self.vehicle.turn_jerk
        self.options = options or FlyableOptions()
        self.limits = limits or (POINT_LIMITS if self.vehicle is None
                                 else SpeedLimits.for_vehicle(self.vehicle))
        self.shapes = _Shapes.of(world)
        n = self.shapes.is_rect.shape[0]
        self.large = np.zeros(n, dtype=bool)
        if self.shapes.poly.shape[0]:
            b = shapely.bounds(self.shapes.geoms)
            self.large[self.shapes.poly] = np.hypot(b[:, 2] - b[:, 0],
                                                    b[:, 3] - b[:, 1]) > LARGE_FOOTPRINT_M
        self.boxes = _shape_boxes(self.shapes)
        self.cache = _CityCache()
        self._kernel: tuple[Any, tuple[Any, ...]] | None = None
        self._grid: GridIndex | None = None
        # the visibility structure at the default inflation, built now, per obstacle: every
        # query reuses the blocks of the obstacles whose inflation it leaves at the default. A
        # city of MESH_POLYGONS obstacles or MESH_VERTICES vertices or more is searched on a
        # mesh (polyline) instead and needs none
        self.base_inflation = self.options.inflation_for(n)
        polys = None if n >= MESH_POLYGONS else _polygons(
            self.shapes, np.full(n, self.base_inflation), self.options.sides)
        self.parts = None if polys is None or meshed(polys) else _concat(self._blocks(polys))
        self._mesh: tuple[bytes, NavMesh] | None = None  # (map, mesh) of the default polygons

    # -- pickling (Dask): the compiled check is rebuilt where the city is unpickled ----------

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_kernel"] = None
        if self._mesh is not None and not self._mesh[1].landmarks.shape[0]:
            state["_mesh"] = None  # rebuilt where it is needed: cheaper than shipping it
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    @property
    def kernel(self) -> tuple[Any, tuple[Any, ...]]:
        """The certified segment check (``flyable``'s), built once."""
        if self._kernel is None:
            self._kernel = SegmentChecker(self.world, kappa_max=self.kappa_max,
                                          backend=self.options.backend, mode="certified",
                                          tolerance=self.options.tolerance).kernel()
            _vis.warm()
        return self._kernel

    def problem(self, a: ArrayLike, b: ArrayLike) -> Problem:
        """The ``Problem`` of query ``a -> b`` (what ``flyable`` is given for it)."""
        return Problem(self.world, np.asarray(a, dtype=float), np.asarray(b, dtype=float),
                       kappa_max=self.kappa_max, turn_jerk=self.turn_jerk)

    # -- queries ---------------------------------------------------------------------------

    def route(self, a: ArrayLike, b: ArrayLike, *, budget: Budget | None = None,
              rng: int | np.random.Generator | None = 0) -> PlanResult:
        """``flyable``'s route from ``a`` to ``b`` (no headings): the result
        ``Flyable(options).solve(self.problem(a, b), budget=budget, rng=rng)`` gives, with the
        same segments, status and iterations (its timings are this query's)."""
        problem = self.problem(a, b)
        budget = budget or Budget()
        opts = self.options
        record = asdict(opts)
        kernel, kargs = self.kernel
        clock = BudgetClock(budget)
        bad = endpoint_status(problem)
        if bad is not None:
            return empty_result("flyable", *bad, clock.t_start, record)
        return Flyable(opts).search(
            _CitySearch(problem, opts, clock, None, kernel, kargs, city=self), budget, rng,
            record)

    def flight_time(self, segments: ArrayLike) -> float:
        """The flight time (s) of the fastest speed profile along ``segments`` within
        :attr:`limits` (:func:`~flypath.trajectory.speed_profile`)."""
        return float(speed_profile(segments, self.limits).duration_s)

    def query(self, a: ArrayLike, b: ArrayLike, rng: Any = 0
              ) -> tuple[float, float, str, int, float]:
        """One matrix cell: (length m, time s, status, iterations, planning s); NaN length and
        time without a route."""
        if np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float)):
            return 0.0, 0.0, SAME, 0, 0.0
        t0 = time.perf_counter()
        res = self.route(a, b, rng=rng)
        plan = time.perf_counter() - t0
        if not res.success:
            return math.nan, math.nan, res.status.value, res.iterations, plan
        return (float(bezier.arc_length(res.segments).sum()), self.flight_time(res.segments),
                res.status.value, res.iterations, plan)

    def matrix(self, points: ArrayLike, ids: Sequence[str] | None = None, *,
               seed: int = 0, scheduler: str | Any | None = None, security: Any = None,
               chunk: int | None = None,
               progress: Callable[[int], None] | None = None) -> Matrix:
        """The ``N x N`` matrix of routes between ``points`` ``(N, 2)`` (row: from, column: to;
        every off-diagonal cell its own ``flyable`` query; see :class:`Matrix`).

        ``scheduler``: a Dask scheduler address or a ``distributed.Client``: the queries run on
        its workers in chunks of ``chunk`` consecutive queries (default: about four chunks per
        worker thread), the city sent to each worker once; ``security``: TLS to the scheduler
        (:func:`flypath.benchmark.tls_security`). ``progress(k)`` is called as ``k`` more
        queries are done. ``seed``: the seed of the queries' generators (:func:`pair_seed`)."""
        pts = np.array(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] == 0 \
                or not np.isfinite(pts).all():
            raise OptionError("points", pts.shape, "expected finite points (N >= 1, 2)")
        n = pts.shape[0]
        names = tuple(str(i) for i in range(n)) if ids is None else tuple(str(i) for i in ids)
        if len(names) != n:
            raise OptionError("ids", len(names), f"expected {n} ids, one per point")
        pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
        t0 = time.perf_counter()
        if scheduler is None:
            cells = []
            for i, j in pairs:
                cells.append(self.query(pts[i], pts[j], pair_seed(seed, i, j)))
                if progress is not None:
                    progress(1)
            where = "local"
        else:
            cells, where = _run_dask(self, pts, pairs, seed, scheduler, security, chunk, progress)
        wall = time.perf_counter() - t0
        length = np.zeros((n, n))
        times = np.zeros((n, n))
        status = np.full((n, n), SAME, dtype=object)
        iters = np.zeros((n, n), dtype=np.int64)
        plan = np.zeros((n, n))
        for (i, j), (ln, tm, st, it, pl) in zip(pairs, cells, strict=True):
            length[i, j], times[i, j], status[i, j], iters[i, j], plan[i, j] = ln, tm, st, it, pl
        return Matrix(pts, names, length, times, status.astype(str), iters, wall, where, plan)

    # -- the shared pieces -----------------------------------------------------------------

    def _polys(self, pg: Polygons) -> tuple[Polygons, NDArray[np.float64]]:
        """:func:`~flypath.spatial.visibility.search_shapes` of ``pg``, from the pieces kept per
        polygon (the same arrays)."""
        if pg.convex.all():
            return pg, np.zeros((0, 4))
        rings: list[NDArray[np.float64]] = []
        seams: list[NDArray[np.float64]] = []
        rs, pr = pg.ring_start, pg.poly_ring
        for i in range(len(pg)):
            if pg.convex[i]:
                rings.append(pg.verts[rs[pr[i]]: rs[pr[i] + 1]])
                continue
            pieces, cut = self._pieces(pg, i)
            rings += pieces
            seams.append(cut)
        return _pack(rings), np.ascontiguousarray(np.vstack(seams), dtype=float)

    def _blocks(self, pg: Polygons) -> list[_Block]:
        """Per polygon of ``pg``: its rings, convex pieces, seams and corner nodes."""
        verts, nbr, owner = _vis._corner_nodes(pg)
        cut = np.searchsorted(owner, np.arange(len(pg) + 1))
        rs, pr = pg.ring_start, pg.poly_ring
        out = []
        for i in range(len(pg)):
            r0, r1 = int(pr[i]), int(pr[i + 1])
            v = pg.verts[rs[r0]: rs[r1]]
            sizes = np.diff(rs[r0: r1 + 1])
            if pg.convex[i]:
                pieces, seams = [v], np.zeros((0, 4))
            else:
                pieces, seams = self._pieces(pg, i)
            pv = np.vstack(pieces)
            starts = np.concatenate([[0], np.cumsum([q.shape[0] for q in pieces])[:-1]])
            pb = np.column_stack([np.minimum.reduceat(pv[:, 0], starts),
                                  np.minimum.reduceat(pv[:, 1], starts),
                                  np.maximum.reduceat(pv[:, 0], starts),
                                  np.maximum.reduceat(pv[:, 1], starts)])
            out.append(_Block(v, sizes, pg.boxes[i], pv,
                              np.array([q.shape[0] for q in pieces], dtype=np.int64), pb, seams,
                              verts[cut[i]: cut[i + 1]], nbr[cut[i]: cut[i + 1]]))
        return out

    def _pieces(self, pg: Polygons, i: int
                ) -> tuple[list[NDArray[np.float64]], NDArray[np.float64]]:
        """Polygon ``i`` of ``pg`` (not convex) as ``search_shapes`` cuts it: its convex pieces
        and seams (kept per polygon: the same rings give the same pieces)."""
        rs, pr = pg.ring_start, pg.poly_ring
        r0, r1 = int(pr[i]), int(pr[i + 1])
        key = pg.verts[rs[r0]: rs[r1]].tobytes() + rs[r0: r1 + 1].tobytes()
        hit = self.cache.pieces.get(key)
        if hit is None:
            ring = [pg.verts[rs[r]: rs[r + 1]] for r in range(r0, r1)]
            pieces, cut = convex_decomposition(ring[0], ring[1:])
            hit = ([np.asarray(q, dtype=float).reshape(-1, 2) for q in pieces],
                   np.asarray(cut, dtype=float).reshape(-1, 4))
            self.cache.pieces[key] = hit
        return hit

    def search_polygons(self, shapes: _Shapes, infl: NDArray[np.float64], sides: int
                        ) -> tuple[Polygons, Polygons, NDArray[np.float64],
                                   NDArray[np.float64], NDArray[np.float64],
                                   NDArray[np.int64]]:
        """``flyable``'s search polygons ``_polygons(shapes, infl, sides)``, their search pieces
        and seams (:func:`~flypath.spatial.visibility.search_shapes`) and their corner nodes
        and neighbour directions, the same arrays, assembled from the blocks of
        :attr:`base` for every obstacle at the default inflation and built afresh for the
        others (and for bumps)."""
        n = self.shapes.is_rect.shape[0]
        if sides != self.options.sides or shapes.convex.all():
            pg = _polygons(shapes, infl, sides)
            pieces, seams = self._polys(pg)
            return (pg, pieces, seams, *_vis._corner_nodes(pg))
        changed = np.flatnonzero(np.r_[infl[:n] != self.base_inflation,
                                       np.ones(infl.shape[0] - n, dtype=bool)])
        fresh = self._blocks(_polygons(_subset(shapes, changed), infl[changed], sides)) \
            if changed.shape[0] else []
        parts = self.parts
        assert parts is not None, "a city searched on a mesh has no blocks"

        def splice(name: str) -> NDArray[Any]:
            whole, offs = parts[name]
            out, prev = [], 0
            for k, b in zip(changed.tolist(), fresh, strict=True):
                if k < n:
                    out.append(whole[offs[prev]: offs[k]])
                    prev = k + 1
                out.append(getattr(b, name))
            if prev == 0 and not fresh:
                return whole
            out.insert(sum(1 for k in changed.tolist() if k < n) * 2, whole[offs[prev]: offs[n]])
            return np.concatenate(out)

        boxes = np.concatenate([parts["box"][0],
                                np.zeros((infl.shape[0] - n, 4))]) if infl.shape[0] > n \
            else parts["box"][0].copy()
        for k, b in zip(changed.tolist(), fresh, strict=True):
            boxes[k] = b.box
        sizes = splice("sizes")
        rings = parts["rings"][0].copy() if infl.shape[0] == n else \
            np.concatenate([parts["rings"][0], np.zeros(infl.shape[0] - n, dtype=np.int64)])
        for k, b in zip(changed.tolist(), fresh, strict=True):
            rings[k] = b.sizes.shape[0]
        pg = Polygons(np.ascontiguousarray(splice("verts")),
                      np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
                      np.concatenate([[0], np.cumsum(rings)]).astype(np.int64),
                      np.ascontiguousarray(shapes.convex), np.ascontiguousarray(boxes))
        psizes = splice("piece_sizes")
        pieces = Polygons(np.ascontiguousarray(splice("piece_verts")),
                          np.concatenate([[0], np.cumsum(psizes)]).astype(np.int64),
                          np.arange(psizes.shape[0] + 1, dtype=np.int64),
                          np.ones(psizes.shape[0], dtype=np.bool_),
                          np.ascontiguousarray(splice("piece_boxes")))
        seams = np.ascontiguousarray(splice("seams"), dtype=float)
        counts = parts["count"][0].copy() if infl.shape[0] == n else \
            np.concatenate([parts["count"][0], np.zeros(infl.shape[0] - n, dtype=np.int64)])
        for k, b in zip(changed.tolist(), fresh, strict=True):
            counts[k] = b.nodes.shape[0]
        owner = np.repeat(np.arange(counts.shape[0], dtype=np.int64), counts)
        return pg, pieces, seams, splice("nodes"), splice("nbr"), owner

    def polyline(self, start: ArrayLike, goal: ArrayLike, shapes: _Shapes,
                 infl: NDArray[np.float64], sides: int, lo: ArrayLike, hi: ArrayLike
                 ) -> Polyline:
        """``shortest_polyline(start, goal, _polygons(shapes, infl, sides), lo, hi)`` where the
        city is searched without a mesh (:attr:`parts`): the bitangent search
        (:func:`~flypath.spatial.visibility.shortest_polyline`: its steps, in its order, on the
        same arrays) with the polygons, pieces and nodes of :meth:`search_polygons`. (From
        there on a query searches a mesh, :meth:`_mesh_for`, cut by its repair rounds.)"""
        lo_a = np.array(lo, dtype=float)
        hi_a = np.array(hi, dtype=float)
        pg, pieces, seams, verts, nbr_v, owner_v = self.search_polygons(shapes, infl, sides)
        p = len(pg)
        ends = np.array([np.asarray(start, float), np.asarray(goal, float)])
        nodes = np.ascontiguousarray(np.vstack([ends, verts]))
        nbr = np.ascontiguousarray(np.vstack([np.full((2, 4), np.nan), nbr_v]))
        owner = np.concatenate([[-1, -1], owner_v]).astype(np.int64)
        args = pieces.args()
        if p:
            seam_boxes = np.column_stack([np.minimum(seams[:, 0], seams[:, 2]),
                                          np.minimum(seams[:, 1], seams[:, 3]),
                                          np.maximum(seams[:, 0], seams[:, 2]),
                                          np.maximum(seams[:, 1], seams[:, 3])])
            grid = GridIndex.from_boxes(np.vstack([pieces.boxes, seam_boxes]), len(pieces),
                                        lo_a, hi_a)
            keep = _vis._free_nodes_indexed(nodes, args, lo_a, hi_a, grid.geo, grid.gidx)
        else:
            grid = GridIndex.from_boxes(np.zeros((0, 4)), 0, lo_a, hi_a)
            keep = np.ones(2, dtype=bool)
        keep[:2] = True
        nodes = np.ascontiguousarray(nodes[keep])
        nbr = np.ascontiguousarray(nbr[keep])
        owner = owner[keep]
        direct = float(np.hypot(*(nodes[1] - nodes[0])))
        expanded = tests = 0
        via = np.hypot(*(nodes - nodes[0]).T) + np.hypot(*(nodes - nodes[1]).T)
        for factor in _vis.BOUND_FACTORS:
            bound = factor * direct + 1e-9
            sel = np.flatnonzero(via < bound) if math.isfinite(bound) else np.arange(len(nodes))
            sel[:2] = [0, 1]
            g, parent, stats = _vis._astar(np.ascontiguousarray(nodes[sel]),
                                           np.ascontiguousarray(nbr[sel]), args, seams,
                                           grid.geo, grid.gidx, bound)
            expanded += int(stats[0])
            tests += int(stats[1])
            if math.isfinite(g[1]):
                break
        if not math.isfinite(g[1]):
            return Polyline(math.inf, np.zeros((0, 2)), np.zeros(0, dtype=np.int64),
                            nodes.shape[0], expanded, tests)
        idx = [1]
        while idx[-1] != 0:
            idx.append(int(parent[idx[-1]]))
        idx = [int(sel[i]) for i in reversed(idx)]
        return Polyline(float(g[1]), nodes[idx].copy(), owner[idx].copy(), nodes.shape[0],
                        expanded, tests)

    def keep_mesh(self, landmarks: int = KEPT_LANDMARKS,
                  path: str | os.PathLike[str] | None = None) -> str:
        """Build the mesh of the default search polygons now, with ``landmarks`` landmarks
        (:meth:`~flypath.spatial.navmesh.NavMesh.with_landmarks`: a few whole-mesh sweeps, then
        every query's searches, its repair rounds' included, expand far fewer nodes), and keep
        it for every query; with ``path``, read it from there when it was made for these
        polygons, map and landmark count, else build it and write it there
        (:meth:`~flypath.spatial.navmesh.NavMesh.save`). Returns what happened: ``"built"``,
        ``"read"``, or ``"none"`` for a city of fewer than
        :data:`~flypath.spatial.navmesh.MESH_POLYGONS` obstacles and
        :data:`~flypath.spatial.navmesh.MESH_VERTICES` vertices (searched without a mesh).
        With landmarks the routes have the lengths of a city without them, and are the same
        routes up to ties between polylines of one length; the mesh then goes with the city to
        Dask workers. The city's certified check and its grid of the obstacles' boxes are made
        with it, so that the first query starts warm."""
        if landmarks < 0:
            raise OptionError("landmarks", landmarks, "must be >= 0")
        n = self.shapes.is_rect.shape[0]
        if self.parts is not None:
            return "none"
        polys = _polygons(self.shapes, np.full(n, self.base_inflation), self.options.sides)
        lo, hi = self.world.lo, self.world.hi
        key = mesh_key(polys, lo, hi, landmarks)
        mesh = NavMesh.load(path, key) if path is not None else None
        how = "read"
        if mesh is None:
            how = "built"
            mesh = NavMesh.build(polys, lo, hi)
            if landmarks:
                mesh = mesh.with_landmarks(landmarks)
            if path is not None:
                mesh.save(path, key)
        self._mesh = (_map_key(lo, hi), mesh)
        _ = self.kernel  # made with the mesh: the first query starts warm
        self.box_grid()
        return how

    def box_grid(self) -> GridIndex:
        """A grid of the obstacles' boxes (``flyable``'s closest-obstacle and local-repair
        lookups), built once."""
        if self._grid is None:
            self._grid = GridIndex.from_boxes(self.boxes, self.boxes.shape[0], self.world.lo,
                                              self.world.hi)
        return self._grid

    def _mesh_for(self, shapes: _Shapes, infl: NDArray[np.float64], sides: int, lo: ArrayLike,
                  hi: ArrayLike) -> NavMesh:
        """The mesh of the search polygons ``_polygons(shapes, infl, sides)`` in the map
        ``[lo, hi]``: the kept one where they are the default polygons (this city's shapes at
        the default inflation and sides; the key is the map); else one built for them."""
        default = shapes is self.shapes and sides == self.options.sides and \
            bool(np.all(infl == self.base_inflation))
        if not default:
            return NavMesh.build(_polygons(shapes, infl, sides), lo, hi)
        key = _map_key(lo, hi)
        if self._mesh is None or self._mesh[0] != key:
            self._mesh = (key, NavMesh.build(_polygons(shapes, infl, sides), lo, hi))
        return self._mesh[1]


@dataclass(frozen=True, eq=False)
class _Block:
    """One search polygon as the search takes it: its rings' vertices and sizes, its box, its
    convex pieces (vertices, sizes, boxes) and seams, its corner nodes and their neighbour
    directions (``_corner_nodes``)."""

    verts: NDArray[np.float64]
    sizes: NDArray[np.int64]
    box: NDArray[np.float64]
    piece_verts: NDArray[np.float64]
    piece_sizes: NDArray[np.int64]
    piece_boxes: NDArray[np.float64]
    seams: NDArray[np.float64]
    nodes: NDArray[np.float64]
    nbr: NDArray[np.float64]


def _map_key(lo: ArrayLike, hi: ArrayLike) -> bytes:
    """What the kept mesh is of besides the default polygons: the map ``[lo, hi]``."""
    return np.concatenate([np.asarray(lo, float), np.asarray(hi, float)]).tobytes()


def _concat(blocks: list[_Block]) -> dict[str, tuple[NDArray[Any], NDArray[np.int64]]]:
    """The blocks' arrays end to end, each with the offsets ``(n + 1,)`` of each block's rows
    (``box``, ``rings``, ``count``: one row per block)."""
    out: dict[str, tuple[NDArray[Any], NDArray[np.int64]]] = {}
    for name in ("verts", "sizes", "piece_verts", "piece_sizes", "piece_boxes", "seams",
                 "nodes", "nbr"):
        arrs = [getattr(b, name) for b in blocks]
        offs = np.concatenate([[0], np.cumsum([a.shape[0] for a in arrs])]).astype(np.int64)
        out[name] = (np.concatenate(arrs), offs)
    ident = np.arange(len(blocks) + 1, dtype=np.int64)
    out["box"] = (np.stack([b.box for b in blocks]), ident)
    out["rings"] = (np.array([b.sizes.shape[0] for b in blocks], dtype=np.int64), ident)
    out["count"] = (np.array([b.nodes.shape[0] for b in blocks], dtype=np.int64), ident)
    return out


def _pack(rings: list[NDArray[np.float64]]) -> Polygons:
    """``Polygons.of(rings)`` (convex pieces, one ring each), vectorised: the same arrays."""
    if not rings:
        return Polygons.of([])
    sizes = np.array([r.shape[0] for r in rings], dtype=np.int64)
    verts = np.ascontiguousarray(np.vstack(rings), dtype=float)
    ring_start = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    p = sizes.shape[0]
    lo_x = np.minimum.reduceat(verts[:, 0], ring_start[:-1])
    lo_y = np.minimum.reduceat(verts[:, 1], ring_start[:-1])
    hi_x = np.maximum.reduceat(verts[:, 0], ring_start[:-1])
    hi_y = np.maximum.reduceat(verts[:, 1], ring_start[:-1])
    boxes = np.column_stack([lo_x, lo_y, hi_x, hi_y])
    return Polygons(verts, ring_start, np.arange(p + 1, dtype=np.int64),
                    np.ones(p, dtype=np.bool_), boxes)


@dataclass(eq=False)
class _CitySearch(_Search):
    """``flyable``'s search with the city's shapes, pieces and closest-obstacle lookup: only
    where the polyline and the closest obstacle come from differs (:meth:`polyline`,
    :meth:`closest`); the rounds, corners and certified checks are ``_Search``'s own."""

    city: City | None = None

    def __post_init__(self) -> None:
        city = self.city
        assert city is not None
        self.shapes = city.shapes
        self.n = self.shapes.is_rect.shape[0]
        self.search_shapes = self.shapes
        self.bumps = np.zeros((0, 2))
        self.caps = _caps(self.shapes, [self.problem.start, self.problem.goal], self.opts.sides)
        self.large = city.large.copy()  # a search may mark footprints held back by its ends
        self.boxes = city.boxes  # the shapes' boxes, kept by the city (bumps are appended)
        self.near = city.box_grid()

    def uses_mesh(self, infl: np.ndarray, sides: int) -> bool:
        assert self.city is not None
        return self.city.parts is None

    def visibility_polyline(self, infl: np.ndarray, sides: int) -> Polyline:
        city, problem = self.city, self.problem
        assert city is not None
        return city.polyline(problem.start, problem.goal, self.search_shapes, infl, sides,
                             problem.world.lo, problem.world.hi)

    def fresh_mesh(self, infl: np.ndarray, sides: int) -> NavMesh:
        city, world = self.city, self.problem.world
        assert city is not None
        return city._mesh_for(self.search_shapes, infl, sides, world.lo, world.hi)

    def may_take_corridor(self) -> bool:
        city, world = self.city, self.problem.world
        assert city is not None
        return city._mesh is None or city._mesh[0] != _map_key(world.lo, world.hi)


def _run_chunk(city: City, pts: NDArray[np.float64], pairs: list[tuple[int, int]], seed: int
               ) -> list[tuple[float, float, str, int, float]]:
    """A worker's chunk of queries."""
    return [city.query(pts[i], pts[j], pair_seed(seed, i, j)) for i, j in pairs]


def _run_dask(city: City, pts: NDArray[np.float64], pairs: list[tuple[int, int]], seed: int,
              scheduler: str | Any, security: Any, chunk: int | None,
              progress: Callable[[int], None] | None
              ) -> tuple[list[tuple[float, float, str, int, float]], str]:
    own = isinstance(scheduler, str)
    with dask_client(scheduler, security) as (distributed, client):
        threads = max(1, sum(client.nthreads().values()))
        size = chunk or max(1, math.ceil(len(pairs) / (4 * threads)))
        chunks = [pairs[k: k + size] for k in range(0, len(pairs), size)]
        # the city once per worker; the points are small and go with every task
        remote = client.scatter(city, broadcast=True, hash=False)
        futures = [client.submit(_run_chunk, remote, pts, c, seed, pure=False) for c in chunks]
        index = {f.key: k for k, f in enumerate(futures)}
        out: list[list[tuple[float, float, str, int, float]]] = [[] for _ in chunks]
        for fut in distributed.as_completed(futures):
            k = index[fut.key]
            out[k] = fut.result()
            if progress is not None:
                progress(len(chunks[k]))
        workers = len(client.nthreads())
        where = (f"Dask {scheduler if own else 'client'}: {workers} worker"
                 f"{'s' if workers != 1 else ''}, {threads} thread{'s' if threads != 1 else ''}")
        return [cell for part in out for cell in part], where


def read_points(path: str | os.PathLike[str]) -> tuple[tuple[str, ...], NDArray[np.float64]]:
    """The points of a CSV file: a header ``x,y`` (ids ``0 .. N-1``) or ``id,x,y`` (ids
    unique, non-empty), then one finite point per row (m, the scenario's frame). Returns the
    ids and the points ``(N, 2)``; a :class:`~flypath.errors.ScenarioError` naming the file
    and row otherwise."""
    name = os.fspath(path)
    try:
        text = read_regular(path, "points").decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ScenarioError("points", name, "not UTF-8 text") from None
    rows = [r for r in csv.reader(io.StringIO(text)) if any(c.strip() for c in r)]
    if not rows:
        raise ScenarioError("points", name, "empty: expected a header x,y or id,x,y")
    head = [c.strip().lower() for c in rows[0]]
    if head not in (["x", "y"], ["id", "x", "y"]):
        raise ScenarioError("points", name, f"the header must be x,y or id,x,y, got "
                                            f"{','.join(rows[0])!r}")
    has_id = head[0] == "id"
    ids: list[str] = []
    pts: list[tuple[float, float]] = []
    for k, row in enumerate(rows[1:], start=2):
        if len(row) != len(head):
            raise ScenarioError("points", f"{name}:{k}", f"expected {len(head)} fields, got "
                                                       f"{len(row)}")
        try:
            x, y = float(row[-2]), float(row[-1])
        except ValueError:
            raise ScenarioError("points", f"{name}:{k}", f"not a number: {row[-2:]!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ScenarioError("points", f"{name}:{k}", "not a finite point")
        ident = row[0].strip() if has_id else str(len(ids))
        if not ident:
            raise ScenarioError("points", f"{name}:{k}", "empty id")
        ids.append(ident)
        pts.append((x, y))
    if not pts:
        raise ScenarioError("points", name, "no points after the header")
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise ScenarioError("points", name, f"id {dup!r} given twice")
    return tuple(ids), np.array(pts, dtype=float)
