"""Obstacles (rectangles, circles, polygon footprints) and the map they live in.

Obstacles are the *true* shapes: an axis-aligned :class:`Rect`, a :class:`Circle`, or a
:class:`Polygon` of any orientation, convex or not, with holes where a footprint has a
courtyard. A :class:`World` holds them with the safety ``margin`` (m): every check treats an
obstacle as its exact offset by the margin (the points within ``margin`` of it: corners
rounded), and every clearance is measured to the true shapes.

For vectorised and compiled checks the world lays its obstacles out as arrays: rectangles
``rect_min``/``rect_max`` ``(R, 2)``, circles ``circle_center`` ``(C, 2)`` and
``circle_radius`` ``(C,)``, polygons as convex pieces (:func:`~flypath.geometry.polygons.
convex_pieces`; ``piece_verts`` ``(W, 2)``, ``piece_start`` ``(Q + 1,)``, ``piece_owner``
``(Q,)``), and as the tuple the kernels take (:func:`obstacle_rows`); it keeps their
uniform-grid index (:attr:`World.index`, :mod:`flypath.spatial.index`).

The paper's reduction of an irregular footprint (:func:`reduce_polygon`: the bounding rectangle
or the minimum enclosing circle, whichever has the smaller area, both containing it) stays
available for reproducing its results (a scenario's ``footprints: "paper"``).

Examples
--------
>>> boxes = [Rect((10, 10), (20, 20)), Rect((70, 70), (80, 80))]
>>> w = World.from_obstacles([0, 0], [100, 100], boxes)
>>> build_index(w, cell=25).query_box(0, 0, 30, 30).tolist()
[0]
>>> build_index(w).query_box(0, 0, 30, 30).tolist()  # default cell ~71 m: one cell holds both
[0, 1]
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from flypath.geometry.polygons import convex_decompositions, convex_pieces
from flypath.spatial.index import GridIndex

__all__ = ["Rect", "Circle", "Polygon", "Obstacle", "World", "reduce_polygon", "polygon_geometries",
           "bounding_circle", "obstacle_boxes", "obstacle_rows", "rect_rows", "circle_rows",
           "circle_radii", "build_index", "obstacle_of_id", "INDEX_MIN_OBSTACLES"]

INDEX_MIN_OBSTACLES = 1
"""Worlds with fewer obstacles get no grid (a check over so few is as cheap as a lookup)."""


@dataclass(frozen=True)
class Rect:
    """Axis-aligned rectangle ``[min, max]`` (m). A point on the boundary is inside."""

    min: tuple[float, float]
    max: tuple[float, float]

    @property
    def area(self) -> float:
        return (self.max[0] - self.min[0]) * (self.max[1] - self.min[1])

    def inflated(self, margin: float) -> Rect:
        """The rectangle grown by ``margin`` on every side.

        This contains the exact Minkowski sum with a disc of radius ``margin`` (a rounded
        rectangle), so it is conservative: clearance at the corners is up to
        ``(sqrt(2) - 1) margin`` larger than asked.
        """
        return Rect(
            (self.min[0] - margin, self.min[1] - margin),
            (self.max[0] + margin, self.max[1] + margin),
        )

    def to_dict(self) -> dict[str, object]:
        return {"type": "rect", "min": list(self.min), "max": list(self.max)}


@dataclass(frozen=True)
class Circle:
    """Disc of ``radius`` (m) around ``center``. A point at distance ``<= radius`` is inside."""

    center: tuple[float, float]
    radius: float

    @property
    def area(self) -> float:
        return math.pi * self.radius**2

    def inflated(self, margin: float) -> Circle:
        """The disc with radius grown by ``margin`` (exact Minkowski sum)."""
        return Circle(self.center, self.radius + margin)

    def to_dict(self) -> dict[str, object]:
        return {"type": "circle", "center": list(self.center), "radius": self.radius}


Ring = tuple[tuple[float, float], ...]


def _ring(points: ArrayLike, ccw: bool) -> Ring:
    pts = [(float(x), float(y)) for x, y in np.asarray(points, dtype=float).reshape(-1, 2)]
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts = pts[:-1]
    area2 = sum(pts[i - 1][0] * pts[i][1] - pts[i][0] * pts[i - 1][1] for i in range(len(pts)))
    return tuple(pts if (area2 > 0) == ccw else pts[::-1])


@dataclass(frozen=True)
class Polygon:
    """A simple polygon footprint (m): the ``exterior`` ring, counter-clockwise, and ``holes``
    (courtyards, clockwise), any orientation, convex or not. A point on the boundary is
    inside; a point in a hole is not. Build it with :meth:`Polygon.of`, which orients the
    rings (validation of a scenario's polygons is :mod:`flypath.world.scenario`'s)."""

    exterior: Ring
    holes: tuple[Ring, ...] = ()

    @classmethod
    def of(cls, exterior: ArrayLike, holes: Sequence[ArrayLike] = ()
           ) -> Polygon:
        return cls(_ring(exterior, True), tuple(_ring(h, False) for h in holes))

    def geometry(self) -> shapely.Polygon:
        return shapely.Polygon(self.exterior, self.holes)

    @property
    def area(self) -> float:
        return float(self.geometry().area)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        a = np.asarray(self.exterior)
        return (float(a[:, 0].min()), float(a[:, 1].min()), float(a[:, 0].max()),
                float(a[:, 1].max()))

    @functools.cached_property
    def pieces(self) -> tuple[NDArray[np.float64], ...]:
        """Convex pieces (counter-clockwise ``(k, 2)``) whose union is this polygon."""
        return tuple(convex_pieces(self.exterior, self.holes))

    @property
    def convex(self) -> bool:
        """True for a convex polygon without holes (one piece)."""
        return not self.holes and len(self.pieces) == 1

    def to_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"type": "polygon", "points": [list(p) for p in self.exterior]}
        if self.holes:
            out["holes"] = [[list(p) for p in h] for h in self.holes]
        return out


Obstacle = Rect | Circle | Polygon


def polygon_geometries(polygons: Sequence[Polygon]) -> NDArray[np.object_]:
    """``[p.geometry() for p in polygons]`` as an array, the polygons without holes made in
    one vectorised call (a city's 4 000 footprints: 17 ms against 58 ms)."""
    out = np.empty(len(polygons), dtype=object)
    plain = [k for k, p in enumerate(polygons) if not p.holes]
    if plain:
        sizes = [len(polygons[k].exterior) for k in plain]
        xy = np.array([q for k in plain for q in polygons[k].exterior], dtype=float)
        rings = shapely.linearrings(xy, indices=np.repeat(np.arange(len(plain)), sizes))
        out[plain] = shapely.polygons(rings)
    for k, p in enumerate(polygons):
        if p.holes:
            out[k] = p.geometry()
    return out


def _decompose(polygons: Sequence[Polygon]) -> None:
    """Each polygon's :attr:`Polygon.pieces` made now where not yet, all in one
    :func:`~flypath.geometry.polygons.convex_decompositions` (a world's footprints)."""
    todo = [p for p in polygons if "pieces" not in p.__dict__]
    for p, (pieces, _) in zip(todo, convex_decompositions([(p.exterior, p.holes) for p in todo]),
                              strict=True):
        p.__dict__["pieces"] = tuple(pieces)  # what the cached property would have kept


def bounding_circle(points: ArrayLike) -> Circle:
    """Minimum enclosing circle of ``points`` ``(n, 2)`` (shapely), radius nudged up so every
    vertex is inside despite rounding."""
    pts = np.asarray(points, dtype=float)
    geom = shapely.MultiPoint(pts)
    center_geom = shapely.centroid(shapely.minimum_bounding_circle(geom))
    radius = float(shapely.minimum_bounding_radius(geom))
    c = np.array([center_geom.x, center_geom.y])
    # make the containment exact in floating point
    far = float(np.max(np.hypot(*(pts - c).T)))
    radius = max(radius, far) * (1.0 + 1e-12)
    return Circle((float(c[0]), float(c[1])), radius)


def reduce_polygon(points: ArrayLike) -> Obstacle:
    """Reduce a polygon footprint ``(n, 2)`` to its bounding rectangle or its minimum enclosing
    circle, whichever has the smaller area (ties go to the rectangle).

    Examples
    --------
    >>> reduce_polygon([[0, 0], [4, 0], [4, 1], [0, 1]])
    Rect(min=(0.0, 0.0), max=(4.0, 1.0))
    """
    pts = np.asarray(points, dtype=float)
    lo = pts.min(axis=0)
    hi = pts.max(axis=0)
    rect = Rect((float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1])))
    circle = bounding_circle(pts)
    return circle if circle.area < rect.area else rect


