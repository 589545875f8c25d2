r"""``theta-rrt``: Theta-RRT (Palmieri, Koenig & Arras, ICRA 2016), holonomic straight-edge form.

Two stages:

1. **Theta\*** (Nash, Daniel, Koenig & Felner 2007), any-angle search on an occupancy grid of
   the map. Cells are squares of ``cell`` metres from the map's lower corner; a cell is
   **occupied when its closed square touches an obstacle** (rectangles and circles tested
   exactly, vectorised over the grid), so the grid is conservative: a segment that stays in
   free cells touches no obstacle. Nodes are cell centres, except that the start's and the
   goal's cells stand at the exact start and goal. Line of sight between two nodes walks the
   cells the segment crosses (Amanatides–Woo; where it passes exactly through a cell corner
   both side cells must be free too). From each expanded node ``s``, a neighbour ``s'`` (8
   neighbours) takes ``parent(s)`` as its parent when ``parent(s)`` sees ``s'``, and ``s``
   otherwise; the heuristic is the Euclidean distance to the goal. The search is compiled
   (:func:`flypath._jit.kernel`; a 100 x 100 grid takes about a millisecond).
   ``any_angle=False`` in :func:`grid_search` gives the 8-connected grid A* (same grid, same
   line-of-sight rule for each move), the reference the tests compare with.
2. **RRT guided by the Theta\* path**: as ``rrt`` (exact straight-edge checks, goal
   connection within ``d_max``, no rewiring), but a sample is drawn with probability
   ``guide_prob`` at a uniform arc-length position along the Theta\* path, offset sideways
   (along the path's normal) uniformly in ``[-W/2, W/2]`` (``W = corridor_width``), clipped to
   the map; the other samples are uniform in the map. When Theta\* finds no path (start or goal
   cell occupied, or no grid route), every sample is uniform and ``stats["guide"]`` says so.

Timing: the grid and Theta\* run inside the planning time and count in ``tree_ms``; they are
also reported alone in ``stats["theta_star_ms"]``. ``bezier_ms = 0``.

Defaults: ``cell = 1 m``, ``guide_prob = 0.7`` and ``corridor_width = 8 m`` — a corridor a
few cells wider than the grid's conservatism leaves RRT room to go around what the grid
blocks, and 30 % uniform samples keep it probabilistically complete when the guide is poor.
Measured on medium (50 seeds, first route): 127.7 +- 9.3 m in 1.3 ms (median; Theta* about
0.5 ms of it); ``guide_prob = 0.5``: 131.1 +- 12.0 m; ``0.9``: 123.5 +- 3.9 m;
``corridor_width = 4``: 127.2 +- 11.0 m; ``16``: 131.9 +- 8.9 m. The paper's row:
133.4 +- 8.9 m.

Straight edges cannot honour ``start_heading`` / ``goal_heading`` (OptionError).
"""

from __future__ import annotations

import functools
import heapq
import math
import time
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from flypath._jit import kernel
from flypath.limits import check_limit
from flypath.planners.base import (
    Budget,
    PlanResult,
    Problem,
    check_positive,
    check_probability,
    register_planner,
)
from flypath.planners.rrt import STRAIGHT, grow_rrt, start_straight, straight_result
from flypath.planners.search import Corridor, Draw
from flypath.world.obstacles import Polygon, World

__all__ = ["ThetaRRTOptions", "ThetaRRT", "OccupancyGrid", "occupancy_grid", "grid_search",
           "line_of_sight"]


@dataclass(frozen=True)
class ThetaRRTOptions:
    """Options of ``theta-rrt``.

    Attributes
    ----------
    step : float
        ``d_max`` (m): the longest RRT edge (20 m).
    cell : float
        Grid cell size (m) of the Theta* stage (1 m).
    guide_prob : float
        Probability that a sample is drawn along the Theta* path (0.7).
    corridor_width : float
        ``W`` (m): full width of the sampling corridor around the Theta* path (8 m).
    """

    step: float = 20.0
    cell: float = 1.0
    guide_prob: float = 0.7
    corridor_width: float = 8.0

    def __post_init__(self) -> None:
        check_positive("step", self.step, "m")
        check_positive("cell", self.cell, "m")
        check_probability("guide_prob", self.guide_prob)
        check_positive("corridor_width", self.corridor_width, "m", allow_zero=True)


