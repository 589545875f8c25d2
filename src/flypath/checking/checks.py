"""Collision and curvature checks of points and cubic segments, shared by every planner.

Two levels:

* **Sampled checks** (the paper's §3.2): a segment is accepted when its ``N + 1`` points
  ``t_k = k / N`` are inside the map and outside every obstacle, and the curvature at those points
  is ``<= kappa_max``. :class:`SegmentChecker` does this for one candidate at a time (the planners'
  hot path, compiled with numba when available) and for batches.
* **Exact verification** (:func:`verify_path`): dense resampling (default 2000 points per
  segment, never fewer than 1000) against the exact rectangles and circles, plus the signed
  clearance. This is what tests, metrics and the benchmark's collision rate use; it does not
  trust the planner's own samples.

Names say what True means: :func:`points_collide` is True for a point in collision.
Points on an obstacle's boundary collide (rectangles inclusive, circles ``d <= r``); leaving the
map collides; a point exactly on the map border is inside the map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath.checking import _kernels, _reference, certified
from flypath.geometry import bezier
from flypath.spatial import grid as _grid
from flypath.world.obstacles import World, circle_radii, obstacle_rows, rect_rows

__all__ = [
    "OK",
    "OUT_OF_MAP",
    "COLLISION",
    "CURVATURE",
    "REASONS",
    "points_outside_map",
    "points_in_obstacles",
    "points_collide",
    "clearance",
    "sample_parameters",
    "SegmentChecker",
    "Verification",
    "verify_path",
    "MIN_VERIFY_SAMPLES",
]

OK, OUT_OF_MAP, COLLISION, CURVATURE = _kernels.OK, _kernels.OUT_OF_MAP, _kernels.COLLISION, \
    _kernels.CURVATURE
REASONS = dict(_kernels.REASONS)
MIN_VERIFY_SAMPLES = 1000
CERTIFIED_EPS_M = 1e-9
"""Certified checks prove a clearance of at least this (m), not just of zero."""

BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]


def points_outside_map(world: World, pts: ArrayLike) -> BoolArray:
    """True where a point ``(..., 2)`` lies outside the map bounds."""
    p = np.asarray(pts, dtype=float)
    return np.asarray(((p < world.lo) | (p > world.hi)).any(axis=-1))


def _use_index(world: World, indexed: bool | None) -> bool:
    if indexed is None:
        return _grid.HAVE_NUMBA and world.index.enabled
    return bool(indexed)


def points_in_obstacles(world: World, pts: ArrayLike, *, indexed: bool | None = None
                        ) -> BoolArray:
    """True where a point ``(..., 2)`` is inside or on an obstacle, or within the world's
    safety margin of one (rectangles and polygons inclusive, circles ``d <= r + margin``).

    ``indexed``: look each point up in the world's grid index (compiled; the default when numba
    is installed and the world has an index), or test every obstacle (``False``: the
    vectorised brute-force reference). Both give the same answers."""
    p = np.asarray(pts, dtype=float)
    if _use_index(world, indexed):
        flat = np.array(p.reshape(-1, 2), order="C")  # writable: one compiled specialisation
        out = np.empty(flat.shape[0], dtype=bool)
        obs = obstacle_rows(world)
        _grid.points_hit(flat, obs, world.index.geo, world.index.gidx, out,
                         _grid.pieces_flag(obs[3]))
        return out.reshape(p.shape[:-1])
    hit = np.zeros(p.shape[:-1], dtype=bool)
    flat = p.reshape(-1, 2)
    chunk = _chunk(world)
    flat_hit = hit.reshape(-1)
    obs = obstacle_rows(world)
    for a in range(0, flat.shape[0], chunk):  # bounded memory: points x obstacles per block
        flat_hit[a : a + chunk] = _reference.points_hit(flat[a : a + chunk], obs)
    return hit


def points_collide(world: World, pts: ArrayLike) -> BoolArray:
    """True where a point ``(..., 2)`` is outside the map or inside/on an obstacle."""
    return points_outside_map(world, pts) | points_in_obstacles(world, pts)


def clearance(world: World, pts: ArrayLike, *, indexed: bool | None = None) -> FloatArray:
    """Signed distance (m) from each point ``(..., 2)`` to the nearest true obstacle (the
    safety margin not included: a point collides where this is ``<= world.margin``): positive
    outside, zero on a boundary, negative inside (inside a polygon, minus the depth into its
    convex piece). ``inf`` when the map has no obstacles. Exact; the map border is not an
    obstacle here.

    ``indexed`` as in :func:`points_in_obstacles`: a ring search over the grid cells around each
    point (it stops once no unseen obstacle can be nearer), or every obstacle (``False``)."""
    p = np.asarray(pts, dtype=float)
    rows = (rect_rows(world), circle_radii(world), np.array(world.piece_verts, order="C"),
            np.array(world.piece_start))
    if _use_index(world, indexed):
        flat = np.array(p.reshape(-1, 2), order="C")
        out = np.empty(flat.shape[0])
        _grid.clearance_points(flat, *rows, world.index.geo, world.index.gidx, out,
                               _grid.pieces_flag(rows[3]))
        return out.reshape(p.shape[:-1])
    best = np.full(p.shape[:-1], np.inf)
    flat = p.reshape(-1, 2)
    flat_best = best.reshape(-1)
    chunk = _chunk(world)
    for a in range(0, flat.shape[0], chunk):
        flat_best[a : a + chunk] = _reference.signed_distance(flat[a : a + chunk], *rows)
    return best


def _chunk(world: World) -> int:
    """Points per block of the brute-force paths: about 4 M point-obstacle pairs."""
    return max(1, 4_000_000 // max(world.n_ids, 1))


def sample_parameters(samples: int) -> FloatArray:
    """The paper's sample parameters ``t_k = k / N``, ``k = 0..N`` (shape ``(N + 1,)``)."""
    if samples < 1:
        raise ValueError(f"number of samples must be >= 1, got {samples!r}")
    return np.linspace(0.0, 1.0, samples + 1)