def _empty(shape: tuple[int, ...]) -> NDArray[np.float64]:
    return np.zeros(shape, dtype=float)


@dataclass(frozen=True, eq=False)
class World:
    """The map: bounds ``[lo, hi]`` (m), its true obstacles and the safety ``margin`` (m)
    every check adds around them (see the module docstring).

    Build it with :meth:`World.from_obstacles`. The arrays are read-only.
    """

    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    obstacles: tuple[Obstacle, ...]
    rect_min: NDArray[np.float64] = field(repr=False)
    rect_max: NDArray[np.float64] = field(repr=False)
    circle_center: NDArray[np.float64] = field(repr=False)
    circle_radius: NDArray[np.float64] = field(repr=False)
    piece_verts: NDArray[np.float64] = field(repr=False)
    piece_start: NDArray[np.int64] = field(repr=False)
    piece_owner: NDArray[np.int64] = field(repr=False)
    """The obstacle (its position in :attr:`obstacles`) each convex piece belongs to."""
    margin: float = 0.0
    kinds: tuple[str, ...] = ()
    """Per obstacle what it is: ``obstacle``, ``zone`` (no-fly) or ``outside`` (a part of the map
    outside the keep-in boundary); empty: all obstacles."""
    indexed: bool = True
    """``False``: :attr:`index` is the *no index* value, so every check tests every obstacle
    (brute force; the answers are the same). For comparisons and benchmarks."""

    @classmethod
    def from_obstacles(
        cls, lo: ArrayLike, hi: ArrayLike, obstacles: Sequence[Obstacle] = (),
        *, margin: float = 0.0, kinds: tuple[str, ...] | None = None, indexed: bool = True,
    ) -> World:
        if not (isinstance(margin, int | float) and math.isfinite(margin) and margin >= 0):
            raise ValueError(f"safety margin must be a finite number >= 0, got {margin!r}")
        obstacles = tuple(obstacles)
        rects = [o for o in obstacles if isinstance(o, Rect)]
        circles = [o for o in obstacles if isinstance(o, Circle)]
        # one pass over the rectangles' corners (an 8 km city's 36 000: 10 ms, 28 ms as two
        # arrays of tuples)
        box = np.fromiter(itertools.chain.from_iterable((*r.min, *r.max) for r in rects),
                          dtype=float, count=4 * len(rects)).reshape(-1, 4)
        rmin, rmax = np.ascontiguousarray(box[:, :2]), np.ascontiguousarray(box[:, 2:])
        cc = np.array([c.center for c in circles], dtype=float) if circles else _empty((0, 2))
        cr = np.array([c.radius for c in circles], dtype=float) if circles else _empty((0,))
        _decompose([o for o in obstacles if isinstance(o, Polygon)])
        pieces = [(i, p) for i, o in enumerate(obstacles) if isinstance(o, Polygon)
                  for p in o.pieces]
        pv = np.vstack([p for _, p in pieces]) if pieces else _empty((0, 2))
        ps = np.concatenate([[0], np.cumsum([p.shape[0] for _, p in pieces], dtype=np.int64)]
                            ).astype(np.int64)
        owner = np.array([i for i, _ in pieces], dtype=np.int64)
        lo_a = np.array(lo, dtype=float).reshape(2)
        hi_a = np.array(hi, dtype=float).reshape(2)
        for a in (rmin, rmax, cc, cr, pv, ps, owner, lo_a, hi_a):
            a.setflags(write=False)
        kinds = tuple(kinds) if kinds else ("obstacle",) * len(obstacles)
        if len(kinds) != len(obstacles):
            raise ValueError(f"{len(kinds)} kinds for {len(obstacles)} obstacles")
        return cls(lo_a, hi_a, obstacles, rmin, rmax, cc, cr, pv, ps, owner, float(margin),
                   kinds, indexed)

    def _rebuilt(self, obstacles: tuple[Obstacle, ...] | None = None, *,
                 kinds: tuple[str, ...] | None = None, margin: float | None = None,
                 indexed: bool | None = None) -> World:
        return World.from_obstacles(
            self.lo, self.hi, self.obstacles if obstacles is None else obstacles,
            margin=self.margin if margin is None else margin,
            kinds=self.kinds if kinds is None else kinds,
            indexed=self.indexed if indexed is None else indexed)

    def inflated(self, margin: float) -> World:
        """The same obstacles with ``margin`` (m) more safety margin; the bounds stay."""
        if margin < 0 or not math.isfinite(margin):
            raise ValueError(f"safety margin must be a finite number >= 0, got {margin!r}")
        return self if margin == 0 else self._rebuilt(margin=self.margin + margin)

    def with_margin(self, margin: float) -> World:
        """The same obstacles with safety margin ``margin`` (m)."""
        return self if margin == self.margin else self._rebuilt(margin=margin)

    def with_obstacle(self, obstacle: Obstacle, kind: str = "obstacle") -> World:
        """A new world with one more obstacle."""
        return self._rebuilt((*self.obstacles, obstacle), kinds=(*self.kinds, kind))

    def of_kinds(self, *kinds: str) -> World:
        """The world with only the obstacles of these kinds (``obstacle``, ``zone``,
        ``outside``); the same bounds and margin."""
        keep = [i for i, k in enumerate(self.kinds) if k in kinds]
        if len(keep) == len(self.obstacles):
            return self
        return self._rebuilt(tuple(self.obstacles[i] for i in keep),
                             kinds=tuple(self.kinds[i] for i in keep))

    @property
    def has_zones(self) -> bool:
        """True when the world holds no-fly zones or the outside of a keep-in boundary."""
        return any(k != "obstacle" for k in self.kinds)

    def with_indexing(self, indexed: bool) -> World:
        """The same world with the grid index on or off."""
        return self._rebuilt(indexed=indexed)

    @property
    def size(self) -> NDArray[np.float64]:
        return self.hi - self.lo

    @property
    def n_pieces(self) -> int:
        return int(self.piece_start.shape[0] - 1)

    @property
    def n_ids(self) -> int:
        """Obstacle ids of the kernels and the index: rectangles, circles, convex pieces."""
        return self.rect_min.shape[0] + self.circle_radius.shape[0] + self.n_pieces

    @functools.cached_property
    def index(self) -> GridIndex:
        """The uniform-grid spatial index of the obstacles (built on first use, then kept):
        :mod:`flypath.spatial.index`. Every check of this world goes through it."""
        if not self.indexed:
            return self.no_index()
        return build_index(self)

    def no_index(self) -> GridIndex:
        """The *no index* value for these obstacles (checks then test every one), without
        building the grid."""
        return GridIndex.none(self.n_ids, self.rect_min.shape[0])