# -- occupancy grid ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """``occupied`` ``(nx, ny)`` (index ``[i, j]``: cell ``[lo + i c, lo + (i+1) c] x ...``)."""

    occupied: NDArray[np.bool_]
    lo: NDArray[np.float64]
    cell: float

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.occupied.shape[0]), int(self.occupied.shape[1])

    def cell_of(self, p: NDArray[np.float64]) -> tuple[int, int]:
        """The cell holding point ``p`` (a point on a cell border goes to the upper cell,
        except on the map's upper border)."""
        nx, ny = self.shape
        i = min(max(int(math.floor((p[0] - self.lo[0]) / self.cell)), 0), nx - 1)
        j = min(max(int(math.floor((p[1] - self.lo[1]) / self.cell)), 0), ny - 1)
        return i, j

    def centers(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Cell-centre coordinates ``(nx,)`` and ``(ny,)``."""
        nx, ny = self.shape
        return (self.lo[0] + (np.arange(nx) + 0.5) * self.cell,
                self.lo[1] + (np.arange(ny) + 0.5) * self.cell)


def occupancy_grid(world: World, cell: float) -> OccupancyGrid:
    """Cells of ``cell`` metres covering the map; a cell is occupied when its closed square
    comes within the world's safety margin of an obstacle (rectangles: the square overlaps the
    rectangle grown by the margin; disc: distance from the centre to the square ``<= r +
    margin``; polygon: distance to the footprint ``<= margin``), or reaches beyond the map's
    upper border (when the map is not a whole number of cells)."""
    size = world.hi - world.lo
    m = world.margin
    nx = max(1, math.ceil(float(size[0]) / cell - 1e-9))
    ny = max(1, math.ceil(float(size[1]) / cell - 1e-9))
    check_limit("grid_cells", nx * ny, field="cell", shown=f"{nx} x {ny} cells of {cell:g} m")
    x0 = world.lo[0] + np.arange(nx) * cell
    y0 = world.lo[1] + np.arange(ny) * cell
    x1 = x0 + cell
    y1 = y0 + cell
    occ = np.zeros((nx, ny), dtype=bool)
    for rmin, rmax in zip(world.rect_min - m, world.rect_max + m, strict=True):
        ox = (x0 <= rmax[0]) & (x1 >= rmin[0])
        oy = (y0 <= rmax[1]) & (y1 >= rmin[1])
        occ |= ox[:, None] & oy[None, :]
    for c, r in zip(world.circle_center, world.circle_radius + m, strict=True):
        dx = np.maximum(np.maximum(x0 - c[0], c[0] - x1), 0.0)
        dy = np.maximum(np.maximum(y0 - c[1], c[1] - y1), 0.0)
        occ |= (dx[:, None] ** 2 + dy[None, :] ** 2) <= r * r
    for o in world.obstacles:
        if not isinstance(o, Polygon):
            continue
        bx0, by0, bx1, by1 = o.bounds
        i = np.flatnonzero((x0 <= bx1 + m) & (x1 >= bx0 - m))
        j = np.flatnonzero((y0 <= by1 + m) & (y1 >= by0 - m))
        if not (i.size and j.size):
            continue
        ii, jj = np.meshgrid(i, j, indexing="ij")
        squares = shapely.box(x0[ii], y0[jj], x1[ii], y1[jj])
        occ[ii, jj] |= shapely.dwithin(squares, o.geometry(), m) if m > 0 else \
            shapely.intersects(squares, o.geometry())
    occ[x1 > world.hi[0] + 1e-9, :] = True
    occ[:, y1 > world.hi[1] + 1e-9] = True
    return OccupancyGrid(occ, np.asarray(world.lo, dtype=float), float(cell))


# -- Theta* (compiled) ------------------------------------------------------------------------


@kernel
def _los(occ, ax, ay, bx, by):  # type: ignore[no-untyped-def]
    """Line of sight in grid units (cell (i, j) is [i, i+1] x [j, j+1]): every cell the segment
    crosses is free; at an exact corner crossing both side cells must be free too."""
    nx = occ.shape[0]
    ny = occ.shape[1]
    i = min(max(int(math.floor(ax)), 0), nx - 1)
    j = min(max(int(math.floor(ay)), 0), ny - 1)
    ie = min(max(int(math.floor(bx)), 0), nx - 1)
    je = min(max(int(math.floor(by)), 0), ny - 1)
    dx = bx - ax
    dy = by - ay
    if dx > 0.0:
        sx = 1
        tdx = 1.0 / dx
        tmx = (i + 1 - ax) * tdx
    elif dx < 0.0:
        sx = -1
        tdx = -1.0 / dx
        tmx = (ax - i) * tdx
    else:
        sx = 0
        tdx = math.inf
        tmx = math.inf
    if dy > 0.0:
        sy = 1
        tdy = 1.0 / dy
        tmy = (j + 1 - ay) * tdy
    elif dy < 0.0:
        sy = -1
        tdy = -1.0 / dy
        tmy = (ay - j) * tdy
    else:
        sy = 0
        tdy = math.inf
        tmy = math.inf
    steps = abs(ie - i) + abs(je - j) + 2
    for _ in range(steps):
        if occ[i, j]:
            return False
        if i == ie and j == je:
            return True
        if tmx < tmy:
            i += sx
            tmx += tdx
        elif tmy < tmx:
            j += sy
            tmy += tdy
        else:  # exactly through a corner
            if (0 <= i + sx < nx and occ[i + sx, j]) or (0 <= j + sy < ny and occ[i, j + sy]):
                return False
            i += sx
            j += sy
            tmx += tdx
            tmy += tdy
        if i < 0 or j < 0 or i >= nx or j >= ny:
            return False
    return False


@kernel
def _search(occ, px, py, start, goal, any_angle):  # type: ignore[no-untyped-def]
    """Theta* (``any_angle``) or 8-connected A* over cells; ``px``, ``py`` ``(nx*ny,)`` node
    positions in grid units; returns the parent array (-1: not reached) and the g-values."""
    nx = occ.shape[0]
    ny = occ.shape[1]
    total = nx * ny
    g = np.full(total, np.inf)
    parent = np.full(total, -1, dtype=np.int64)
    closed = np.zeros(total, dtype=np.bool_)
    gxp = px[goal]
    gyp = py[goal]
    g[start] = 0.0
    parent[start] = start
    heap = [(math.hypot(px[start] - gxp, py[start] - gyp), start)]
    while len(heap) > 0:
        _, s = heapq.heappop(heap)
        if closed[s]:
            continue
        closed[s] = True
        if s == goal:
            break
        si = s // ny
        sj = s % ny
        ps = parent[s]
        for di in range(-1, 2):
            for dj in range(-1, 2):
                if di == 0 and dj == 0:
                    continue
                ti = si + di
                tj = sj + dj
                if ti < 0 or tj < 0 or ti >= nx or tj >= ny:
                    continue
                t = ti * ny + tj
                if closed[t] or occ[ti, tj]:
                    continue
                if any_angle and ps != s and _los(occ, px[ps], py[ps], px[t], py[t]):
                    cand = g[ps] + math.hypot(px[t] - px[ps], py[t] - py[ps])
                    par = ps
                elif _los(occ, px[s], py[s], px[t], py[t]):
                    cand = g[s] + math.hypot(px[t] - px[s], py[t] - py[s])
                    par = s
                else:
                    continue
                if cand < g[t]:
                    g[t] = cand
                    parent[t] = par
                    heapq.heappush(heap, (cand + math.hypot(px[t] - gxp, py[t] - gyp), t))
    return parent, g


def line_of_sight(grid: OccupancyGrid, a: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
    """True when the segment ``a -> b`` (metres) crosses free cells only (see :func:`_los`)."""
    ga = (np.asarray(a, dtype=float) - grid.lo) / grid.cell
    gb = (np.asarray(b, dtype=float) - grid.lo) / grid.cell
    return bool(_los(grid.occupied, float(ga[0]), float(ga[1]), float(gb[0]), float(gb[1])))


def grid_search(
    grid: OccupancyGrid, start: NDArray[np.float64], goal: NDArray[np.float64],
    any_angle: bool = True,
) -> NDArray[np.float64] | None:
    """The Theta* (or, with ``any_angle=False``, 8-connected A*) path ``(k, 2)`` in metres from
    ``start`` to ``goal``, or ``None`` when the start or goal cell is occupied or no grid route
    exists. Inner vertices are cell centres."""
    nx, ny = grid.shape
    si, sj = grid.cell_of(start)
    gi, gj = grid.cell_of(goal)
    occ = grid.occupied
    if occ[si, sj] or occ[gi, gj]:
        return None
    cx = np.arange(nx) + 0.5
    cy = np.arange(ny) + 0.5
    px = np.repeat(cx, ny)
    py = np.tile(cy, nx)
    s = si * ny + sj
    t = gi * ny + gj
    gs = (np.asarray(start, dtype=float) - grid.lo) / grid.cell
    gg = (np.asarray(goal, dtype=float) - grid.lo) / grid.cell
    px[s], py[s] = gs
    px[t], py[t] = gg
    parent, _ = _search(occ, px, py, s, t, any_angle)
    if parent[t] < 0:
        return None
    chain = [t]
    while chain[-1] != s:
        chain.append(int(parent[chain[-1]]))
    idx = np.array(chain[::-1], dtype=np.int64)
    return np.column_stack([px[idx], py[idx]]) * grid.cell + grid.lo


@functools.cache
def _warm() -> None:
    """Load (or compile, on the first run ever) the search once per process, outside the
    planning time."""
    occ = np.zeros((2, 2), dtype=bool)
    _search(occ, np.array([0.5, 0.5, 1.5, 1.5]), np.array([0.5, 1.5, 0.5, 1.5]), 0, 3, True)


def guided_sampler(problem: Problem, path: NDArray[np.float64] | None, prob: float,
                   width: float, gen: np.random.Generator) -> Draw:
    """Samples along ``path`` with probability ``prob`` (uniform arc length, sideways offset
    uniform in ``[-width/2, width/2]``, clipped to the map), uniform in the map otherwise."""
    lo = problem.world.lo
    hi = problem.world.hi
    size = hi - lo
    corridor = Corridor.of(path) if path is not None else None
    if corridor is None:
        prob = 0.0

    def draw(k: int) -> NDArray[np.float64]:
        u = gen.random((k, 5))
        pts = lo + u[:, :2] * size
        if prob > 0.0:
            assert corridor is not None
            guided = u[:, 2] < prob
            pts[guided] = np.clip(corridor.points(u[guided, 3], u[guided, 4], width), lo, hi)
        return pts

    return draw


def _guide_stats(guide: NDArray[np.float64] | None) -> dict[str, object]:
    if guide is None:
        return {"guide": "none: Theta* found no grid path; all samples uniform",
                "guide_length_m": math.nan}
    return {"guide": "theta*", "guide_length_m": float(np.hypot(*np.diff(guide, axis=0).T).sum()),
            "guide_path": guide.tolist()}


@register_planner("theta-rrt", "Theta-RRT (Palmieri, Koenig & Arras 2016): RRT sampling a "
                  "corridor around a Theta* any-angle grid path", ThetaRRTOptions, STRAIGHT)
class ThetaRRT:
    """Theta-RRT. See the module docstring."""

    name = "theta-rrt"

    def __init__(self, options: ThetaRRTOptions | None = None) -> None:
        self.options = options or ThetaRRTOptions()

    def solve(self, problem: Problem, *, budget: Budget | None = None,
              rng: int | np.random.Generator | np.random.SeedSequence | None = None
              ) -> PlanResult:
        opts = self.options
        _warm()  # the grid search loaded before the clock starts
        search, lines = start_straight(self, problem, budget, rng)
        if search.early is not None:
            return search.early
        grid = occupancy_grid(problem.world, float(opts.cell))
        guide = grid_search(grid, problem.start, problem.goal, any_angle=True)
        guide_ns = time.perf_counter_ns() - search.clock.t_start
        draw = guided_sampler(problem, guide, float(opts.guide_prob),
                              float(opts.corridor_width), search.gen)
        tree = grow_rrt(search, lines, float(opts.step), draw)
        stats = {"theta_star_ms": guide_ns * 1e-6, "grid_shape": list(grid.shape),
                 **_guide_stats(guide)}
        segments, message = None, ""
        if search.best is not None:
            segments = tree.segments(tree.path(search.best))
            message = (f"route of {len(segments)} segments, {search.best_length:.1f} m, after "
                       f"{search.clock.iterations} iterations (Theta* guide "
                       f"{stats['guide_length_m']:.1f} m)")
        return straight_result(search, tree, segments, message, stats, extra_ns=(guide_ns, 0))
