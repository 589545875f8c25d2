r"""``flyable``: the near-shortest flyable route — visibility graph, then spiral corners.

Why this construction
    The shortest collision-free route among polygons is a polyline through obstacle vertices,
    found exactly by a visibility graph (Lozano-Pérez & Wesley 1979); sampling planners (RRT*,
    Informed RRT*) only approach it asymptotically. A polyline is not flyable, so every corner is
    replaced by the cubic Bézier spiral pair of Yang & Sukkarieh (T-RO 2010,
    :func:`flypath.geometry.corners.spiral_corner`): zero curvature where it meets the straight
    legs, ``kappa_max`` exactly at its apex, inside the triangle of its corner. Straight legs and
    spirals join with equal heading and zero curvature, so the route is G2, and the corner
    cutting makes it *shorter* than the polyline. Dubins-style routes (OMPL's Dubins RRT*) are
    length-optimal for bounded curvature but jump between curvature 0 and ``kappa_max`` at every
    arc; the spirals pay a little length for continuous curvature.

Steps
    1. Obstacles become polygons offset by the safety margin plus ``inflation`` (m), so that
       corners can be cut without touching them: rectangles grow on every side, circles become
       circumscribed ``sides``-gons, polygon footprints (any orientation, convex or not, with
       holes) are offset with straight walls and one bevel per corner (:data:`MITRE_LIMIT`);
       each contains the true offset. Inflation is capped per obstacle so that the start and
       goal stay outside.
    2. Visibility graph over start, goal and the polygon vertices, searched by A* over its
       bitangent edges (:func:`~flypath.spatial.visibility.shortest_polyline`, exact, memory
       linear in the vertices): the shortest polyline; from ``MESH_POLYGONS`` polygons or
       ``MESH_VERTICES`` vertices on, Polyanya on a navigation mesh
       (:class:`~flypath.spatial.navmesh.NavMesh`, the same lengths).
    3. Each interior vertex gets a spiral with the shortest legs that keep ``kappa <= kappa_max``
       (``d = c4 sin(beta) / (kappa_max cos^2 beta)``, a hair longer for rounding) and, with a
       curvature rate, the rate at the tightest turn's speed (the corners next to the start and
       goal: at the slowest speed, the vehicle being at rest there). Vertices exactly in line
       are dropped first. Where two corners do not fit on their common leg they are *merged*
       into one corner at the intersection of the outer legs (the turn is taken in one place).
    4. Every segment passes the **certified** check (collision with the true obstacles offset
       exactly by the margin, and the map; curvature over the whole segment). Each segment
       that fails names the obstacle it comes closest to; those obstacles' inflation grows
       (all of them in one round: doubled plus a quarter metre, or by as much as the route came
       into the obstacle's margin where that is more) and the polyline is searched again:
       only the stretches of it that the grown polygons block, each between two vertices of
       unblocked legs, in a box about it (*local repair*, :mod:`flypath.planners.stretch`;
       ``repair="global"``: from start to goal, where the search keeps a mesh on the last one
       with the grown polygons cut out). *Local* inflation: only the obstacles that
       need room get it; a footprint over :data:`LARGE_FOOTPRINT_M` across, such as a merged
       block of a grid map, or one held back by the start or goal beside it, gets a disc at
       the corner instead. A growth after which no polyline is left (it closed a street) is
       taken back and those obstacles are held where they were. The first
       :data:`FULL_SPEED_ROUNDS` rounds (fewer where nothing can grow any more) keep every
       corner's full-speed spirals; later ones may
       shorten a colliding corner's spirals, never below the length that keeps ``|dkappa/ds|``
       within ``sigma_max`` at the speed of the tightest turn (:data:`CORNER_SHARES`); only
       the last round may go below it (:data:`LAST_RESORT`: the route then reports its
       ``|dkappa/ds|`` and the speed profile slows that corner down).
    5. If no certified route comes out of ``max_repairs`` rounds, the planner falls back to
       ``g2-bezier-rrt`` (also certified); where that finds none, for a vehicle with a
       curvature rate, the rounds run once more with every corner sized for the slowest speed
       (:meth:`_Search.slowest_rounds`). It never returns an unchecked route.

Anytime
    With ``Budget(stop_at_first=False)`` (``flypath plan --time-budget S``) the first route is
    returned as found and then improved until the budget ends: each obstacle's extra inflation is
    halved in turn (tighter corners, shorter legs), and kept when the result is certified and
    shorter.

Headings
    With a start heading (re-planning in flight), the route leaves along it on a straight
    lead-in of 1, 2.5, 5 or 10 m, or as long as the legs of a 45, 90 or 135 degree corner where
    those are longer (the first that gives a certified route) and continues with the
    visibility route from the lead point, its first corner smoothed like any other: zero
    curvature and the given heading at the start. With a goal heading, or when no lead-in works,
    the planner delegates to ``g2-bezier-rrt`` (stated in ``stats["delegated"]``).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Literal

import numpy as np
import shapely
from numpy.typing import NDArray

from flypath.checking import OK, SegmentChecker, points_collide
from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.geometry.corners import (
    COLLINEAR_RAD,
    LEG_FLOOR_M,
    LEG_MARGIN,
    MIN_PIECE_M,
    TABLE_TOP,
    TurnJerk,
    deflection,
    deflections,
    prime_unit_sharpness,
    spiral_corners,
    spiral_min_leg,
)
from flypath.planners import stretch
from flypath.planners.base import (
    Budget,
    Capabilities,
    PlanResult,
    PlanStatus,
    Problem,
    Timing,
    check_choice,
    check_count,
    check_positive,
    empty_result,
    endpoint_status,
    normalize_rng,
    register_planner,
)
from flypath.planners.g2_bezier_rrt import G2BezierRRT
from flypath.planners.search import BudgetClock
from flypath.spatial import corridor as _corridor
from flypath.spatial.index import GridIndex
from flypath.spatial.meshcut import cut
from flypath.spatial.navmesh import MESH_POLYGONS, NavMesh, meshed
from flypath.spatial.visibility import Polygons, Polyline, shortest_polyline
from flypath.spatial.visibility import warm as warm_visibility
from flypath.world.obstacles import Circle, Polygon, Rect, World, polygon_geometries

Stuck = tuple[int, np.ndarray]
"""An obstacle (or bump) to give more room, and the point of the route where it is needed."""

__all__ = ["FlyableOptions", "Flyable", "certified_route"]

LEADS_M = (1.0, 2.5, 5.0, 10.0)
"""Straight lead-in lengths tried, shortest first, when a start heading is given; then those of
:data:`LEAD_TURNS_DEG` that are longer."""
LEAD_TURNS_DEG = (45.0, 90.0, 135.0)
"""Turns whose spiral legs (:func:`~flypath.geometry.corners.spiral_min_leg` at full speed) are
also tried as lead-ins where they are longer than :data:`LEADS_M`: the first corner of the
route after the lead-in fits on it (a vehicle with wide turns, a fixed-wing: 31.5 m radius,
legs of 50-225 m)."""


def lead_ins(kappa_max: float, turn: TurnJerk | None = None) -> list[float]:
    """The lead-in lengths (m) tried for a start heading, shortest first."""
    legs = {round(spiral_min_leg(math.radians(a), kappa_max, turn) * LEG_MARGIN, 3)
            for a in LEAD_TURNS_DEG}
    return list(LEADS_M) + sorted(x for x in legs if x > LEADS_M[-1])
MIN_INFLATION_M = 0.02
"""The anytime loop never takes an obstacle's extra inflation below this (legs that slide
along an obstacle would touch it)."""
CAPABILITIES = Capabilities(start_heading=True, goal_heading=True, start_curvature=True,
                            checks="exact", joints="g2", deterministic=True, complete=True,
                            curvature_rate=True)
"""Headings and a curved start are honoured by a lead-in or by ``g2-bezier-rrt``; ``complete``
on maps of rectangles and polygons without a margin, where the visibility graph is exact."""


SCENE_INFLATION_M = 0.3
"""``flyable``'s default extra inflation (m) on a map of fewer than
:data:`~flypath.spatial.navmesh.MESH_POLYGONS` obstacles (the paper's scenes: 1 m would make
their routes 0.4-1.5 % longer, for no time to gain)."""

CITY_INFLATION_M = 1.0
"""``flyable``'s default extra inflation (m) on a map of
:data:`~flypath.spatial.navmesh.MESH_POLYGONS` obstacles or more (a city): its repair rounds
grow fewer obstacles than from 0.3 m (every full-speed corner collides there, and each round's
new corners too), so its routes come about twice as fast and no longer
(``benchmarks/default_inflation.py``, docs/city-scale.md)."""


@dataclass(frozen=True)
class FlyableOptions:
    """Options of ``flyable``.

    Attributes
    ----------
    inflation : float or None
        Extra inflation (m) of every obstacle for the search, beyond the safety margin. None
        (the default): :data:`SCENE_INFLATION_M` on a map of fewer than
        :data:`~flypath.spatial.navmesh.MESH_POLYGONS` obstacles, :data:`CITY_INFLATION_M`
        from there on (:meth:`inflation_for`).
    sides : int
        Sides of the circumscribed polygons standing in for circles (>= 6).
    max_repairs : int
        Rounds of local inflation before falling back to ``g2-bezier-rrt`` (16: on 1 km
        generated cities, routes that need more than the 8 full-speed rounds take 10-14).
    tolerance : float
        Certified collision tolerance (m).
    backend : {"auto", "numba", "numpy"}
        Check implementation.
    repair : {"local", "global"}
        How a repair round finds its polyline: ``"local"`` re-searches only the stretches of
        the last one that the grown obstacles block (:mod:`flypath.planners.stretch`), keeping
        the rest; ``"global"`` searches from start to goal again (the shortest polyline of the
        round, at the cost of a whole search each round).
    tighten : bool
        Pull the certified route in towards the obstacles it wraps, where its corners keep
        more room than they need, and certify it again (every anytime trial too; false: the
        route as the repair rounds found it).
    corridor : float
        The half-width (m) of the corridor about the trip a first search on a mesh takes
        (:meth:`_Search.corridor_polyline`: twice as wide where the polyline comes close to
        its walls; the whole map where the corridor would cover much of it); 0: the whole
        map's mesh from the start.
    corners : {"fast", "short"}
        What the repair rounds give room for. ``"fast"`` (the default): full-speed corners
        first (:data:`FULL_SPEED_ROUNDS` rounds growing the obstacles they collide with,
        then shorter spirals, :data:`CORNER_SHARES`): the fastest flight. ``"short"``: the
        shortest route; every corner whose full-speed spirals collide shortens them from the
        first round on, down to the shortest legs the curvature limit allows
        (:data:`SHORT_CORNERS`, flown slowly), an obstacle grows only where even those
        collide, and the default inflation is :data:`SHORT_INFLATION_M`, so that the route
        may thread the passages between buildings that a faster corner has no room in (on
        generated 1 km cities the routes are 1.008 x the shortest polyline instead of 1.034,
        their trips 15 % slower; with ``repair="global"`` 1.007-1.011 on 1-8 km cities, at
        most 1.016: docs/city-scale.md).
    """

    inflation: float | None = None
    sides: int = 16
    max_repairs: int = 16
    tolerance: float = 1e-3
    backend: Literal["auto", "numba", "numpy"] = "auto"
    repair: Literal["local", "global"] = "local"
    tighten: bool = True
    corridor: float = _corridor.CORRIDOR_HALF_M
    corners: Literal["fast", "short"] = "fast"

    def __post_init__(self) -> None:
        if self.inflation is not None:
            check_positive("inflation", self.inflation, "m", allow_zero=True)
        check_count("sides", self.sides, 6, limit="sides")
        check_count("max_repairs", self.max_repairs, 0)
        check_positive("tolerance", self.tolerance, "m")
        check_choice("backend", self.backend, ("auto", "numba", "numpy"))
        check_choice("repair", self.repair, ("local", "global"))
        if not isinstance(self.tighten, bool):
            raise OptionError("tighten", self.tighten, "must be true or false")
        check_positive("corridor", self.corridor, "m", allow_zero=True)
        check_choice("corners", self.corners, ("fast", "short"))

    def inflation_for(self, n: int) -> float:
        """The extra inflation (m) of a map of ``n`` obstacles: ``inflation`` where given."""
        if self.inflation is not None:
            return float(self.inflation)
        if self.corners == "short":
            return SHORT_INFLATION_M
        return SCENE_INFLATION_M if n < MESH_POLYGONS else CITY_INFLATION_M

    def shares(self) -> tuple[int, tuple[tuple[float, str], ...]]:
        """The rounds that keep full-speed corners, and the (share, fit) of those after
        (:data:`FULL_SPEED_ROUNDS` and :data:`CORNER_SHARES`, or for ``corners="short"``
        none and :data:`SHORT_CORNERS`)."""
        return (0, SHORT_CORNERS) if self.corners == "short" else \
            (FULL_SPEED_ROUNDS, CORNER_SHARES)


MITRE_LIMIT = 1.0
"""Polygon footprints are offset for the search with straight walls exactly ``d`` out and each
convex corner cut by one bevel tangent to the rounded offset (a mitre limit of 1: the bevel is
``d`` from the corner): the offset contains the true one, with one or two vertices a corner
instead of an arc."""
LARGE_FOOTPRINT_M = 100.0
"""A footprint whose bounding box has a longer diagonal (a merged block of a grid map, a large
complex) is given room corner by corner: a repair adds a *bump* (a disc about the point of the
footprint nearest the failing corner or segment, grown like an obstacle) instead of growing
the whole footprint, which would close streets far from the corner."""

OFFSET_REACH = math.sqrt(2.0)
"""Every point of that offset is within ``OFFSET_REACH d`` of the footprint (a bevel's ends
are ``d / cos(turn / 4)`` from its corner, and a corner turns by less than 180 degrees)."""


@dataclass(frozen=True, eq=False)
class _Shapes:
    """The world's obstacles as arrays in their own order (``world.obstacles``): rectangles
    ``lo``/``hi`` and circles ``center``/``radius`` (NaN in the rows of the other kinds), and
    the polygon footprints (``poly``: their positions; ``geoms``: their shapely polygons), so
    that polygons, caps and distances for thousands of obstacles are vectorised. ``margin``:
    the world's safety margin, which every search polygon includes."""

    is_rect: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    center: np.ndarray
    radius: np.ndarray
    poly: np.ndarray
    geoms: np.ndarray
    convex: np.ndarray
    margin: float

    @classmethod
    def of(cls, world: World) -> _Shapes:
        """The world's obstacles, from its own arrays (its rectangles' corners and circles'
        centres and radii are kept in obstacle order)."""
        obs = world.obstacles
        n = len(obs)
        is_rect = np.fromiter((isinstance(o, Rect) for o in obs), dtype=bool, count=n)
        is_circle = np.fromiter((isinstance(o, Circle) for o in obs), dtype=bool, count=n)
        lo = np.full((n, 2), np.nan)
        hi = np.full((n, 2), np.nan)
        center = np.full((n, 2), np.nan)
        radius = np.full(n, np.nan)
        lo[is_rect], hi[is_rect] = world.rect_min, world.rect_max
        center[is_circle], radius[is_circle] = world.circle_center, world.circle_radius
        polys = np.flatnonzero(~is_rect & ~is_circle)
        footprints = [obs[i] for i in polys.tolist()]
        geoms = polygon_geometries(footprints)  # type: ignore[arg-type]
        convex = np.ones(n, dtype=bool)
        convex[polys] = [f.convex for f in footprints]  # type: ignore[union-attr]
        return cls(is_rect, lo, hi, center, radius, polys.astype(np.int64), geoms, convex,
                   world.margin)

    def with_bumps(self, centres: np.ndarray) -> _Shapes:
        """These shapes and discs of radius 0 at ``centres`` ``(b, 2)`` (appended after the
        obstacles: their search polygons are discs of the margin plus their inflation)."""
        b = centres.shape[0]
        nan2 = np.full((b, 2), np.nan)
        return _Shapes(np.r_[self.is_rect, np.zeros(b, dtype=bool)], np.r_[self.lo, nan2],
                       np.r_[self.hi, nan2], np.r_[self.center, centres],
                       np.r_[self.radius, np.zeros(b)], self.poly, self.geoms,
                       np.r_[self.convex, np.ones(b, dtype=bool)], self.margin)

    @functools.cached_property
    def is_poly(self) -> np.ndarray:
        out = np.zeros(self.is_rect.shape[0], dtype=bool)
        out[self.poly] = True
        return out

    @functools.cached_property
    def poly_boxes(self) -> np.ndarray:
        """The polygon footprints' boxes ``(len(poly), 4)``, in ``poly`` order."""
        return shapely.bounds(self.geoms).reshape(-1, 4)

    @functools.cached_property
    def poly_pos(self) -> np.ndarray:
        """Per shape, its polygon's index into ``geoms`` (-1 for the other kinds)."""
        out = np.full(self.is_rect.shape[0], -1, dtype=np.int64)
        out[self.poly] = np.arange(self.poly.shape[0])
        return out

    def distances(self, pts: np.ndarray, idx: np.ndarray | None = None) -> np.ndarray:
        """Distance ``(k, n)`` from each point ``(k, 2)`` to each obstacle (0 inside a
        rectangle or a polygon, negative inside a circle); with ``idx``, ``(k, len(idx))`` to
        those obstacles only."""
        if idx is None:
            idx = np.arange(self.is_rect.shape[0])
        return self.pair_distances(np.broadcast_to(pts, (idx.shape[0], *pts.shape)), idx).T

    def nearest(self, pts: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """The point ``(k, 2)`` of obstacle ``idx[i]`` nearest ``pts[i]`` (points outside it)."""
        out = np.clip(pts, self.lo[idx], self.hi[idx])
        pos = self.poly_pos[idx]
        disc = ~self.is_rect[idx] & (pos < 0)
        if disc.any():
            c = self.center[idx[disc]]
            d = pts[disc] - c
            r = np.hypot(d[:, 0], d[:, 1])
            out[disc] = c + d * (self.radius[idx[disc]] / np.maximum(r, 1e-300))[:, None]
        mine = np.flatnonzero(pos >= 0)
        if mine.shape[0]:
            lines = shapely.shortest_line(self.geoms[pos[mine]], shapely.points(pts[mine]))
            out[mine] = shapely.get_coordinates(lines).reshape(-1, 2, 2)[:, 0]
        return out

    def pair_distances(self, p: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Distance ``(P, k)`` from the points ``p[i]`` (``(P, k, 2)``) to obstacle ``idx[i]``
        (as :meth:`distances`)."""
        gap = np.maximum(np.maximum(self.lo[idx][:, None] - p, p - self.hi[idx][:, None]), 0.0)
        out = np.where(self.is_rect[idx][:, None], np.hypot(gap[..., 0], gap[..., 1]),
                       np.hypot(*(p - self.center[idx][:, None]).transpose(2, 0, 1))
                       - self.radius[idx][:, None])
        pos = self.poly_pos[idx]
        mine = np.flatnonzero(pos >= 0)
        if mine.shape[0]:
            out[mine] = shapely.distance(shapely.points(p[mine]), self.geoms[pos[mine]][:, None])
        return out


def _caps(shapes: _Shapes, points: list[np.ndarray], sides: int) -> np.ndarray:
    """Per obstacle, the largest extra inflation (beyond the margin; negative where the margin
    alone would take a point in) that keeps every point outside its search polygon."""
    p = np.asarray(points, dtype=float)[:, None, :]  # (k, 1, 2)
    m = shapes.margin
    sec = 1.0 / math.cos(math.pi / sides)
    rect_c = np.maximum(np.maximum(shapes.lo - m - p, p - shapes.hi - m)[..., 0],
                        np.maximum(shapes.lo - m - p, p - shapes.hi - m)[..., 1])
    circ_c = np.hypot(*(p - shapes.center).transpose(2, 0, 1)) / sec - shapes.radius - m
    c = 0.9 * np.where(shapes.is_rect, rect_c, circ_c)  # (k, n)
    if shapes.poly.shape[0]:
        # a polygon's distance is at least its box's: measured exactly only where that cap
        # could come under EXACT_CAP_M (a city's far polygons keep their box's, smaller, cap)
        box = shapes.poly_boxes
        gap = np.maximum(np.maximum(box[None, :, :2] - p, p - box[None, :, 2:]), 0.0)
        c_poly = 0.9 * np.hypot(gap[..., 0], gap[..., 1]) / OFFSET_REACH - m  # (k, P)
        near = np.flatnonzero(c_poly.min(axis=0) < EXACT_CAP_M)
        if near.shape[0]:
            d = shapes.distances(np.asarray(points, dtype=float), shapes.poly[near])
            c_poly[:, near] = 0.9 * d / OFFSET_REACH - m
        c[:, shapes.poly] = c_poly
    return np.maximum(np.min(c, axis=0, initial=np.inf), -m)


EXACT_CAP_M = 50.0
""":func:`_caps` measures a polygon footprint's cap exactly where its box's would come under
this (m); beyond, the box's (a lower bound: still keeps the points out) stands, as no repair
round grows an obstacle so far."""


def _packed(shapes: _Shapes, d: np.ndarray, sides: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rectangles grown by ``d`` (m, per obstacle) on every side and circles as circumscribed
    ``sides``-gons of radius ``radius + d`` (as :func:`flypath.geometry.polygons.
    circle_polygon`), packed: vertices ``(n, M, 2)``, counts ``(n,)`` (0 for polygon
    footprints), boxes ``(n, 4)``."""
    n = shapes.is_rect.shape[0]
    m = sides if (~shapes.is_rect).any() else 4
    packed = np.zeros((n, max(m, 4), 2))
    dd = d[:, None]
    x0, y0 = (shapes.lo - dd).T
    x1, y1 = (shapes.hi + dd).T
    corners = np.stack([np.column_stack([x0, y0]), np.column_stack([x1, y0]),
                        np.column_stack([x1, y1]), np.column_stack([x0, y1])], axis=1)
    r = (shapes.radius + d) / math.cos(math.pi / sides)
    a = 2.0 * math.pi * np.arange(sides) / sides
    ring = shapes.center[:, None, :] + r[:, None, None] * np.column_stack(
        [np.cos(a), np.sin(a)])[None]
    rect = shapes.is_rect
    circle = ~rect & ~shapes.is_poly
    packed[rect, :4] = corners[rect]
    if circle.any():
        packed[circle, :sides] = ring[circle]
    counts = np.where(rect, 4, np.where(circle, sides, 0)).astype(np.int64)
    boxes = np.where(rect[:, None], np.column_stack([x0, y0, x1, y1]),
                     np.column_stack([shapes.center - r[:, None], shapes.center + r[:, None]]))
    return packed, counts, boxes


def _polygons(shapes: _Shapes, infl: np.ndarray, sides: int) -> Polygons:
    """The search polygons: every obstacle offset by the margin plus its extra inflation
    ``infl``, in obstacle order (rectangles and circles as :func:`_packed`; polygon footprints
    offset with bevelled corners, :data:`MITRE_LIMIT`, holes shrunk)."""
    d = shapes.margin + infl
    packed, counts, boxes = _packed(shapes, d, sides)
    if not shapes.poly.shape[0]:
        return Polygons.packed(packed, counts, boxes)
    dp = d[shapes.poly]
    grown = shapely.buffer(shapes.geoms, dp, join_style="mitre", mitre_limit=MITRE_LIMIT)
    grown = np.where(dp > 0, grown, shapes.geoms)
    grown = shapely.orient_polygons(grown, exterior_cw=False)
    rings, ring_geom = shapely.get_rings(grown, return_index=True)
    coords, vert_ring = shapely.get_coordinates(rings, return_index=True)
    closing = np.r_[vert_ring[1:] != vert_ring[:-1], True]  # each ring's repeated first point
    coords, vert_ring = coords[~closing], vert_ring[~closing]
    rank = np.arange(ring_geom.shape[0]) - np.searchsorted(ring_geom, ring_geom)
    # rings of both sources, sorted by obstacle (a polygon's exterior first)
    other = np.flatnonzero(counts > 0)
    ring_obs = np.concatenate([other, shapes.poly[ring_geom]])
    ring_rank = np.concatenate([np.zeros(other.shape[0], dtype=np.int64), rank])
    sizes = np.concatenate([counts[other], np.bincount(vert_ring, minlength=rings.shape[0])])
    valid = np.arange(packed.shape[1])[None, :] < counts[:, None]
    verts = np.vstack([packed[valid], coords])
    old_start = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    order = np.lexsort((ring_rank, ring_obs))
    sizes_o = sizes[order]
    new_start = np.concatenate([[0], np.cumsum(sizes_o)])
    gather = np.repeat(old_start[order] - new_start[:-1], sizes_o) + np.arange(new_start[-1])
    poly_ring = np.concatenate([[0], np.cumsum(np.bincount(ring_obs, minlength=d.shape[0]))])
    boxes = boxes.copy()
    boxes[shapes.poly] = shapely.bounds(grown)
    return Polygons(np.ascontiguousarray(verts[gather]), new_start.astype(np.int64),
                    poly_ring.astype(np.int64), np.ascontiguousarray(shapes.convex),
                    np.ascontiguousarray(boxes))


def _merge_corners(pts: list[np.ndarray], owners: list[int], kappa_max: float,
                   turn: TurnJerk | None = None, fit: str = "slowest",
                   memo: dict[Any, Any] | None = None,
                   slow_ends: tuple[bool, bool] = (False, False)
                   ) -> tuple[list[np.ndarray], list[int], list[float], list[float]] | list[Stuck]:
    """Legs per corner; merge neighbouring corners that do not fit on their common leg.
    Returns (vertices, owners, legs, base) with legs[k] for interior vertex k+1 (grown towards
    the full-speed legs of ``turn`` where there is room) and ``base`` the legs without that
    growth, or, where two corners neither fit nor merge, the obstacles at them and the corners
    (to be given more room): every such place along the route, so that one repair round
    gives them all room (a long city route can have many). Corners must fit with their legs
    for the ``fit`` speed (:func:`~flypath.geometry.corners.spiral_min_leg`); with
    ``slow_ends``, the corner next to the start (first) or the goal (second) fits at the
    slowest speed instead (the vehicle is at rest there: it takes off from the start and stops
    at the goal, and the speed profile slows down for that corner where it has to; its legs
    still grow towards the full-speed ones where there is room). ``memo``: the legs found
    before, by the corner's three vertices and its fit (the same vehicle)."""
    no_room: list[Stuck] = []
    failed = False
    pts, owners = _drop_straight(pts, owners)
    # per vertex, the obstacles' corners it stands for (all those of a merged corner)
    origin = [[(o, p)] if o >= 0 else [] for o, p in zip(owners, pts, strict=True)]

    def corner(k: int) -> tuple[float, float]:
        """Interior vertex ``k``'s shortest legs and those for full speed (``turn``)."""
        slow = (k == 1 and slow_ends[0]) or (k == len(pts) - 2 and slow_ends[1])
        return _corner_legs(pts[k - 1], pts[k], pts[k + 1], kappa_max, turn,
                            "slowest" if slow else fit, memo)

    if turn is not None and len(pts) > 2:
        # the corners sharper than the curvature-rate table (rare), measured at once: found
        # roughly in one pass, their angles then as corner() will take them
        prime_unit_sharpness([deflection(pts[k], pts[k + 1], pts[k + 2]) for k in
                              np.flatnonzero(deflections(pts) > TABLE_TOP - 1e-6).tolist()])
    both = [corner(k) for k in range(1, len(pts) - 1)]
    legs = [a for a, _ in both]  # legs[k - 1]: interior vertex k's
    want = [b for _, b in both]
    first = 0  # legs before this one fit or cannot be merged (merges only change later ones)
    scan = 0  # legs before this one are known to fit (or to have no room)
    span = _leg_lengths(pts)
    while True:
        n = len(pts)
        bad = -1
        for k in range(max(first, scan), n - 1):  # leg from vertex k to k + 1
            need = (legs[k - 1] if k >= 1 else 0.0) + (legs[k] if k < n - 2 else 0.0)
            if need > span[k]:
                bad = k
                break
        if bad < 0:
            return no_room if failed else \
                (pts, owners, _widen(pts, legs, want), _widen(pts, legs, legs))
        x = _merged(pts, bad)
        if x is None:
            # a corner next to the start or goal, or an S-bend: the obstacles get room
            failed = True
            no_room += origin[bad] + origin[bad + 1]
            first = bad + 1
            continue
        pts = pts[:bad] + [x] + pts[bad + 2 :]
        owners = owners[:bad] + [-2] + owners[bad + 2 :]
        origin = origin[:bad] + [origin[bad] + origin[bad + 1]] + origin[bad + 2 :]
        span[bad - 1: bad + 2] = _leg_lengths(pts[bad - 1: bad + 2])
        # vertices bad and bad + 1 are one now; it and its neighbours turn by other angles,
        # and only the legs touching them can stop fitting (those before were checked)
        legs[bad - 1: bad + 1] = [0.0]
        want[bad - 1: bad + 1] = [0.0]
        for v in (bad - 1, bad, bad + 1):
            if 1 <= v <= len(pts) - 2:
                legs[v - 1], want[v - 1] = corner(v)
        scan = bad - 2


def _corner_legs(a: np.ndarray, v: np.ndarray, b: np.ndarray, kappa_max: float,
                 turn: TurnJerk | None, fit: str, memo: dict[Any, Any] | None
                 ) -> tuple[float, float]:
    """The corner at ``v`` (from ``a``, on to ``b``): its shortest legs for the ``fit`` speed
    and its legs for full speed (:func:`~flypath.geometry.corners.spiral_min_leg`), or zeros
    for no turn; ``memo``: those found before, by the three vertices and ``fit``."""
    key = (a.tobytes(), v.tobytes(), b.tobytes(), fit)
    if memo is not None and key in memo:
        return memo[key]  # type: ignore[no-any-return]
    g = deflection(a, v, b)
    out = (0.0, 0.0) if g < COLLINEAR_RAD else (
        spiral_min_leg(g, kappa_max, turn, speed=fit) * LEG_MARGIN,
        spiral_min_leg(g, kappa_max, turn) * LEG_MARGIN)
    if memo is not None:
        memo[key] = out
    return out


def _drop_straight(pts: list[np.ndarray], owners: list[int]
                   ) -> tuple[list[np.ndarray], list[int]]:
    """The polyline without its interior vertices that turn by less than
    :data:`~flypath.geometry.corners.COLLINEAR_RAD` (the same line). A shortest polyline
    touches every vertex lying on it: the offset steps of a raster map's staircase outline
    line up, and such a vertex beside a real corner would stop the corner merging with its
    neighbour (no intersection of the outer legs), leaving it no room."""
    if len(pts) < 3:
        return pts, owners
    keep = np.r_[True, deflections(pts) >= COLLINEAR_RAD, True]
    if keep.all():
        return pts, owners
    idx = np.flatnonzero(keep).tolist()
    return [pts[k] for k in idx], [owners[k] for k in idx]


def _leg_lengths(pts: list[np.ndarray]) -> list[float]:
    """The lengths of the polyline's legs (m), leg ``k`` from vertex ``k`` to ``k + 1``."""
    if len(pts) < 2:
        return []
    d = np.diff(np.asarray(pts), axis=0)
    return np.hypot(d[:, 0], d[:, 1]).tolist()  # type: ignore[no-any-return]


def _merged(pts: list[np.ndarray], bad: int) -> np.ndarray | None:
    """Where corners ``bad`` and ``bad + 1`` merge: the intersection of the outer legs, beyond
    the first corner and before the second; None where there is none (a corner next to the
    start or goal, parallel outer legs, an S-bend)."""
    if bad == 0 or bad == len(pts) - 2:
        return None
    a0, a1 = pts[bad - 1], pts[bad]
    b0, b1 = pts[bad + 1], pts[bad + 2]
    da = a1 - a0
    db = b1 - b0
    det = da[0] * db[1] - da[1] * db[0]
    if abs(det) < 1e-12:
        return None
    r = b0 - a0
    s = (r[0] * db[1] - r[1] * db[0]) / det
    t = (r[0] * da[1] - r[1] * da[0]) / det
    if s <= 1.0 or t >= 0.0:  # intersection not beyond a1 and before b0
        return None
    return a0 + s * da


def _widen(pts: list[np.ndarray], legs: list[float], want: list[float]) -> list[float]:
    """Grow each corner's legs towards ``want`` (the legs it can be flown at full speed with)
    and at least :data:`LEG_FLOOR_M`, within the room its neighbours leave (greedy, in order,
    so the result always fits; straight pieces stay >= MIN_PIECE_M)."""
    out = list(legs)
    n = len(pts)
    span = _leg_lengths(pts)
    for k in range(1, n - 1):
        d = out[k - 1]
        target = max(LEG_FLOOR_M, want[k - 1])
        if d == 0.0 or d >= target:
            continue
        len_in, len_out = span[k - 1], span[k]
        used_in = out[k - 2] if k >= 2 else 0.0
        used_out = out[k] if k <= n - 3 else 0.0
        room = min(len_in - used_in, len_out - used_out) - MIN_PIECE_M
        out[k - 1] = max(d, min(target, room))
    return _absorb_slivers(pts, out)


def _absorb_slivers(pts: list[np.ndarray], legs: list[float]) -> list[float]:
    """Grow a corner's legs over a straight piece shorter than :data:`MIN_PIECE_M` beside it,
    where its other side has the room: a sliver of a straight segment (0.2 mm after a 1 m
    lead-in, say) carries no route but its curvature, computed from control points a fraction
    of a millimetre apart at coordinates of tens of metres, is rounding noise (1e-7 1/m), a
    false curvature jump at its joints."""
    out = list(legs)
    n = len(pts)
    span = _leg_lengths(pts)

    def piece(k: int) -> float:  # straight length left on the leg from vertex k to k + 1
        used = (out[k - 1] if k >= 1 else 0.0) + (out[k] if k <= n - 3 else 0.0)
        return span[k] - used

    for k in range(n - 1):
        r = piece(k)
        if not 0.0 < r < MIN_PIECE_M:
            continue
        for c, other in ((k + 1, k + 1), (k, k - 1)):  # corner at vertex c, its other leg
            if 1 <= c <= n - 2 and out[c - 1] > 0.0 and 0 <= other <= n - 2:
                rest = piece(other)
                if rest - r >= MIN_PIECE_M or abs(rest - r) < 1e-12:
                    out[c - 1] += r
                    break
    return out


def _smooth(pts: list[np.ndarray], legs: list[float], memo: dict[Any, Any] | None = None
            ) -> tuple[np.ndarray, list[int]]:
    """Straight legs and spiral corners along the polyline, as cubic segments, and for each
    segment the corner it belongs to (index into ``legs``; -1 for a straight piece).
    ``memo``: the spiral corners made before, by their three vertices and legs (a repair round
    changes a few corners of a long route)."""
    n = len(pts)
    corners: list[np.ndarray | None] = [None] * max(n - 2, 0)
    missing: list[tuple[int, Any]] = []
    for k in range(1, n - 1):
        d = legs[k - 1]
        if d == 0.0:
            continue
        key = (pts[k - 1].tobytes(), pts[k].tobytes(), pts[k + 1].tobytes(), d)
        corners[k - 1] = None if memo is None else memo.get(key)
        if corners[k - 1] is None:
            missing.append((k, key))
    if missing:  # the corners not made before, all at once
        ks = np.array([k for k, _ in missing])
        p = np.asarray(pts)
        made = spiral_corners(p[ks - 1], p[ks], p[ks + 1], np.array([legs[k - 1] for k in ks]))
        for (k, key), c in zip(missing, made, strict=True):
            corners[k - 1] = c
            if memo is not None:
                memo[key] = c
    parts: list[np.ndarray | int] = []  # corners, and straight pieces by their number
    ends: list[tuple[np.ndarray, np.ndarray]] = []
    owner: list[int] = []
    cur = pts[0]
    for k in range(1, n):
        c = corners[k - 1] if k < n - 1 else None
        nxt = c[0, 0] if c is not None else pts[k]
        if math.hypot(nxt[0] - cur[0], nxt[1] - cur[1]) > 1e-9:
            parts.append(len(ends))
            ends.append((cur, nxt))
            owner.append(-1)
        if c is not None:
            parts.append(c)
            owner += [k - 1] * c.shape[0]
            cur = c[-1, 3]
        else:
            cur = nxt
    straight = bezier.straight(np.array([a for a, _ in ends]).reshape(-1, 2),
                               np.array([b for _, b in ends]).reshape(-1, 2))
    segs = np.concatenate([straight[p][None] if isinstance(p, int) else p for p in parts])
    # where no straight piece fits between two corners (or a corner and the goal), their
    # ends may be rounded apart by an ulp: each segment starts where the one before ends
    segs[1:, 0] = segs[:-1, 3]
    segs[-1, 3] = pts[-1]
    return segs, owner


TIGHTEN_GAP_M = 0.05
"""What a tightened corner's curve keeps clear of the margin (m; :meth:`_Search.tighten`)."""
TIGHTEN_STEP_M = 0.01
"""Tightening moves only the vertices that can come at least this much closer (m)."""
TIGHTEN_TRIES = 8
"""Smoothings of a tightened route at most (the vertices about what failed step back between
them). A second round (the clearances measured again on the tightened route) took generated
1 km cities' routes 0.04 % shorter (seeds 0-5), for 70 % more smoothings: not done."""
TIGHTEN_SAMPLES = 9
"""Points per segment a corner's clearance and curvature are measured at
(:meth:`_Search._near`)."""
TIGHTEN_SHARPER = 1.0
"""A tightened corner may turn at most this much sharper (its largest curvature) than before
(1.02 let a real street map's route fly 0.07 s slower, 1 km cities' routes 0.1 % shorter)."""

GROWTH_STEP_M = 0.25
"""A repair round grows an obstacle's extra inflation to twice what it was plus this (m), or by
the depth the route came into its margin plus this where that is more (:meth:`_Search._wanted`:
on generated 1 km cities, seeds 0-4, 7-14 rounds where doubling alone took 10-14, lengths
within 0.5 % of doubling's; on the bundled scenes the same or fewer rounds)."""
SWEEP_NODES = 50_000
"""A repair round sweeps the goal's distances over the mesh (a landmark for the later rounds,
:meth:`_Search.mesh`) where the first search expanded at least this many nodes. A sweep costs
2-4 such searches; on generated cities the first search expands ~27 000 nodes at 2 km (the
sweep then saves about what it costs) and ~170 000 at 4 km (the rounds after it expand
14 000-55 000 instead)."""

FULL_SPEED_ROUNDS = 8
"""Repair rounds that keep every corner's full-speed spirals (growing obstacles instead);
later rounds may shorten the spirals of a corner that collides (:data:`CORNER_SHARES`)."""
CORNER_SHARES: tuple[tuple[float, str], ...] = ((0.5, "turn"), (0.25, "turn"), (0.0, "turn"))
"""The rounds after :data:`FULL_SPEED_ROUNDS`, one entry each (the last repeats): a corner
whose full-speed spirals collide may shorten them down to this share of the way from its
shortest legs to its full-speed ones, the shortest legs being those for the ``fit`` speed
(:func:`~flypath.geometry.corners.spiral_min_leg`). ``"turn"`` keeps every corner's
``|dkappa/ds|`` within ``Problem.sigma_max`` (the rate flown at the speed of the tightest
turn); only the last resort, ``"slowest"``, may exceed it (the speed profile then slows the
corner down to keep the jerk bounded, and the route reports its ``|dkappa/ds|``): that is
:data:`LAST_RESORT`, the last repair round only."""
LAST_RESORT = (0.0, "slowest")
"""The last repair round's (share, fit), where ``max_repairs >= FULL_SPEED_ROUNDS``."""
SHORT_CORNERS: tuple[tuple[float, str], ...] = (LAST_RESORT,)
"""``corners="short"``: every round's (share, fit), the shortest legs the curvature limit
allows (the last resort's, from the first round on)."""
SHORT_INFLATION_M = 0.0
"""``corners="short"``'s default extra inflation (m): none, every passage between buildings
wider than its margins open to the first search (on generated 1 km cities, seeds 0-9, the
routes are 1.008 x the shortest polyline, 1.010 from 0.1 m; 1.013 from 0.3 m on seeds 0-3;
1.034 with the default corners)."""


def _mixed(pts: list[np.ndarray], full: list[float], base: list[float], share: list[float]
           ) -> list[float] | None:
    """Per corner ``base + share (full - base)``, or None where that leaves a straight sliver
    shorter than MIN_PIECE_M between two corners."""
    legs = [b + f * (a - b) for a, b, f in zip(full, base, share, strict=True)]
    span = _leg_lengths(pts)
    for k in range(len(pts) - 1):
        used = (legs[k - 1] if k >= 1 else 0.0) + (legs[k] if k < len(legs) else 0.0)
        gap = span[k] - used
        if 1e-12 < gap < MIN_PIECE_M or gap < -1e-12:
            return None
    return legs


def _grown(infl: np.ndarray, base_m: float, caps: np.ndarray) -> dict[int, float]:
    """The obstacles whose inflation differs from the rounds' first, ``base_m`` (index: m),
    for the stats."""
    base = np.minimum(base_m, caps)
    return {int(i): float(infl[i]) for i in np.flatnonzero(infl != base)}


CLOSEST_SLACK_M = 1e-6
"""Obstacles whose box is within this of the nearest one's distance are measured exactly too
(:func:`_closest_obstacle`): rounding in the box bounds never leaves one out."""


def _shape_boxes(shapes: _Shapes) -> NDArray[np.float64]:
    """Each shape's box ``(n, 4)``: a rectangle's own, a circle's (or bump's) about its
    centre, a polygon's bounds."""
    boxes = np.where(shapes.is_rect[:, None], np.column_stack([shapes.lo, shapes.hi]),
                     np.column_stack([shapes.center - shapes.radius[:, None],
                                      shapes.center + shapes.radius[:, None]]))
    if shapes.poly.shape[0]:
        boxes[shapes.poly] = shapes.poly_boxes
    return boxes


def _subset(shapes: _Shapes, idx: NDArray[np.int64]) -> _Shapes:
    """The shapes ``idx`` (increasing) as a ``_Shapes`` of their own, in that order."""
    pos = shapes.poly_pos[idx]
    mine = pos >= 0
    return _Shapes(shapes.is_rect[idx], shapes.lo[idx], shapes.hi[idx], shapes.center[idx],
                   shapes.radius[idx], np.flatnonzero(mine).astype(np.int64),
                   shapes.geoms[pos[mine]], shapes.convex[idx], shapes.margin)


CLOSEST_REACH_M = 1.0
""":meth:`_Search.closest` first looks among the shapes whose box is within the margin plus
this (m) of a failing segment (a collision is within the margin of an obstacle), through a
grid of the shapes' boxes; only where none is that near, among all."""
CLOSEST_SAMPLES = np.linspace(0.0, 1.0, 65)
"""The parameters at which a failing segment is measured against the obstacles."""
_CLOSEST_B = bezier.bernstein_matrix(CLOSEST_SAMPLES)
CLOSEST_ALL = 32
"""Among this many shapes or fewer, :func:`_closest_obstacle` measures every one (no box
bound first)."""


def _closest_near(shapes: _Shapes, segs: np.ndarray, grid: GridIndex, n: int, reach: float
                  ) -> tuple[NDArray[np.int64], np.ndarray, np.ndarray]:
    """For each segment ``(F, 4, 2)``: among the obstacles whose box (in ``grid``, of the
    first ``n`` shapes) meets its control points' box grown by ``reach`` and every bump, the
    one it comes closest to, the sample nearest it and the distance (``inf`` with none). Every
    shape within ``reach`` of the segment is among them, so where the distance is at most
    ``reach`` it is :func:`_closest_obstacle`'s answer (ties to the lowest index), all
    segments' distances in one pass."""
    f_n = segs.shape[0]
    pts = np.einsum("kj,fjd->fkd", _CLOSEST_B, segs)  # (F, K, 2)
    lo = segs.min(axis=1) - reach
    hi = segs.max(axis=1) + reach
    bumps = np.arange(n, shapes.is_rect.shape[0])
    cands = [np.r_[grid.query_box(lo[f, 0], lo[f, 1], hi[f, 0], hi[f, 1]), bumps]
             for f in range(f_n)]
    counts = np.array([c.shape[0] for c in cands], dtype=np.int64)
    idx = np.full(f_n, -1, dtype=np.int64)
    dist = np.full(f_n, math.inf)
    at = pts[:, 0].copy()
    if not counts.sum():
        return idx, at, dist
    pf = np.repeat(np.arange(f_n), counts)  # pair -> segment
    pj = np.concatenate(cands).astype(np.int64)  # pair -> shape (increasing per segment)
    d = shapes.pair_distances(pts[pf], pj)  # (P, K)
    per = d.min(axis=1)  # (P,)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    has = counts > 0
    best = np.full(f_n, math.inf)
    best[has] = np.minimum.reduceat(per, start[has])
    for f in np.flatnonzero(has):
        r = start[f] + int(np.argmax(per[start[f]: start[f] + counts[f]] == best[f]))
        idx[f], dist[f] = pj[r], per[r]
        at[f] = pts[f, int(np.argmin(d[r]))]
    return idx, at, dist


def _closest_obstacle(shapes: _Shapes, seg: np.ndarray,
                      boxes: NDArray[np.float64] | None = None,
                      among: NDArray[np.int64] | None = None) -> tuple[int, np.ndarray, float]:
    """The obstacle (or bump) ``seg`` comes closest to, the sample of ``seg`` nearest it and
    its distance (-1 with no obstacles), with exact distances only to the shapes whose box is
    no farther than the nearest one's distance (a lower bound: a circle's distance is at least
    its box's less its radius): the same obstacle and point as the distances to all of them
    (ties go to the lowest index either way). ``boxes``: :func:`_shape_boxes` of ``shapes``, if
    kept; ``among``: only these shapes (increasing)."""
    pts = _CLOSEST_B @ seg
    if among is None:
        among = np.arange(shapes.is_rect.shape[0])
    if among.shape[0] == 0:
        return -1, pts[0], math.inf
    cand = among
    if among.shape[0] > CLOSEST_ALL:
        boxes = (_shape_boxes(shapes) if boxes is None else boxes)[among]
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        gap = np.maximum(np.maximum(boxes[:, :2] - hi, lo - boxes[:, 2:]), 0.0)
        lb = np.hypot(gap[:, 0], gap[:, 1])
        circle = ~shapes.is_rect[among] & ~shapes.is_poly[among]
        lb[circle] -= shapes.radius[among][circle]
        first = int(np.argmin(lb))
        ub = float(shapes.distances(pts, among[[first]]).min())
        # a bound a few ulps off (a bump's box is its centre) must not drop a tie: the slack
        # only adds candidates, and the minimum over more of them is the same
        cand = among[np.union1d(np.flatnonzero(lb <= ub + CLOSEST_SLACK_M), [first])]
    d = shapes.distances(pts, cand)
    per = d.min(axis=0)
    k = int(np.argmin(per))
    return int(cand[k]), pts[int(np.argmin(d[:, k]))], float(per[k])




@dataclass(eq=False)
class _Search:
    """One search from ``problem.start`` (with ``prefix``: the route starts there with a
    straight lead to it): the shapes, each obstacle's cap on inflation, the certified check,
    the clock (a visibility search and its certification is one iteration), counts and times.
    """

    problem: Problem
    opts: FlyableOptions
    clock: BudgetClock
    prefix: np.ndarray | None
    kernel: Any
    kargs: tuple[Any, ...]
    shapes: _Shapes = field(init=False)
    caps: np.ndarray = field(init=False)
    """Per obstacle, then per bump: the largest extra inflation (m)."""
    n: int = field(init=False)
    """Obstacles; bumps are numbered from ``n`` on."""
    search_shapes: _Shapes = field(init=False)
    """The obstacles and the bumps, searched around."""
    bumps: np.ndarray = field(init=False)
    large: np.ndarray = field(init=False)
    """Per obstacle: a footprint given room by bumps (:data:`LARGE_FOOTPRINT_M`)."""
    boxes: np.ndarray | None = field(default=None, init=False)
    """The search shapes' boxes (:func:`_shape_boxes`), once asked for."""
    meshes: list[tuple[NavMesh, np.ndarray, int]] = field(default_factory=list, init=False)
    """The first mesh this search built (or was given) and the last one it searched, each
    with the inflation and sides it is of (:meth:`mesh`)."""
    swept: bool = field(default=False, init=False)
    """Whether the meshes carry the goal's distances (a landmark at the goal, :meth:`mesh`)."""
    first_expanded: int = field(default=0, init=False)
    """The search nodes the first mesh search expanded."""
    bounds: tuple[np.ndarray, tuple[np.ndarray, np.ndarray]] | None = field(default=None,
                                                                             init=False)
    """The landmarks the goal's landmark bounds were found for, and those bounds."""
    near: GridIndex | None = field(default=None, init=False)
    """A grid of the obstacles' boxes (:meth:`closest`), once asked for."""
    on_mesh: bool | None = field(default=None, init=False)
    """Whether the whole-route searches use a mesh (:meth:`uses_mesh`), once decided."""
    localised: bool = field(default=False, init=False)
    """Whether a round's polyline came from local repair."""
    whole: bool = field(default=False, init=False)
    """Whether the rounds search the whole route (after local repair gave no route)."""
    ring: np.ndarray | None = field(default=None, init=False)
    """The corridor the meshes are of (:meth:`corridor_polyline`); None: the whole map's."""
    ring_half: float = field(default=0.0, init=False)
    """That corridor's half-width (m; 0 for none)."""
    corridor: bool = field(default=True, init=False)
    """Whether a first search may take a corridor (:meth:`corridor_polyline`)."""
    base: float = field(default=0.0, init=False)
    """The extra inflation the rounds start from (:meth:`repair`)."""
    slowest: bool = field(default=False, init=False)
    """Whether every round sizes the corners for the slowest speed (:meth:`slowest_rounds`)."""
    last: tuple[Polyline, np.ndarray, int] | None = field(default=None, init=False)
    """The last polyline found, with the inflation and sides it is of (local repair)."""
    fit: tuple[float, str] = field(default=(1.0, "turn"), init=False)
    """The ``min_share`` and ``fit`` of the last :meth:`attempt` that gave a route."""
    checked: dict[bytes, int] = field(default_factory=dict, init=False)
    """The certified check's verdict on each segment checked (by its control points)."""
    memo: dict[str, dict[Any, Any]] = field(
        default_factory=lambda: {"legs": {}, "spirals": {}}, init=False)
    """Corners' legs and spirals made before (:func:`_merge_corners`, :func:`_smooth`)."""
    ns: list[int] = field(default_factory=lambda: [0, 0])
    """Nanoseconds in the visibility search and in smoothing + certification."""
    rej: dict[str, int] = field(default_factory=lambda: dict.fromkeys(
        ("collision", "curvature", "out_of_map", "no_room", "no_path"), 0))

    def __post_init__(self) -> None:
        self.shapes = _Shapes.of(self.problem.world)
        self.n = self.shapes.is_rect.shape[0]
        self.search_shapes = self.shapes
        self.bumps = np.zeros((0, 2))
        caps = _caps(self.shapes, [self.problem.start, self.problem.goal], self.opts.sides)
        self.caps = caps
        self.large = np.zeros(self.n, dtype=bool)
        if self.shapes.poly.shape[0]:
            b = shapely.bounds(self.shapes.geoms)
            self.large[self.shapes.poly] = np.hypot(b[:, 2] - b[:, 0],
                                                    b[:, 3] - b[:, 1]) > LARGE_FOOTPRINT_M

    def _bump(self, o: int, at: np.ndarray, infl: np.ndarray) -> tuple[int, np.ndarray]:
        """The bump for large footprint ``o`` near route point ``at``: the disc about the
        footprint's point nearest ``at`` (an existing one there, or a new one starting at the
        footprint's inflation, at least 0: the footprint may be shrunk where it is near the
        start or goal). Returns its index and the inflation extended to it."""
        c = self.shapes.nearest(np.asarray(at, dtype=float).reshape(1, 2),
                                np.array([o], dtype=np.int64))[0]
        if self.bumps.shape[0]:
            near = np.flatnonzero(np.hypot(*(self.bumps - c).T) < 1e-6)
            if near.shape[0]:
                return self.n + int(near[0]), infl
        self.bumps = np.vstack([self.bumps, c])
        self.search_shapes = self.shapes.with_bumps(self.bumps)
        cap = _caps(self.search_shapes, [self.problem.start, self.problem.goal],
                    self.opts.sides)[-1]
        self.caps = np.r_[self.caps, cap]
        return self.caps.shape[0] - 1, np.r_[infl, min(max(float(infl[o]), 0.0), cap)]

    @property
    def rounds(self) -> int:
        return self.clock.iterations

    def attempt(self, infl: np.ndarray, sides: int | None = None, min_share: float = 0.0,
                fit: str = "slowest", line: Polyline | None = None
                ) -> tuple[np.ndarray | None, list[Stuck]]:
        """One search + smoothing + certification: (segments or None, obstacles to grow).
        Every segment is checked, and each failing one names the obstacle it comes closest to,
        so that one round repairs all the corners that need room (a long city route can have
        several). A corner that collides may shorten its spirals down to ``min_share`` of the way
        from its shortest legs to its full-speed ones (1: not at all, the collision is repaired
        by growing the obstacle instead), the shortest being those for the ``fit`` speed.
        ``line``: the polyline to smooth, found by the caller (else searched here)."""
        perf = time.perf_counter_ns
        self.clock.tick()
        t0 = perf()
        if line is None:
            line = self.polyline(infl, sides or self.opts.sides)
        t1 = perf()
        self.ns[0] += t1 - t0
        if not line.found:
            self.rej["no_path"] += 1
            return None, []
        segs, stuck = self.fitted(line, min_share, fit)
        self.ns[1] += perf() - t1
        if segs is not None:
            self.fit = (min_share, fit)
        return segs, stuck

    def fitted(self, line: Polyline, min_share: float = 0.0, fit: str = "slowest",
               apart: bool = True) -> tuple[np.ndarray | None, list[Stuck]]:
        """The route along polyline ``line`` (after the lead from :attr:`prefix`), smoothed
        and certified as :meth:`attempt` says (``min_share``, ``fit``), or None and the
        obstacles to grow; ``apart``: where corners have no room, also what the rest of the
        route's corners collide with (:meth:`collisions_apart`, local rounds only)."""
        problem = self.problem
        pts = [p.copy() for p in line.points]
        owners = [int(o) for o in line.owner]
        if self.prefix is not None:
            pts = [self.prefix] + pts
            owners = [-1] + owners
        merged = _merge_corners(pts, owners, problem.kappa_max, problem.turn_jerk, fit,
                                self.memo["legs"], (self.prefix is None, True))
        if isinstance(merged, list):
            self.rej["no_room"] += 1
            # grow the obstacles at the corners with no room (else the first one on the
            # route): pushes the corners apart; and, in the same round, those the rest of the
            # route's corners collide with
            stuck = merged or [(o, p) for o, p in zip(owners, pts, strict=True) if o >= 0][:1]
            # (local rounds only: the whole-route rounds, the fallback where local ones find
            # no route, keep to what their own checks name; with it, a 4 km city whose local
            # rounds found no route found none at all)
            if apart and self.opts.repair == "local" and not self.whole:
                stuck = stuck + self.collisions_apart(pts, owners, [p for _, p in stuck], fit)
            return None, stuck
        vertices, full, base = merged[0], merged[2], merged[3]
        # the full-speed corners; a corner that collides gets shorter legs, in steps towards
        # the shortest (then flown slower), the others keeping theirs; at last all the shortest
        share = [1.0] * len(full)
        grow: list[Stuck] = []
        steps = self.opts.shares()[1]
        for _ in range(len({f for f, _ in steps}) + 2):
            legs = _mixed(vertices, full, base, share) if any(share) else None
            segs, owner = _smooth(vertices, base if legs is None else legs,
                                  self.memo["spirals"])
            grow, failed = self._certify(segs, owner)
            if not grow:
                return segs, []
            corners = failed - {-1}
            if legs is None or full == base or not corners \
                    or all(share[k] <= min_share for k in corners):
                break
            for k in corners:
                share[k] = max(min_share, next((f for f, _ in steps if f < share[k]), 0.0))
        return None, grow

    def collisions_apart(self, pts: list[np.ndarray], owners: list[int],
                         at: list[np.ndarray], fit: str) -> list[Stuck]:
        """Where the polyline's corners at the points ``at`` have no room: the obstacles the
        other corners' full-speed spirals collide with. The polyline is cut at those corners
        and each piece between them smoothed (its ends as ends: no spiral there) and checked
        as :meth:`attempt` checks a route, so that a round which gives the corners with no
        room more room also grows what the rest of the route needs (one round instead of
        two: the rest of the route is kept by the next round's local search)."""
        problem = self.problem
        split = {p.tobytes() for p in at}
        cuts = [0] + [k for k in range(1, len(pts) - 1) if pts[k].tobytes() in split] \
            + [len(pts) - 1]
        grow: list[Stuck] = []
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            if b - a < 2:
                continue  # a straight leg of the polyline: free
            merged = _merge_corners(pts[a: b + 1], owners[a: b + 1], problem.kappa_max,
                                    problem.turn_jerk, fit, self.memo["legs"],
                                    (a == 0 and self.prefix is None, b == len(pts) - 1))
            if isinstance(merged, list):
                continue  # no room there either: the next round sees it
            if len(merged[0]) < 3:
                continue  # its vertices in one line: free
            segs, owner = _smooth(merged[0], merged[2], self.memo["spirals"])
            # the corners next to those with no room are searched again with them (their
            # stretch reaches EXTRA_LEGS legs each way): what they hit now tells nothing
            n = len(merged[0])
            lo = stretch.EXTRA_LEGS if a > 0 else 0
            hi = n - 1 - stretch.EXTRA_LEGS if b < len(pts) - 1 else n
            far = [f for f, o in enumerate(owner) if o < 0 or lo <= o + 1 < hi]
            if far:
                grow += self._certify(segs[far], [owner[f] for f in far])[0]
        return grow

    def polyline(self, infl: np.ndarray, sides: int) -> Polyline:
        """The polyline from start to goal around the search polygons at ``infl``: in a
        repair round (``repair="local"``), the last one with the stretches the grown polygons
        block re-searched (:meth:`local_polyline`); else, or where that does not apply, the
        shortest (:meth:`global_polyline`)."""
        if self.opts.repair == "local" and not self.whole and self.last is not None:
            local = self.local_polyline(infl, sides)
            if local is not None:
                self.localised |= local is not self.last[0]
                self.last = (local, infl.copy(), sides)
                return local
        line = self.global_polyline(infl, sides)
        self.last = (line, infl.copy(), sides) if line.found else None
        return line

    def local_polyline(self, infl: np.ndarray, sides: int) -> Polyline | None:
        """The last polyline with the stretches that the obstacles grown since block
        re-searched (:mod:`flypath.planners.stretch`), or None where it does not apply (an
        inflation that is not a growth of the last, other sides) or a stretch cannot be
        re-searched in its box (the caller then searches the whole route)."""
        assert self.last is not None
        last, l_infl, l_sides = self.last
        m = l_infl.shape[0]
        if l_sides != sides or infl.shape[0] < m or not np.all(infl[:m] >= l_infl):
            return None
        changed = np.flatnonzero(np.r_[infl[:m] > l_infl,
                                       np.ones(infl.shape[0] - m, dtype=bool)])
        shapes = self.search_shapes
        blocked = stretch.blocked_legs(last.points, _polygons(
            _subset(shapes, changed), infl[changed], sides).geoms()) if changed.shape[0] \
            else np.zeros(0, dtype=np.int64)
        if not blocked.shape[0]:
            return last  # still free, so still the shortest
        world = self.problem.world
        grid = self.box_grid()
        pts = last.points
        legs = pts.shape[0] - 1
        spans: list[tuple[int, int]] = []
        for a, b in stretch.stretches(blocked, legs):
            # a stretch of runs close together is re-searched whole (it may move them
            # together), unless its box is large (a long diagonal run of a big city): then run
            # by run, between anchors they share
            lo, hi = stretch.stretch_box(pts, a, b, stretch.PADS_M[0], world.lo, world.hi)
            if grid.query_box(lo[0], lo[1], hi[0], hi[1]).shape[0] <= stretch.SPLIT_SHAPES:
                spans.append((a, b))
            else:
                inside = blocked[(blocked >= a) & (blocked < b)]
                spans += stretch.stretches(inside, legs, merge=False)
        return self.respliced(last, spans, infl, sides, mesh=True)

    def respliced(self, last: Polyline, spans: list[tuple[int, int]], infl: np.ndarray,
                  sides: int, mesh: bool) -> Polyline | None:
        """``last`` with the stretches between the vertices ``spans`` (in route order, not
        overlapping) re-searched around the search polygons at ``infl``: on the round's mesh
        where the search keeps one and ``mesh`` (an inflation grown from the mesh's), else
        each in a box about it (:meth:`box_stretch`); None where one cannot be."""
        pts = last.points
        pieces = []
        expanded = 0
        reach: np.ndarray | None = None
        for a, b in spans:
            s, g = pts[a], pts[b]
            sub = self.mesh_stretch(s, g, infl, sides, sum(_leg_lengths(list(pts[a: b + 1])))
                                    + stretch.DETOUR_M) if mesh else None
            if sub is not None:
                if not sub.found:
                    return None
                expanded += sub.expanded
                pieces.append((a, b, sub.points, sub.owner))
                continue
            if reach is None:
                shapes = self.search_shapes
                reach = (shapes.margin + infl) * OFFSET_REACH + np.nan_to_num(
                    shapes.radius) * (1.0 / math.cos(math.pi / sides) - 1.0)
            found = self.box_stretch(pts, a, b, infl, sides, reach)
            if found is None:
                return None
            sub, owner = found
            expanded += sub.expanded
            pieces.append((a, b, sub.points, owner))
        points, owner = stretch.splice(pts, last.owner, pieces)
        length = float(np.hypot(*np.diff(points, axis=0).T).sum())
        return Polyline(length, points, owner, expanded=expanded)

    def box_stretch(self, pts: np.ndarray, a: int, b: int, infl: np.ndarray, sides: int,
                    reach: np.ndarray) -> tuple[Polyline, NDArray[np.int64]] | None:
        """The stretch from vertex ``a`` to ``b`` of ``pts`` searched over the search polygons
        near it (``reach``: how far each reaches beyond its box), in a box about it, larger
        while the box may have kept it from a shorter way (:data:`stretch.PADS_M`): the
        polyline and its vertices' owners among all shapes; None where none is found."""
        world = self.problem.world
        shapes = self.search_shapes
        boxes = self.search_boxes()
        grid, far = self.box_grid(), float(reach.max(initial=0.0))
        s, g = pts[a], pts[b]
        for pad in stretch.PADS_M:
            lo, hi = stretch.stretch_box(pts, a, b, pad, world.lo, world.hi)
            among = np.r_[grid.query_box(lo[0] - far, lo[1] - far, hi[0] + far, hi[1] + far),
                          np.arange(self.n, boxes.shape[0])]
            idx = among[stretch.near_shapes(boxes[among], reach[among], lo, hi)]
            if idx.shape[0] > stretch.MAX_SHAPES:
                return None
            polys = _polygons(_subset(shapes, idx), infl[idx], sides)
            # a long stretch on a mesh of its box (the bitangent search's cost grows with
            # the square of the shapes it is given)
            sub = NavMesh.build(polys, lo, hi).polyline(s, g) \
                if idx.shape[0] >= stretch.BOX_SHAPES or meshed(polys) \
                else shortest_polyline(s, g, polys, lo, hi)
            if sub.found and not stretch.kept_in(sub.points, lo, hi, world.lo, world.hi, pad):
                return sub, np.where(sub.owner >= 0, idx[np.maximum(sub.owner, 0)], -1)
        return None

    def shrunk_polyline(self, infl: np.ndarray, sides: int, shrunk: int) -> Polyline | None:
        """Local repair's last polyline with the stretches about the vertices obstacle (or
        bump) ``shrunk`` owns re-searched, in boxes, around the search polygons at ``infl``
        (``shrunk``'s smaller than the last's, the others as they were): the anytime loop's
        trial. None where the polyline has no such vertex (it wraps no corner of ``shrunk``,
        so the shortest near it stays where it is) or a stretch cannot be re-searched."""
        assert self.last is not None
        last = self.last[0]
        at = np.flatnonzero(last.owner == shrunk)
        legs = last.points.shape[0] - 1
        if not at.shape[0]:
            return None
        blocked = np.unique(np.clip(np.r_[at - 1, at], 0, legs - 1))
        return self.respliced(last, stretch.stretches(blocked, legs), infl, sides, mesh=False)

    def mesh_stretch(self, s: np.ndarray, g: np.ndarray, infl: np.ndarray, sides: int,
                     cap: float = math.inf) -> Polyline | None:
        """Where the search keeps a mesh of the whole map (:meth:`uses_mesh`): the stretch from
        ``s`` to ``g`` searched on the round's mesh (:meth:`mesh`: the last one with the grown
        polygons cut out, once per round, no landmark added), the shortest polyline between
        the anchors in the whole free space (never kept in by a box), not found where longer
        than ``cap`` (m). None without a mesh (the stretch is then searched in its box)."""
        if not self.meshes:
            return None
        return self.mesh(infl, sides, sweep=False).polyline(s, g, cap=cap)

    def box_grid(self) -> GridIndex:
        """A grid of the obstacles' boxes (not the bumps'), built once."""
        if self.near is None:
            world = self.problem.world
            self.near = GridIndex.from_boxes(self.search_boxes()[: self.n], self.n, world.lo,
                                             world.hi)
        return self.near

    def search_boxes(self) -> NDArray[np.float64]:
        """The search shapes' boxes (:func:`_shape_boxes`), kept from call to call (bumps
        appended as they come)."""
        n = self.search_shapes.is_rect.shape[0]
        if self.boxes is None:
            self.boxes = _shape_boxes(self.search_shapes)
        elif self.boxes.shape[0] > n:  # the bumps dropped (the tightest polygons' round)
            self.boxes = self.boxes[:n]
        elif self.boxes.shape[0] < n:
            new = _subset(self.search_shapes, np.arange(self.boxes.shape[0], n))
            self.boxes = np.vstack([self.boxes, _shape_boxes(new)])
        return self.boxes

    def global_polyline(self, infl: np.ndarray, sides: int) -> Polyline:
        """The shortest polyline from start to goal around the search polygons at ``infl``:
        the bitangent A* below :data:`~flypath.spatial.navmesh.MESH_POLYGONS` shapes and
        :data:`~flypath.spatial.navmesh.MESH_VERTICES` vertices, Polyanya on :meth:`mesh` from
        there on (:meth:`uses_mesh`; a per-city search, :class:`flypath.city.City`, gives the
        same from what it keeps)."""
        problem = self.problem
        if self.uses_mesh(infl, sides):
            if not self.meshes and self.corridor:
                line = self.corridor_polyline(infl, sides)
                if line is not None:
                    return line
            mesh = self.mesh(infl, sides)
            bounds = None
            if mesh.landmarks.shape[0]:
                # the goal's landmark bounds hold for every cut of the mesh they came from
                if self.bounds is None or self.bounds[0] is not mesh.landmarks:
                    self.bounds = (mesh.landmarks, mesh.landmark_bounds(problem.goal))
                bounds = self.bounds[1]
            line = mesh.polyline(problem.start, problem.goal, bounds)
            self.first_expanded = self.first_expanded or line.expanded
            return line
        return self.visibility_polyline(infl, sides)

    def uses_mesh(self, infl: np.ndarray, sides: int) -> bool:
        """Whether the whole-route searches use a mesh: decided at the first, as
        :func:`~flypath.spatial.navmesh.shortest_polyline` decides for its polygons
        (:func:`~flypath.spatial.navmesh.meshed`), and kept for the later rounds (their bumps
        and growth do not change it)."""
        if self.on_mesh is None:
            self.on_mesh = self.search_shapes.is_rect.shape[0] >= MESH_POLYGONS or \
                meshed(_polygons(self.search_shapes, infl, sides))
        return self.on_mesh

    def visibility_polyline(self, infl: np.ndarray, sides: int) -> Polyline:
        """Without a mesh (:meth:`uses_mesh`): the bitangent A* over
        the search polygons at ``infl`` (a per-city search gives the same from what it
        keeps)."""
        problem = self.problem
        return shortest_polyline(problem.start, problem.goal,
                                 _polygons(self.search_shapes, infl, sides), problem.world.lo,
                                 problem.world.hi)

    def mesh(self, infl: np.ndarray, sides: int, sweep: bool = True) -> NavMesh:
        """The navigation mesh of the search polygons at ``infl``. A repair round only grows
        obstacles (or adds bumps): its mesh is the last one searched (else the first one
        built) with the grown polygons cut out (:func:`~flypath.spatial.meshcut.cut`: the same
        free space, re-triangulated only around them). Anything else (a smaller inflation,
        other sides) builds one afresh (:meth:`fresh_mesh`). ``sweep=False``: no landmark
        at the goal is added (the searches are not to the goal)."""
        for base, b_infl, b_sides in reversed(self.meshes):
            m = b_infl.shape[0]
            if b_sides != sides or infl.shape[0] < m or not np.all(infl[:m] >= b_infl):
                continue
            changed = np.flatnonzero(np.r_[infl[:m] > b_infl,
                                           np.ones(infl.shape[0] - m, dtype=bool)])
            if not changed.shape[0]:
                return base
            if sweep and not self.swept and self.first_expanded >= SWEEP_NODES:
                # a repair round after a costly search: the goal's distances in this mesh
                # bound those in every cut of it from below (a landmark at the goal), so that
                # the rounds' searches expand little more than the route's own corridor
                base = base.with_landmark(self.problem.goal)
                self.swept = True
            mesh = cut(base, _polygons(_subset(self.search_shapes, changed), infl[changed],
                                       sides), changed)
            if mesh is not None:
                self.meshes[1:] = [(mesh, infl.copy(), sides)]
                return mesh
        mesh = self.fresh_mesh(infl, sides) if self.ring is None else \
            self.corridor_mesh(infl, sides, self.ring)
        self.meshes[:] = [(mesh, infl.copy(), sides)]
        return mesh

    def may_take_corridor(self) -> bool:
        """Whether a first search may be of a corridor: where no mesh of the whole map is
        kept for it (a per-city search may keep one)."""
        return True

    def corridor_polyline(self, infl: np.ndarray, sides: int) -> Polyline | None:
        """The first whole-route search on the mesh of a corridor about the trip
        (:mod:`flypath.spatial.corridor`): :data:`~flypath.spatial.corridor.CORRIDOR_HALF_M`
        to either side, twice as wide while the polyline found comes within
        :data:`~flypath.spatial.corridor.WALL_PAD_M` of a wall or none is found, until the
        corridor would cover :data:`~flypath.spatial.corridor.CORRIDOR_SHARE` of the map
        (None: the whole map's mesh then). The corridor's mesh is kept as the rounds' base
        (their meshes are cuts of it)."""
        world, problem = self.problem.world, self.problem
        half = self.opts.corridor
        while half > 0.0 and self.may_take_corridor():
            ring = _corridor.corridor(problem.start, problem.goal, half, world.lo, world.hi)
            if ring is None or _corridor.map_share(ring, world.lo, world.hi) \
                    > _corridor.CORRIDOR_SHARE:
                break
            mesh = self.corridor_mesh(infl, sides, ring)
            line = mesh.polyline(problem.start, problem.goal)
            if line.found and _corridor.wall_clearance(line.points, ring, world.lo, world.hi) \
                    > _corridor.WALL_PAD_M:
                self.ring, self.ring_half = ring, half
                self.meshes[:] = [(mesh, infl.copy(), sides)]
                self.first_expanded = self.first_expanded or line.expanded
                return line
            half *= 2.0
        self.corridor = False
        return None

    def corridor_mesh(self, infl: np.ndarray, sides: int, ring: np.ndarray) -> NavMesh:
        """The mesh of the corridor ``ring`` around the search polygons at ``infl`` that may
        meet it (their boxes, grown by more than any offset of the search polygons), its
        vertices owned by the obstacles' own numbers."""
        world, shapes = self.problem.world, self.search_shapes
        radius = np.where(shapes.is_rect | shapes.is_poly, 0.0, np.nan_to_num(shapes.radius))
        pad = 3.0 * (shapes.margin + infl) + 0.1 * radius + 2.0  # circles' radius only
        boxes = self.search_boxes() + np.column_stack([-pad, -pad, pad, pad])
        idx = np.flatnonzero(_corridor.boxes_meet(boxes, ring))
        mesh = NavMesh.build(_polygons(_subset(shapes, idx), infl[idx], sides), world.lo,
                             world.hi, region=ring)
        owner = np.full_like(mesh.owner, -1)
        mine = mesh.owner >= 0
        owner[mine] = idx[mesh.owner[mine]]
        return replace(mesh, owner=owner)

    def fresh_mesh(self, infl: np.ndarray, sides: int) -> NavMesh:
        """A mesh built for the search polygons at ``infl`` (a per-city search may have it
        already)."""
        world = self.problem.world
        return NavMesh.build(_polygons(self.search_shapes, infl, sides), world.lo, world.hi)

    def closest(self, segs: np.ndarray) -> list[Stuck]:
        """For each segment of ``segs`` ``(F, 4, 2)``, the obstacle (or bump) it comes closest
        to and where (:func:`_closest_obstacle`'s answer): first among the shapes near it
        (:func:`_closest_near`), else among all."""
        shapes = self.search_shapes
        boxes = self.search_boxes()
        reach = shapes.margin + CLOSEST_REACH_M
        o, at, d = _closest_near(shapes, segs, self.box_grid(), self.n, reach)
        out: list[Stuck] = []
        for f in range(segs.shape[0]):
            if d[f] > reach:
                of, atf, _ = _closest_obstacle(shapes, segs[f], boxes)
                out.append((of, atf))
            else:
                out.append((int(o[f]), at[f]))
        return out

    def _certify(self, segs: np.ndarray, owner: list[int]) -> tuple[list[Stuck], set[int]]:
        """The segments' checks (each segment's verdict kept for the later rounds): the
        obstacles to grow (with where), and the corners failed."""
        failing: list[int] = []
        checked = self.checked
        for f, seg in enumerate(segs):
            key = seg.tobytes()
            code = checked.get(key)
            if code is None:
                code = checked[key] = int(self.kernel(np.ascontiguousarray(seg), *self.kargs))
            if code != OK:
                self.rej[{1: "out_of_map", 2: "collision", 3: "curvature"}[code]] += 1
                failing.append(f)
        grow: list[Stuck] = []
        named: set[int] = set()
        failed = {owner[f] for f in failing}
        for o, at in self.closest(segs[failing]) if failing else []:
            large = 0 <= o < self.n and bool(self.large[o])
            if large or o not in named:
                grow.append((o, at))
                named.add(o)
        return grow, failed

    def _wanted(self, grow: list[int], where: list[np.ndarray], infl: np.ndarray
                ) -> np.ndarray:
        """The next extra inflation of each obstacle (or bump) in ``grow``: doubled plus
        :data:`GROWTH_STEP_M`, or, where the route came deeper into the obstacle's margin (at
        the point ``where`` of the failing segment nearest it) than that makes room for, grown
        by that depth plus the step at once (a corner keeps its shape as its obstacle grows:
        the route moves out by about the growth)."""
        g = np.asarray(grow, dtype=np.int64)
        at = np.asarray(where, dtype=float).reshape(-1, 1, 2)
        depth = self.shapes.margin - self.search_shapes.pair_distances(at, g)[:, 0]
        return np.maximum(2.0 * infl[g] + GROWTH_STEP_M,
                          infl[g] + np.maximum(depth, 0.0) + GROWTH_STEP_M)

    def repair(self) -> tuple[np.ndarray | None, np.ndarray]:
        """:meth:`rounds_from_default`; where local repair gave no route, those rounds again
        searching the whole route each round (``repair="global"``'s), from the default
        inflation (on generated 4 km cities, 1 of 10 routes was found only so). A city's
        default (:data:`CITY_INFLATION_M`) that gives no route hands over to the rounds from
        :data:`SCENE_INFLATION_M` (a generated 1 km city's route was found only from there)."""
        first = self.opts.inflation_for(self.n)
        self.base = first
        segs, infl = self.rounds_from_default()
        if segs is None and first != SCENE_INFLATION_M and self.opts.inflation is None \
                and not self.clock.expired():
            self.base, self.last, self.localised = SCENE_INFLATION_M, None, False
            self._reset_shapes()
            segs, infl = self.rounds_from_default()
        if segs is None and self.localised and not self.clock.expired():
            self.whole, self.last = True, None
            self._reset_shapes()
            segs, infl = self.rounds_from_default()
        if segs is None and self.ring is not None and not self.clock.expired():
            # a corridor's walls may have closed what the whole map leaves open
            self.ring, self.ring_half, self.corridor = None, 0.0, False
            self.whole, self.last = False, None
            self.base, self.localised, self.meshes[:] = first, False, []
            self._reset_shapes()
            segs, infl = self.repair()
        return segs, infl

    def slowest_rounds(self) -> tuple[np.ndarray | None, np.ndarray]:
        """The rounds once more with every corner's legs for the slowest speed from the first
        round (:data:`LAST_RESORT`; local repair): a narrow way whose corners fit only so,
        before the full-speed rounds' growth took its room (on a real street map's top edge,
        a street 0.2 m wider than its margins). Such corners are flown slowly, a 3-D profile
        climbing through them slower still (the jerk across the curve's plane): ``flyable``
        tries them only after its fallback found nothing."""
        self.slowest, self.whole, self.last, self.localised = True, False, None, False
        self._reset_shapes()
        return self.rounds_from_default()

    def _reset_shapes(self) -> None:
        """The search shapes as they came (no bumps), for rounds that start over."""
        self.search_shapes, self.bumps, self.caps = self.shapes, self.bumps[:0], \
            self.caps[: self.n]

    def rounds_from_default(self) -> tuple[np.ndarray | None, np.ndarray]:
        """Search with the default inflation (:attr:`base`), growing the obstacles each
        failing round names (local inflation), for up to ``max_repairs`` rounds; then, with no
        polyline at all, once more with the tightest polygons. A growth that closes the way
        (no polyline the round after) is taken back and those obstacles are held where they
        were; where nothing can grow any more, the colliding corners' spirals shorten
        (:data:`CORNER_SHARES`) from the next round on if growth was held back, else the last
        resort's round (:data:`LAST_RESORT`) comes at once. Returns the certified route (or
        None) and the inflation it was found with."""
        opts = self.opts
        infl = np.minimum(np.full(self.caps.shape[0], self.base), self.caps)
        segs: np.ndarray | None = None
        shorten_from, steps = opts.shares()  # the first round that may shorten spirals
        held: dict[int, float] = {}  # obstacles whose growth closed the way: their inflation
        undo: tuple[list[int], np.ndarray, Any] | None = None  # the last growth, to take back
        final = self.slowest  # the last resort's rounds, at once
        for r in range(opts.max_repairs + 1):
            if self.clock.expired():
                break
            # the first rounds make room for full-speed corners; later ones may shorten them,
            # a step further each round
            late = r - shorten_from
            share, fit = LAST_RESORT if final or r == opts.max_repairs else (1.0, "turn") \
                if late < 0 else steps[min(late, len(steps) - 1)]
            closed = self.rej["no_path"]
            segs, stuck = self.attempt(infl, min_share=share, fit=fit)
            if segs is None and undo is not None and self.rej["no_path"] > closed:
                grown, before, self.last = undo  # the inflation before it, and its polyline
                infl[grown] = before
                held.update(zip(grown, before.tolist(), strict=True))
                undo = None
                shorten_from = min(shorten_from, r + 1)
                continue
            grow: list[int] = []
            where: list[np.ndarray] = []
            for o, at in stuck:
                if 0 <= o < self.n and self.shapes.is_poly[o] and infl[o] >= self.caps[o]:
                    # a footprint held back by the start or goal near it: room corner by
                    # corner elsewhere on it from now on, as for a large one
                    self.large[o] = True
                if 0 <= o < self.n and self.large[o]:
                    o, infl = self._bump(o, at, infl)
                if o >= 0 and o not in grow:
                    grow.append(o)
                    where.append(at)
            if segs is not None or not grow:
                break
            new = np.minimum(self.caps[grow], self._wanted(grow, where, infl))
            new = np.minimum(new, [held.get(g, math.inf) for g in grow])
            if not (new > infl[grow]).any():
                # nothing can grow: shorter spirals where it was held back for closing the way,
                # else the last resort's (shortest) ones at once
                if late < 0 and held:
                    shorten_from, undo = r + 1, None
                    continue
                if final or (share, fit) == LAST_RESORT:
                    break
                final, undo = True, None
                continue
            undo = (grow, infl[grow].copy(), self.last)
            infl[grow] = np.maximum(new, infl[grow])
        max_iter = self.clock.max_iter
        if segs is None and self.rej["no_path"] and (max_iter is None or self.rounds < max_iter):
            # no polyline at all: the tightest polygons decide (no bumps)
            self.search_shapes, self.bumps, self.caps = self.shapes, self.bumps[:0], \
                self.caps[: self.n]
            infl = np.minimum(0.0, self.caps)
            segs, _ = self.attempt(infl, 64)
        return segs, infl

    def improve(self, segs: np.ndarray, infl: np.ndarray, best_len: float
                ) -> tuple[np.ndarray, np.ndarray, float]:
        """Anytime: halve each obstacle's extra inflation in turn (largest first), keeping a
        change when the result, tightened (:meth:`tighten`), is certified and shorter (than
        ``best_len``, m), until nothing improves or the budget ends. Returns the route, its
        inflation and its length. After local repair, a trial keeps the route's polyline and
        re-searches only the stretches about the corners of the obstacle it shrinks
        (:meth:`shrunk_polyline`; an obstacle the polyline wraps no corner of is not tried): a
        whole search at the smaller inflation would not find the polyline the local rounds
        kept, and collides."""
        local = self.opts.repair == "local" and not self.whole and self.last is not None
        improved = True
        while improved:
            improved = False
            order = np.argsort(-infl)
            if local:  # the obstacles whose corners the polyline wraps
                assert self.last is not None
                order = order[np.isin(order, self.last[0].owner)]
            for i in order[infl[order] > MIN_INFLATION_M]:
                if self.clock.expired():
                    return segs, infl, best_len
                trial = infl.copy()
                trial[i] = max(0.5 * infl[i], MIN_INFLATION_M)
                line = None
                if local:
                    assert self.last is not None
                    last, _, sides = self.last
                    line = self.shrunk_polyline(trial, sides, int(i))
                    if line is None or line.length >= last.length - 1e-9:
                        continue  # the same polyline: the same route
                cand, _ = self.attempt(trial, fit="turn", line=line)
                if cand is not None and self.opts.tighten:
                    assert self.last is not None  # the polyline searched, where not given
                    t0 = time.perf_counter_ns()
                    cand = self.tighten(cand, self.last[0] if line is None else line)
                    self.ns[1] += time.perf_counter_ns() - t0
                if cand is not None:
                    length = float(bezier.arc_length(cand).sum())
                    if length < best_len - 1e-9:
                        segs, best_len, infl = cand, length, trial
                        if line is not None:
                            self.last = (line, trial.copy(), sides)
                        improved = True
        return segs, infl, best_len

    def tighten(self, segs: np.ndarray, line: Polyline) -> np.ndarray:
        """The route ``segs`` pulled in towards the obstacles it wraps: each vertex of its
        polyline ``line`` that is an obstacle's moves straight towards the obstacle's
        nearest point by what its corner's curve keeps clear of the margin there beyond
        :data:`TIGHTEN_GAP_M`, all at once, and the route is smoothed and certified again;
        the vertices about what the new one collides with, has no room at or turns sharper at
        than before (:data:`TIGHTEN_SHARPER`) step back, up to :data:`TIGHTEN_TRIES` times.
        Kept when certified and shorter. An obstacle's inflation is the room its *sharpest*
        corner needs (a city route's first polyline: at 1 m, obstacles grown to 2.25 m): the
        polyline's other corners wrap it wider than their curves ask. Bumps' vertices stay
        where they are."""
        own = line.owner
        k = np.flatnonzero((own >= 0) & (own < self.n))
        foot = self.shapes.nearest(line.points[k], own[k])
        out = line.points[k] - foot
        dist = np.hypot(out[:, 0], out[:, 1])
        margin = self.shapes.margin
        keep = dist > margin + MIN_INFLATION_M
        k, foot, out, dist = k[keep], foot[keep], out[keep], dist[keep]
        if not k.shape[0]:
            return segs
        o, unit, now = own[k], out / dist[:, None], dist - margin  # offsets beyond the margin
        clear, sharp = self._near(segs, line.points[k], o)
        step = np.clip(clear - margin - TIGHTEN_GAP_M, 0.0, now - MIN_INFLATION_M)
        step[step <= TIGHTEN_STEP_M] = 0.0
        if not step.any():
            return segs
        trial = now - step
        pts = line.points.copy()
        share, fit = self.fit
        for t in range(1, TIGHTEN_TRIES + 1):
            pts[k] = foot + (margin + trial)[:, None] * unit
            cand, stuck = self.fitted(Polyline(line.length, pts, own), share, fit, apart=False)
            back = np.zeros(k.shape[0], dtype=bool)
            if cand is not None:
                # a corner that turns sharper than before (its legs found less room: the
                # vertices closer together) is flown slower: its vertices step back
                worse = self._near(cand, pts[k], o)[1] > TIGHTEN_SHARPER * sharp
                if not worse.any():
                    shorter = bezier.arc_length(cand).sum() < bezier.arc_length(segs).sum()
                    return cand if shorter else segs
                stuck = []
                for j in np.flatnonzero(worse).tolist():
                    back[max(j - t, 0): j + t + 1] = True
            # back: the vertices of what it failed at, and those within t of the vertex
            # nearest where (a corner's room and curve hang on its neighbours too)
            back |= np.isin(o, [s for s, _ in stuck])
            for _, p in stuck:
                j = int(np.argmin(np.hypot(*(pts[k] - p).T)))
                back[max(j - t, 0): j + t + 1] = True
            back &= trial < now
            if not back.any():
                break
            trial[back] = now[back]
        return segs

    def _near(self, segs: np.ndarray, at: np.ndarray, owner: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        """Per vertex ``at[i]`` of obstacle ``owner[i]``, over the route's points nearer that
        vertex than any other (the route ``segs`` sampled at :data:`TIGHTEN_SAMPLES` points
        per segment): their least distance to that obstacle (``inf`` for none) and their
        largest curvature (1/m; 0 for none)."""
        t = np.linspace(0.0, 1.0, TIGHTEN_SAMPLES)
        pts = bezier.evaluate(segs, t).reshape(-1, 2)
        on, near = shapely.STRtree(shapely.points(at)).query_nearest(shapely.points(pts),
                                                                     all_matches=False)
        d = self.shapes.pair_distances(pts[on][:, None, :], owner[near])[:, 0]
        clear = np.full(at.shape[0], np.inf)
        np.minimum.at(clear, near, d)
        sharp = np.zeros(at.shape[0])
        np.maximum.at(sharp, near, bezier.curvature(segs, t).reshape(-1)[on])
        return clear, sharp

    def found(self, segs: np.ndarray, infl: np.ndarray, rounds: int
              ) -> tuple[dict[str, object], float]:
        """The stats of the first route ``segs`` found, at ``infl`` in ``rounds`` of this
        search's own, and its length (m)."""
        length = float(bezier.arc_length(segs).sum())
        return {"rounds": rounds, "base_inflation_m": self.base,
                "inflation_m": _grown(infl, self.base, self.caps),
                "first_route_ms": self.clock.elapsed_ms(), "first_length_m": length,
                "corridor_m": self.ring_half}, length

    def result(self, status: PlanStatus, segments: np.ndarray | None, record: dict[str, Any],
               stats: dict[str, object], message: str) -> PlanResult:
        return PlanResult(
            status=status, planner="flyable",
            segments=np.zeros((0, 4, 2)) if segments is None else segments,
            timing=Timing(self.clock.elapsed_ms(), self.ns[0] * 1e-6, self.ns[1] * 1e-6),
            iterations=self.rounds, tree=None, rejections=self.rej, stats=stats,
            options=record, message=message)


def certified_route(problem: Problem, budget: Budget | None = None,
                    options: FlyableOptions | None = None) -> np.ndarray | None:
    """``flyable``'s certified visibility route (segments ``(n, 4, 2)``) from ``problem.start``
    to ``problem.goal``, its headings ignored, or ``None``: the search and repair rounds alone,
    never the ``g2-bezier-rrt`` fallback (``g2-bezier-rrt`` guides its samples with it, through
    :meth:`Flyable.certified_route`)."""
    opts = options or FlyableOptions()
    kernel, kargs = SegmentChecker(problem.world, kappa_max=problem.kappa_max,
                                   backend=opts.backend, mode="certified",
                                   tolerance=opts.tolerance).kernel()
    warm_visibility()
    if endpoint_status(problem) is not None:
        return None
    return _Search(problem, opts, BudgetClock(budget or Budget()), None, kernel,
                   kargs).repair()[0]


@register_planner(
    "flyable",
    "near-shortest G2 route: visibility graph on inflated obstacles + Bezier spiral corners",
    FlyableOptions, CAPABILITIES,
)
class Flyable:
    """The house planner. See the module docstring."""

    name = "flyable"

    def __init__(self, options: FlyableOptions | None = None) -> None:
        self.options = options or FlyableOptions()

    def certified_route(self, problem: Problem, budget: Budget | None = None
                        ) -> np.ndarray | None:
        """:func:`certified_route` with these options (no fallback)."""
        return certified_route(problem, budget, self.options)

    def solve(self, problem: Problem, *, budget: Budget | None = None,
              rng: int | np.random.Generator | np.random.SeedSequence | None = None
              ) -> PlanResult:
        budget = budget or Budget()
        record = asdict(self.options)
        if problem.start_heading is not None and problem.goal_heading is None \
                and problem.start_curvature == 0.0:
            led = self._solve_with_lead(problem, budget, rng, record)
            if led is not None:
                return led
        if problem.start_heading is not None or problem.goal_heading is not None:
            # a goal heading, a start on a curve, or no lead-in: the G2 tree planner
            res = G2BezierRRT().solve(problem, budget=budget, rng=rng)
            return PlanResult(
                status=res.status, planner=self.name, segments=res.segments,
                timing=res.timing, iterations=res.iterations, tree=res.tree,
                rejections=res.rejections,
                stats={**res.stats, "delegated": "g2-bezier-rrt (start/goal heading given)"},
                options=record, message=f"delegated to g2-bezier-rrt: {res.message}",
            )
        return self._solve_from(problem, budget, rng, record)

    def _solve_with_lead(self, problem: Problem, budget: Budget, rng: Any,
                         record: dict[str, Any]) -> PlanResult | None:
        """A start heading: leave along it on a straight lead-in of ``L`` m, then the
        visibility route from the lead point, whose first corner is smoothed like any other
        (zero curvature and the given heading at the start). ``None`` if no lead works."""
        assert problem.start_heading is not None
        h = np.array([math.cos(problem.start_heading), math.sin(problem.start_heading)])
        lead_check = SegmentChecker(problem.world, kappa_max=math.inf, mode="certified",
                                    backend=self.options.backend)
        clock = BudgetClock(budget)  # its time limit; the iterations go to each search
        for lead in lead_ins(problem.kappa_max, problem.turn_jerk):
            if clock.expired():
                return None
            point = problem.start + lead * h
            if points_collide(problem.world, point) or \
                    lead_check.check(bezier.straight(problem.start, point)) != OK:
                continue
            sub = Problem(problem.world, point, problem.goal, kappa_max=problem.kappa_max,
                          turn_jerk=problem.turn_jerk)
            res = self._solve_from(sub, Budget(max_iter=budget.max_iter,
                                               time_limit_s=clock.seconds_left(),
                                               stop_at_first=budget.stop_at_first),
                                   rng, record, prefix=problem.start.copy())
            if res.success:
                return PlanResult(
                    status=res.status, planner=self.name, segments=res.segments,
                    timing=res.timing, iterations=res.iterations, tree=None,
                    rejections=res.rejections, stats={**res.stats, "lead_m": lead},
                    options=record, message=f"{res.message} (lead-in {lead:g} m)")
        return None

    def _solve_from(self, problem: Problem, budget: Budget, rng: Any, record: dict[str, Any],
                    prefix: np.ndarray | None = None) -> PlanResult:
        """The search from ``problem.start``; with ``prefix``, the route starts there instead
        with a straight lead to ``problem.start`` (no fallback then: the caller decides)."""
        opts = self.options
        kernel, kargs = SegmentChecker(problem.world, kappa_max=problem.kappa_max,
                                       backend=opts.backend, mode="certified",
                                       tolerance=opts.tolerance).kernel()
        warm_visibility()  # compiled loops loaded before the clock starts
        clock = BudgetClock(budget)
        bad = endpoint_status(problem)
        if bad is not None:
            return empty_result(self.name, *bad, clock.t_start, record)
        return self.search(_Search(problem, opts, clock, prefix, kernel, kargs), budget, rng,
                           record)

    def search(self, s: _Search, budget: Budget, rng: Any, record: dict[str, Any]
               ) -> PlanResult:
        """The repair rounds of search ``s`` (and, with ``stop_at_first`` off, the anytime
        improvement), or the fallback when they give no route (a per-city search,
        :class:`flypath.city.City`, runs its own ``_Search`` through this too)."""
        segs, infl = s.repair()
        if segs is None:
            return self._no_route(s, s.problem, budget, rng, record, infl)
        if s.last is not None and s.opts.tighten:  # s.last: the route's polyline
            t0 = time.perf_counter_ns()
            segs = s.tighten(segs, s.last[0])
            s.ns[1] += time.perf_counter_ns() - t0  # smoothing and certification
        stats, length = s.found(segs, infl, s.rounds)
        if not budget.stop_at_first:
            segs, infl, length = s.improve(segs, infl, length)
            stats.update(inflation_m=_grown(infl, s.base, s.caps), rounds=s.rounds)
        return s.result(PlanStatus.SOLVED, segs, record, stats, f"route of {len(segs)} segments, "
                        f"{length:.1f} m, {s.rounds} search rounds")

    def _no_route(self, s: _Search, problem: Problem, budget: Budget, rng: Any,
                  record: dict[str, Any], infl: np.ndarray) -> PlanResult:
        """No certified visibility route: no route at all (exact on rectangles), none from
        this lead point, or the certified tree planner as the fallback (never an unchecked
        route) and, where it finds none for a vehicle with a curvature rate, the rounds with
        every corner at the slowest speed (:meth:`_Search.slowest_rounds`; the fallback's
        budget keeps their iterations)."""
        stats: dict[str, object] = {"rounds": s.rounds,
                                    "inflation_m": _grown(infl, s.base, s.caps)}
        world = problem.world
        if s.rej["no_path"] >= 2 and world.margin == 0 and \
                all(isinstance(o, Rect | Polygon) for o in world.obstacles):
            return s.result(PlanStatus.NO_PATH, None, record, {"rounds": s.rounds},
                            "no route: the visibility graph connects start and goal by no "
                            "polyline (exact for rectangles and polygons)")
        if s.prefix is not None:
            return s.result(PlanStatus.NO_PATH, None, record, stats,
                            "no certified route from this lead point")
        left = s.clock.seconds_left()
        keep = self.options.max_repairs + 2 if problem.turn_jerk is not None else 0
        fb_iter = None if budget.max_iter is None else max(1, budget.max_iter - s.rounds - keep)
        fb_budget = Budget(max_iter=fb_iter if fb_iter is not None or left is not None
                           else 5000, time_limit_s=left, stop_at_first=True)
        res = G2BezierRRT().solve(problem, budget=fb_budget, rng=normalize_rng(rng))
        rounds = s.rounds
        s.clock.iterations += res.iterations  # the fallback's count against the budget
        if not res.success and keep:
            after = s.rounds
            segs, infl = s.slowest_rounds() if not s.clock.expired() else (None, infl)
            if segs is not None:
                stats, length = s.found(segs, infl, rounds + s.rounds - after)
                return s.result(PlanStatus.SOLVED, segs, record, {
                    **stats, "slowest": True, "fallback_iterations": res.iterations},
                    f"route of {len(segs)} segments, {length:.1f} m, every corner sized for "
                    f"the slowest speed (g2-bezier-rrt: {res.message})")
        return PlanResult(
            status=res.status, planner=self.name, segments=res.segments,
            timing=Timing(s.clock.elapsed_ms(), s.ns[0] * 1e-6 + res.timing.tree_ms,
                          s.ns[1] * 1e-6 + res.timing.bezier_ms),
            iterations=s.rounds, tree=res.tree, rejections=s.rej,
            stats={**stats, "fallback": "g2-bezier-rrt", **res.stats}, options=record,
            message=f"visibility route not certified after {rounds} rounds; "
                    f"g2-bezier-rrt: {res.message}")