def obstacle_boxes(world: World) -> NDArray[np.float64]:
    """Bounding boxes ``(R + C + Q, 4)`` of the rectangles, the circles and the convex pieces
    of ``world``, grown by its margin (the boxes of the obstacles' offsets)."""
    m = world.margin
    r = np.hstack([world.rect_min - m, world.rect_max + m]).reshape(-1, 4)
    rad = (world.circle_radius + m)[:, None]
    c = np.hstack([world.circle_center - rad, world.circle_center + rad]).reshape(-1, 4)
    pv, ps = world.piece_verts, world.piece_start
    if world.n_pieces:
        lo = np.minimum.reduceat(pv, ps[:-1], axis=0) - m
        hi = np.maximum.reduceat(pv, ps[:-1], axis=0) + m
        p = np.hstack([lo, hi])
    else:
        p = np.zeros((0, 4))
    return np.vstack([r, c, p])


def obstacle_of_id(world: World, ids: ArrayLike) -> NDArray[np.int64]:
    """The obstacle (position in ``world.obstacles``) of kernel obstacle ids."""
    rect_pos = [i for i, o in enumerate(world.obstacles) if isinstance(o, Rect)]
    circle_pos = [i for i, o in enumerate(world.obstacles) if isinstance(o, Circle)]
    table = np.concatenate([np.asarray(rect_pos, dtype=np.int64),
                            np.asarray(circle_pos, dtype=np.int64), world.piece_owner])
    return table[np.asarray(ids, dtype=np.int64)]