@dataclass(frozen=True, eq=False)
class SegmentChecker:
    """The paper's sampled segment check over a fixed world, precomputed for speed.

    Parameters
    ----------
    world : World
        The planning world (obstacles already inflated by any safety margin).
    samples : int
        ``N``: the segment is tested at ``t_k = k/N``, ``k = 0..N`` (paper default 30).
    kappa_max : float
        Curvature limit (1/m), paper default 0.5.
    backend : {"auto", "numba", "numpy"}
        ``auto`` uses the compiled kernel when numba is installed.
    mode : {"sampled", "certified"}
        ``sampled``: the paper's check at ``t_k = k/N`` (misses what lies between samples).
        ``certified``: a proof over the whole segment (:mod:`flypath.checking.certified`): an
        accepted segment never touches an obstacle or leaves the map, and its curvature is
        ``<= kappa_max`` everywhere; ``samples`` is not used.
    tolerance : float
        ``certified`` only: a free segment may be rejected only when it passes within this
        distance (m) of an obstacle or of the map border. Accepted segments keep at least
        :data:`CERTIFIED_EPS_M` (1e-9 m) from every obstacle, so no proof rests on a rounding
        tie.
    indexed : bool
        Look obstacles up in the world's grid index (:attr:`World.index`, the default) or test
        every obstacle (``False``: brute force, same answers, for comparison). The ``numpy``
        backend is always brute force.

    Examples
    --------
    >>> from flypath.world import World
    >>> w = World.from_obstacles([0, 0], [10, 10])
    >>> SegmentChecker(w).check([[1, 1], [2, 2], [3, 3], [4, 4]])
    0
    """

    world: World
    samples: int = 30
    kappa_max: float = 0.5
    backend: str = "auto"
    mode: str = "sampled"
    tolerance: float = 1e-3
    indexed: bool = True
    _basis: FloatArray = field(init=False, repr=False)
    _bounds: FloatArray = field(init=False, repr=False)
    _kernel: object = field(init=False, repr=False)
    _call_args: tuple[Any, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.kappa_max > 0:
            raise ValueError(f"kappa_max must be > 0, got {self.kappa_max!r}")
        if self.mode not in ("sampled", "certified"):
            raise ValueError(f"mode must be 'sampled' or 'certified', got {self.mode!r}")
        if not (math.isfinite(self.tolerance) and self.tolerance > 0):
            raise ValueError(f"tolerance must be a finite number > 0 (m), got {self.tolerance!r}")
        t = sample_parameters(self.samples)
        basis = np.ascontiguousarray(
            np.vstack([bezier.bernstein_matrix(t, r) for r in (0, 1, 2)])
        )
        w = self.world
        bounds = np.array([w.lo[0], w.lo[1], w.hi[0], w.hi[1]], dtype=float)
        object.__setattr__(self, "_basis", basis)
        object.__setattr__(self, "_bounds", bounds)
        object.__setattr__(self, "_call_args", self._make_args())
        if self.mode == "certified":
            pieces = self._call_args[-1]  # the variant of the kernel these rows call
            object.__setattr__(self, "_kernel", certified.get_kernel(self.backend, pieces))
        else:
            object.__setattr__(self, "_kernel", _kernels.get_kernel(self.backend))
        if _grid.HAVE_NUMBA:
            # the point queries (start/goal checks, verification) loaded too
            _grid.warm(_grid.pieces_flag(w.piece_start))

    def _args(self) -> tuple[Any, ...]:
        return self._call_args

    def _make_args(self) -> tuple[Any, ...]:
        # the compiled kernels look obstacles up in the world's grid index; the numpy backend
        # is the brute-force reference and gets the "no index" value
        if self.backend == "numpy" or not self.indexed:
            grid = self.world.no_index()  # without building the world's grid
        else:
            grid = self.world.index
        if self.mode == "certified":
            # obstacles grown by CERTIFIED_EPS_M beyond the margin, so that a proof never
            # rests on a floating-point tie: an accepted segment keeps that far from every
            # obstacle's offset (the map border is not an obstacle: a point on it is inside)
            obs = obstacle_rows(self.world, extra_margin=CERTIFIED_EPS_M)
            return (self._bounds, obs, grid.geo, grid.gidx, float(self.kappa_max),
                    self.tolerance**2, certified.pieces_flag(obs[3]))
        return (self._basis, self._bounds, obstacle_rows(self.world), grid.geo, grid.gidx,
                self.kappa_max**2)

    def check(self, ctrl: ArrayLike) -> int:
        """Reason code for one segment ``(4, 2)``: ``OK`` (0), ``OUT_OF_MAP``, ``COLLISION`` or
        ``CURVATURE`` (checked in that order)."""
        c = np.ascontiguousarray(ctrl, dtype=float)
        if c.shape != (4, 2):
            raise ValueError(f"expected one segment of shape (4, 2), got {c.shape}")
        return int(self._kernel(c, *self._args()))  # type: ignore[operator]

    def kernel(self) -> tuple[Any, tuple[Any, ...]]:
        """``(fn, args)`` for planners' hot loops: ``fn(ctrl, *args)`` is :meth:`check` without
        the argument conversion (``ctrl`` must be a C-contiguous float64 ``(4, 2)`` array)."""
        return self._kernel, self._args()

    def segment_is_free(self, ctrl: ArrayLike) -> bool:
        """True when the segment passes the sampled collision *and* curvature checks."""
        return self.check(ctrl) == OK

    def check_batch(self, ctrls: ArrayLike) -> NDArray[np.int8]:
        """Reason codes ``(m,)`` for a batch ``(m, 4, 2)`` (same answers as :meth:`check`);
        the sampled mode is vectorised over segments, samples and obstacles."""
        c = np.asarray(ctrls, dtype=float)
        if c.ndim != 3 or c.shape[1:] != (4, 2):
            raise ValueError(f"expected segments of shape (m, 4, 2), got {c.shape}")
        if self.mode == "certified":
            args = self._args()
            return np.array([self._kernel(np.ascontiguousarray(s), *args)  # type: ignore
                             for s in c], dtype=np.int8)
        k = self.samples + 1
        v = np.einsum("kj,mjd->mkd", self._basis, c)
        p, d1, d2 = v[:, :k], v[:, k : 2 * k], v[:, 2 * k :]
        codes = np.zeros(c.shape[0], dtype=np.int8)
        out = points_outside_map(self.world, p).any(axis=1)
        hit = points_in_obstacles(self.world, p).any(axis=1)
        cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
        s2 = d1[..., 0] ** 2 + d1[..., 1] ** 2
        bad_k = ((s2 <= 0) | (cross * cross > self.kappa_max**2 * s2**3)).any(axis=1)
        codes[bad_k] = CURVATURE
        codes[hit] = COLLISION
        codes[out] = OUT_OF_MAP
        return codes


@dataclass(frozen=True)
class Verification:
    """Result of :func:`verify_path` on exact geometry."""

    collides: bool
    """True when any dense sample is outside the map, in an obstacle, or within the safety
    margin of one."""
    out_of_map: bool
    min_clearance_m: float
    """Smallest signed clearance to the true obstacles over the dense samples (negative:
    penetration depth); the route keeps the margin where this is above ``margin_m``."""
    kappa_max: float
    """Largest curvature over the dense samples (inside segments; joints not included)."""
    first_hit_segment: int | None = None
    first_hit_point: tuple[float, float] | None = None
    samples_per_segment: int = 0
    margin_m: float = 0.0
    """The safety margin the route was checked with (the world's)."""
    min_zone_clearance_m: float = math.inf
    """Where the world has no-fly zones or a keep-in boundary: the smallest clearance to
    them (``min_clearance_m`` is then to the obstacles alone); ``inf`` otherwise."""

    @property
    def ok(self) -> bool:
        return not self.collides


def verify_path(world: World, segments: ArrayLike, samples: int = 2000) -> Verification:
    """Check a chain of cubic segments ``(m, 4, 2)`` on exact geometry by dense resampling.

    ``samples`` parameters per segment (at least :data:`MIN_VERIFY_SAMPLES`), uniformly in
    ``t``, against the exact obstacles of ``world`` and their offsets by its safety margin;
    the clearance is to the true obstacles. The map's bounds are closed: a segment whose four
    control points lie within them lies within them (convex hull, as the certified check
    proves it), whatever the rounding of its samples; other segments are judged by their
    samples. Memory is bounded by processing the segments in
    chunks.
    """
    if samples < MIN_VERIFY_SAMPLES:
        raise ValueError(f"verification needs >= {MIN_VERIFY_SAMPLES} samples per segment, "
                         f"got {samples}")
    segs = np.asarray(segments, dtype=float)
    if segs.ndim != 3 or segs.shape[1:] != (4, 2):
        raise ValueError(f"expected segments of shape (m, 4, 2), got {segs.shape}")
    t = np.linspace(0.0, 1.0, samples + 1)
    collides = out = False
    first_seg: int | None = None
    first_pt: tuple[float, float] | None = None
    min_clear = min_zone = math.inf
    buildings, zones = world, None
    if world.has_zones:  # clearances to obstacles and to zones apart
        buildings, zones = world.of_kinds("obstacle"), world.of_kinds("zone", "outside")
    kmax = 0.0
    chunk = max(1, 200_000 // (samples + 1))
    for start in range(0, segs.shape[0], chunk):
        block = segs[start : start + chunk]
        pts = bezier.evaluate(block, t)  # (b, k, 2)
        # a segment whose control points all lie in the (convex) map lies in it: its samples'
        # rounding (1e-14 m beyond an edge the route runs along) is not leaving the map
        hull_in = np.asarray(((block >= world.lo) & (block <= world.hi)).all(axis=(1, 2)))
        outside = points_outside_map(world, pts) & ~hull_in[:, None]
        inside = points_in_obstacles(world, pts)
        bad = outside | inside
        if bad.any() and first_seg is None:
            i, j = np.argwhere(bad)[0]
            first_seg = int(start + i)
            first_pt = (float(pts[i, j, 0]), float(pts[i, j, 1]))
        collides |= bool(bad.any())
        out |= bool(outside.any())
        if block.shape[0]:
            min_clear = min(min_clear, float(clearance(buildings, pts).min()))
            if zones is not None:
                min_zone = min(min_zone, float(clearance(zones, pts).min()))
            k = bezier.curvature(block, t)
            kmax = max(kmax, float(np.max(k)))
    return Verification(
        collides=collides,
        out_of_map=out,
        min_clearance_m=float(min_clear),
        kappa_max=kmax,
        first_hit_segment=first_seg,
        first_hit_point=first_pt,
        samples_per_segment=samples,
        margin_m=world.margin,
        min_zone_clearance_m=float(min_zone),
    )
