"""A uniform-grid spatial index over the obstacles, so that a check touches only nearby ones.

The map is cut into square cells of side ``cell`` (by default ``sqrt(area / n)`` for ``n``
obstacles: about one obstacle per cell); every obstacle is registered in each cell its bounding
box meets (boxes padded by ``1e-6 + 1e-9 |coordinates|`` m, so that floating-point rounding in
the tests never reaches an unregistered cell). Cells are stored as CSR arrays
(:mod:`flypath.spatial.grid`). This module knows boxes, not obstacles: the world builds its
index from its obstacles' boxes (:attr:`flypath.world.World.index`).

Queries:

* a **box** query (a segment's control-point box, the box of a straight edge) returns every
  obstacle registered in a cell the box meets, once: a superset of the obstacles that touch the
  box, so a check run over that subset gives exactly the answer of the brute-force check over
  all obstacles (a cubic lies in the convex hull of its control points, which lies in their box);
* a **point** query looks at the point's own cell only (an obstacle containing the point is
  registered there);
* **clearance** searches rings of cells outwards until no unseen obstacle can be nearer.

Why a uniform grid and not an R-tree (shapely's STRtree): the queries come one at a time from
compiled planner loops, where a grid lookup is a few integer operations and needs no Python
call; obstacle sizes in a city are similar, which is the case a grid handles best.

Examples
--------
Two boxes on a 100 m map: with 25 m cells, a box query near the first meets only its cells;
with the default cell (``sqrt(100 * 100 / 2)``, about 71 m) one cell holds both, and the query
returns the superset.

>>> boxes = np.array([[10.0, 10.0, 20.0, 20.0], [70.0, 70.0, 80.0, 80.0]])
>>> GridIndex.from_boxes(boxes, 2, [0, 0], [100, 100], cell=25).query_box(0, 0, 30, 30).tolist()
[0]
>>> GridIndex.from_boxes(boxes, 2, [0, 0], [100, 100]).query_box(0, 0, 30, 30).tolist()
[0, 1]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flypath.spatial import grid as _grid

__all__ = ["GridIndex"]

MAX_CELLS_PER_OBSTACLE = 4
MAX_CELLS_PER_AXIS = 4096


def box_cells(boxes: NDArray[np.float64], geo: NDArray[np.float64], nx: int, ny: int
              ) -> tuple[NDArray[np.int64], ...]:
    """The cells ``(ix0, ix1, iy0, iy1)`` each box ``(n, 4)`` is registered in, on the grid
    ``geo`` of ``nx`` by ``ny`` cells (padded a hair, so a box on a cell's edge is in both)."""
    pad = 1e-6 + 1e-9 * np.abs(boxes).max(axis=1, initial=0.0)
    x0, y0, inv = geo[0], geo[1], geo[2]
    with np.errstate(invalid="ignore"):
        ix0 = np.clip(np.floor((boxes[:, 0] - pad - x0) * inv), 0, nx - 1).astype(np.int64)
        ix1 = np.clip(np.floor((boxes[:, 2] + pad - x0) * inv), 0, nx - 1).astype(np.int64)
        iy0 = np.clip(np.floor((boxes[:, 1] - pad - y0) * inv), 0, ny - 1).astype(np.int64)
        iy1 = np.clip(np.floor((boxes[:, 3] + pad - y0) * inv), 0, ny - 1).astype(np.int64)
    return ix0, ix1, iy0, iy1


@dataclass(frozen=True, eq=False)
class GridIndex:
    """The arrays the compiled checks take (``geo``, ``gidx``; layout in
    :mod:`flypath.spatial.grid`) and what they describe. Treat them as read-only (they are
    left writable because numba compiles read-only arrays as another type)."""

    geo: NDArray[np.float64]
    gidx: NDArray[np.int64]

    @property
    def enabled(self) -> bool:
        """False for the *no index* value (every query returns every obstacle)."""
        return bool(self.gidx[0] > 0)

    @property
    def shape(self) -> tuple[int, int]:
        """Cells ``(nx, ny)``."""
        return int(self.gidx[0]), int(self.gidx[1])

    @property
    def cell(self) -> float:
        """Cell side (m)."""
        return float(self.geo[3])

    @property
    def n_obstacles(self) -> int:
        return int(self.gidx[2])

    def query_box(self, x0: float, y0: float, x1: float, y1: float) -> NDArray[np.int64]:
        """Ids (rectangles first, then circles) of the obstacles that may meet the box: every
        one that does, and possibly some that do not."""
        out = np.empty(self.n_obstacles, dtype=np.int64)
        n = _grid.gather(self.geo, self.gidx, float(x0), float(y0), float(x1), float(y1), out)
        return np.sort(out[:n])

    def query_boxes(self, boxes: NDArray[np.float64]) -> NDArray[np.int64]:
        """Ids of the obstacles registered in a cell one of the ``boxes`` ``(k, 4)`` meets
        (every one that meets a box, and possibly some that do not), each once, sorted;
        vectorised (what :meth:`query_box` gives for each box, together)."""
        if not self.enabled:
            return np.arange(self.n_obstacles, dtype=np.int64)
        b = np.ascontiguousarray(np.asarray(boxes, dtype=float).reshape(-1, 4))
        return _grid.boxes_items(self.geo, self.gidx, b)  # type: ignore[no-any-return]

    def query_points(self, pts: NDArray[np.float64]) -> NDArray[np.int64]:
        """Ids of the obstacles registered in the cells of the points ``(k, 2)`` (every one
        whose box holds a point among them), each once, sorted."""
        if not self.enabled:
            return np.arange(self.n_obstacles, dtype=np.int64)
        p = np.ascontiguousarray(np.asarray(pts, dtype=float).reshape(-1, 2))
        return _grid.points_items(self.geo, self.gidx, p)  # type: ignore[no-any-return]

    @classmethod
    def none(cls, n_obstacles: int, n_rects: int) -> GridIndex:
        """The *no index* value: checks loop over all obstacles."""
        gidx = np.array([0, 0, n_obstacles, n_rects, 0, 0], dtype=np.int64)
        return cls(np.zeros(4), gidx)

    @classmethod
    def from_boxes(cls, boxes: NDArray[np.float64], n_rects: int, lo: NDArray[np.float64],
                   hi: NDArray[np.float64], cell: float | None = None,
                   cells_per_box: int = MAX_CELLS_PER_OBSTACLE) -> GridIndex:
        """Grid over the region ``[lo, hi]`` for boxes ``(n, 4)`` (``xmin, ymin, xmax, ymax``;
        the first ``n_rects`` are rectangles), of cells of side ``cell`` (default: about one box
        per cell) grown until there are at most ``cells_per_box * n + 16``. Boxes outside the
        region land in its edge cells."""
        b = np.asarray(boxes, dtype=float).reshape(-1, 4)
        n = b.shape[0]
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        size = np.maximum(hi - lo, 1e-9)
        if cell is None:
            cell = math.sqrt(float(size[0] * size[1]) / max(n, 1))
        if not (math.isfinite(cell) and cell > 0):
            raise ValueError(f"cell size must be a finite number > 0 (m), got {cell!r}")
        # keep the grid size proportional to the obstacle count
        while (math.ceil(size[0] / cell) * math.ceil(size[1] / cell)
               > cells_per_box * n + 16
               or max(size) / cell > MAX_CELLS_PER_AXIS):
            cell *= 1.25
        nx = max(1, math.ceil(size[0] / cell))
        ny = max(1, math.ceil(size[1] / cell))
        geo = np.array([lo[0], lo[1], 1.0 / cell, cell])
        ix0, ix1, iy0, iy1 = box_cells(b, geo, nx, ny)
        return cls(geo, _grid.pack(ix0, ix1, iy0, iy1, nx, ny, n_rects))