def rect_rows(world: World) -> NDArray[np.float64]:
    """The rectangles as the compiled checks take them: ``(R, 4)`` rows ``xmin, ymin, xmax,
    ymax`` (C-contiguous, writable)."""
    return np.ascontiguousarray(np.hstack([world.rect_min, world.rect_max]).reshape(-1, 4),
                                dtype=float)


def circle_rows(world: World) -> NDArray[np.float64]:
    """The circles as the compiled checks take them: ``(C, 3)`` rows ``cx, cy, (r + m)**2``
    with the world's margin ``m`` (the exact offset of a disc is a disc)."""
    r = world.circle_radius + world.margin if world.margin else world.circle_radius
    return np.ascontiguousarray(np.column_stack([world.circle_center, r**2]).reshape(-1, 3),
                                dtype=float)


def circle_radii(world: World) -> NDArray[np.float64]:
    """The true circles ``(C, 3)`` rows ``cx, cy, r`` (for clearances)."""
    return np.ascontiguousarray(
        np.column_stack([world.circle_center, world.circle_radius]).reshape(-1, 3), dtype=float)


def obstacle_rows(world: World, *, extra_margin: float = 0.0) -> tuple:  # type: ignore[type-arg]
    """The tuple every compiled check takes: ``(rects, circles, piece_verts, piece_start,
    margin)`` (layout in :mod:`flypath.spatial.grid`), writable copies; ``extra_margin`` (m)
    grows every obstacle further (the certified checks' 1e-9 m)."""
    r = world.circle_radius + world.margin if world.margin else world.circle_radius
    if extra_margin:
        r = r + extra_margin
    circles = np.ascontiguousarray(np.column_stack([world.circle_center, r**2]).reshape(-1, 3),
                                   dtype=float)
    return (rect_rows(world), circles, np.array(world.piece_verts, dtype=float, order="C"),
            np.array(world.piece_start, dtype=np.int64), float(world.margin + extra_margin))


def build_index(world: World, cell: float | None = None,
                min_obstacles: int = INDEX_MIN_OBSTACLES) -> GridIndex:
    """The grid index of ``world``'s obstacles (the *no index* value below ``min_obstacles``).
    :attr:`World.index` caches the default one."""
    none = world.no_index()
    if none.n_obstacles < min_obstacles:
        return none
    return GridIndex.from_boxes(obstacle_boxes(world), world.rect_min.shape[0], world.lo,
                                world.hi, cell)
