"""Scenario generators: city districts at scale, and random scenes like the paper's 100 m maps.

Both return a validated :class:`~flypath.world.Scenario` (built through
:func:`~flypath.world.scenario_from_dict`, footprints kept as they are) and are reproducible:
the same arguments and seed give the same scene. They are registered by name in
:data:`GENERATORS` (``flypath generate KIND``).

``city``
    A street grid: streets ``street`` m wide every ``block + street`` m, along both axes, the
    first one along the map's west and south edges. Each ``block`` x ``block`` m block is cut
    into 1-3 x 1-3 lots; a lot holds a building set back 1-4 m from the lot's edges (so lots in
    a block are separated by 2-8 m passages), or nothing (a yard, 8 % of lots). Buildings are
    rectangles (80 %), round towers (circles, 10 %) or irregular footprints (polygons, 10 %: a
    turned rectangle, a pentagon, an L or a block around a courtyard). With ``angle`` the whole
    grid is turned about the map's centre (every building a polygon then; those that do not
    fit in the map are left out). Start and goal are street crossings near opposite corners
    (which pair of corners is drawn at random), so the route crosses the whole district. The
    scene carries a safety margin (default 2 m,
    :data:`~flypath.world.importers.DEFAULT_MARGIN_M`).

``scene``
    The paper's setting: a 100 m x 100 m map, start (10, 10), goal (90, 90), with as many
    obstacles as the bundled scene of that density (low 5, medium 14, high 44): rectangles
    6-16 m a side and circles of radius 3-5 m, drawn uniformly, keeping 4 m clear of the start
    and the goal; a draw in which no route joins them is drawn again.

Examples
--------
>>> city = generate_city(size=300, block=60, street=12, seed=1)
>>> len(city.obstacles) > 20, city.lo, city.hi
(True, (0.0, 0.0), (300.0, 300.0))
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flypath.errors import OptionError
from flypath.limits import check_limit
from flypath.world.importers import DEFAULT_MARGIN_M
from flypath.world.scenario import Scenario, scenario_from_dict
from flypath.world.shortest import lower_bound

__all__ = ["generate_city", "generate_scene", "GENERATORS", "DENSITY_COUNTS"]

DENSITY_COUNTS = {"low": 5, "medium": 14, "high": 44}
"""Obstacles per density, as in the bundled scenes."""

_YARD = 0.08
_CIRCLE = 0.10
_POLYGON = 0.10


def _rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def _positive(name: str, value: float, minimum: float = 0.0) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > minimum):
        raise OptionError(name, value, f"must be a finite number > {minimum:g} (m)")
    return v


def _cuts(gen: np.random.Generator, lo: float, hi: float) -> list[float]:
    """Cut ``[lo, hi]`` into 1-3 lots of random widths (each at least a quarter of the span)."""
    k = int(gen.integers(1, 4))
    w = gen.uniform(1.0, 2.0, k)
    edges = lo + (hi - lo) * np.concatenate([[0.0], np.cumsum(w) / w.sum()])
    return [float(e) for e in edges]


def _footprint(gen: np.random.Generator, bx0: float, by0: float, bx1: float, by1: float
               ) -> dict[str, Any]:
    """An irregular footprint inside the building box: a rectangle turned by up to 30 degrees,
    a pentagon, an L (a corner cut away) or a block around a courtyard, a quarter each."""
    cx, cy = 0.5 * (bx0 + bx1), 0.5 * (by0 + by1)
    hw, hh = 0.5 * (bx1 - bx0), 0.5 * (by1 - by0)
    holes: list[list[tuple[float, float]]] = []
    shape = gen.uniform()
    if shape < 0.25:  # a rectangle turned by up to 30 degrees, inside the lot
        a = gen.uniform(-math.pi / 6, math.pi / 6)
        c, s = abs(math.cos(a)), abs(math.sin(a))
        # the largest w x h rectangle of this aspect whose turned box fits hw x hh
        scale = min(hw / (c * hw + s * hh), hh / (s * hw + c * hh))
        w, h = hw * scale, hh * scale
        ca, sa = math.cos(a), math.sin(a)
        pts = [(cx + ca * u - sa * v, cy + sa * u + ca * v)
               for u, v in ((-w, -h), (w, -h), (w, h), (-w, h))]
    elif shape < 0.5:  # a pentagon with jittered radii, inside the ellipse of the lot
        ang = np.sort(gen.uniform(0, 2 * math.pi, 5) * 0.15 + np.arange(5) * 2 * math.pi / 5)
        rad = gen.uniform(0.75, 1.0, 5)
        pts = [(cx + hw * r * math.cos(t), cy + hh * r * math.sin(t))
               for r, t in zip(rad, ang, strict=True)]
    elif shape < 0.75:  # an L: the box with one corner cut away
        fx, fy = gen.uniform(0.35, 0.65, 2)
        corner = int(gen.integers(4))
        sx, sy = (1 if corner & 1 else -1), (1 if corner & 2 else -1)
        # in the box's frame, mirrored so the cut corner is at (+1, +1)
        unit = [(-1, -1), (1, -1), (1, 1 - 2 * fy), (1 - 2 * fx, 1 - 2 * fy), (1 - 2 * fx, 1),
                (-1, 1)]
        pts = [(cx + sx * u * hw, cy + sy * v * hh) for u, v in unit]
    else:  # a block around a courtyard (a plain block when too small for one)
        pts = [(bx0, by0), (bx1, by0), (bx1, by1), (bx0, by1)]
        f = gen.uniform(0.3, 0.45)
        if min(hw, hh) >= 6.0:
            holes = [[(cx - f * hw, cy - f * hh), (cx - f * hw, cy + f * hh),
                      (cx + f * hw, cy + f * hh), (cx + f * hw, cy - f * hh)]]
    out: dict[str, Any] = {"type": "polygon", "points": _rounded(pts)}
    if holes:
        out["holes"] = [_rounded(h) for h in holes]
    return out


def _rounded(pts: Any) -> list[list[float]]:
    return [[round(float(x), 3), round(float(y), 3)] for x, y in pts]


def _building(gen: np.random.Generator, x0: float, y0: float, x1: float, y1: float
              ) -> dict[str, Any] | None:
    kind = gen.uniform()
    if kind < _YARD:
        return None
    # set back 1-4 m from each side of the lot, keeping at least 3 m of building
    sx0, sy0, sx1, sy1 = gen.uniform(1.0, 4.0, 4)
    bx0, by0, bx1, by1 = x0 + sx0, y0 + sy0, x1 - sx1, y1 - sy1
    if bx1 - bx0 < 3.0 or by1 - by0 < 3.0:
        return None
    cx, cy = 0.5 * (bx0 + bx1), 0.5 * (by0 + by1)
    hw, hh = 0.5 * (bx1 - bx0), 0.5 * (by1 - by0)
    kind = (kind - _YARD) / (1.0 - _YARD)
    if kind < _CIRCLE:
        return {"type": "circle", "center": [round(cx, 3), round(cy, 3)],
                "radius": round(min(hw, hh), 3)}
    if kind < _CIRCLE + _POLYGON:
        return _footprint(gen, bx0, by0, bx1, by1)
    return {"type": "rect", "min": [round(bx0, 3), round(by0, 3)],
            "max": [round(bx1, 3), round(by1, 3)]}


def generate_city(size: float = 1000.0, block: float = 60.0, street: float = 12.0,
                  seed: int | np.random.Generator | None = None, *, angle: float = 0.0,
                  safety_margin: float = DEFAULT_MARGIN_M,
                  heights: tuple[float, float] | None = None) -> Scenario:
    """A city district ``size`` x ``size`` m (see the module docstring).

    Parameters
    ----------
    size : float
        Side of the square map (m), at least ``block + 2 street``.
    block : float
        Side of a block between streets (m), at least 10.
    street : float
        Street width (m), at least 4; start and goal are on street centre lines.
    seed : int or Generator, optional
        Randomness (same seed, same city).
    angle : float
        The street grid turned by this many degrees about the map's centre (buildings that do
        not fit in the map wholly are left out).
    safety_margin : float
        Written into the scene (m; default :data:`~flypath.world.importers.DEFAULT_MARGIN_M`).
    heights : (float, float), optional
        Building heights drawn uniformly from this range (m), after the layout (same streets).
    """
    size = _positive("size", size)
    check_limit("city_size", size, field="size")
    block = _positive("block", block, 10.0)
    street = _positive("street", street, 4.0)
    blocks = int(size // (block + street)) ** 2  # at least a building a block
    check_limit("obstacles", blocks, field="size", shown=f"{size:g} m: {blocks} blocks of "
                f"{block:g} m and {street:g} m streets")
    if size < block + 2 * street:
        raise OptionError("size", size, f"must be at least block + 2 street = "
                                        f"{block + 2 * street:g} m")
    if not (isinstance(angle, int | float) and math.isfinite(angle)):
        raise OptionError("angle", angle, "must be a finite number of degrees")
    if not (isinstance(safety_margin, int | float) and math.isfinite(safety_margin)
            and 0 <= safety_margin < street / 2):
        raise OptionError("safety-margin", safety_margin,
                          f"must be >= 0 and less than half the street ({street / 2:g} m)")
    _check_heights(heights)
    gen = _rng(seed)
    turn = _Turn(size, angle)
    period = block + street
    nblocks = int((turn.span - street) // period)
    obstacles: list[dict[str, Any]] = []
    for i in range(nblocks):
        for j in range(nblocks):
            x0, y0 = street + i * period, street + j * period
            xs = _cuts(gen, x0, x0 + block)
            ys = _cuts(gen, y0, y0 + block)
            for a in range(len(xs) - 1):
                for b in range(len(ys) - 1):
                    o = _building(gen, xs[a], ys[b], xs[a + 1], ys[b + 1])
                    if o is not None:
                        o = turn.place(o)
                    if o is not None:
                        obstacles.append(o)
    # street crossings: centre lines at street / 2 + k * period, k = 0..nblocks
    lines = np.asarray(street / 2 + period * np.arange(nblocks + 1), dtype=float)
    start, goal = turn.ends(gen, lines, street)
    if heights is not None:
        for o, h in zip(obstacles, gen.uniform(heights[0], heights[1], len(obstacles)),
                        strict=True):
            o["height"] = round(float(h), 2)
    turned = f", turned {angle:g} degrees" if angle else ""
    data = {
        "name": f"city-{size:g}m" + (f"-{angle:g}deg" if angle else ""),
        "description": f"generated city: {size:g} m square, blocks {block:g} m, streets "
                       f"{street:g} m{turned}, {len(obstacles)} buildings"
                       + ("" if heights is None else
                          f" {heights[0]:g}-{heights[1]:g} m tall"),
        "units": "m",
        "bounds": {"min": [0.0, 0.0], "max": [size, size]},
        "start": start,
        "goal": goal,
        "obstacles": obstacles,
        "safety_margin": float(safety_margin),
    }
    return scenario_from_dict(data, source="flypath generate city")


def _check_heights(heights: Any) -> None:
    if heights is not None and not (len(heights) == 2 and all(
            isinstance(h, int | float) and math.isfinite(h) for h in heights)
            and 0.1 <= heights[0] <= heights[1] <= 10_000):
        raise OptionError("heights", heights, "must be LO,HI with 0.1 <= LO <= HI <= 10000 (m)")


@dataclass(frozen=True)
class _Turn:
    """The street grid's frame: laid out on a ``span`` m square (the map's own, or, turned,
    the square whose turned copy covers the map) and turned by ``angle`` degrees about the
    map's centre."""

    size: float
    angle: float

    @property
    def span(self) -> float:
        a = math.radians(self.angle)
        return self.size if self.angle == 0 else self.size * (abs(math.cos(a))
                                                              + abs(math.sin(a)))

    def to_map(self, pts: Any) -> NDArray[np.float64]:
        a = math.radians(self.angle)
        rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        q = np.asarray(pts, dtype=float).reshape(-1, 2) - 0.5 * self.span
        return q @ rot.T + 0.5 * self.size

    def place(self, o: dict[str, Any]) -> dict[str, Any] | None:
        """A building of the grid's frame in the map (``None`` if it does not fit)."""
        if self.angle == 0:
            return o
        if o["type"] == "circle":
            c = self.to_map(o["center"])[0]
            r = o["radius"]
            if np.all(c - r >= 0) and np.all(c + r <= self.size):
                return {**o, "center": _rounded([c])[0]}
            return None
        if o["type"] == "rect":
            (x0, y0), (x1, y1) = o["min"], o["max"]
            o = {"type": "polygon", "points": [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]}
        pts = self.to_map(o["points"])
        if np.any(pts < 0) or np.any(pts > self.size):
            return None
        out: dict[str, Any] = {"type": "polygon", "points": _rounded(pts)}
        if "holes" in o:
            out["holes"] = [_rounded(self.to_map(h)) for h in o["holes"]]
        return out

    def ends(self, gen: np.random.Generator, lines: NDArray[np.float64], street: float
             ) -> tuple[list[float], list[float]]:
        """Start and goal: street crossings near opposite corners (one of the two nearest
        lines each way; turned, one of the three crossings nearest the corner that lie a
        street's width inside the map); which diagonal is drawn."""
        n = lines.shape[0] - 1
        if self.angle == 0:
            near = min(2, n)
            lo_k = gen.integers(0, near, 2)
            hi_k = n - gen.integers(0, near, 2)
            start = [float(lines[lo_k[0]]), float(lines[lo_k[1]])]
            goal = [float(lines[hi_k[0]]), float(lines[hi_k[1]])]
            if gen.uniform() < 0.5:  # the other diagonal
                start[1], goal[1] = goal[1], start[1]
            return start, goal
        gx, gy = np.meshgrid(lines, lines, indexing="ij")
        pts = self.to_map(np.column_stack([gx.ravel(), gy.ravel()]))
        inside = np.all((pts >= street) & (pts <= self.size - street), axis=1)
        pts = pts[inside]
        if pts.shape[0] < 2:
            raise OptionError("size", self.size, "too small for two street crossings")
        corners = np.array([[0.0, 0.0], [self.size, self.size]])
        if gen.uniform() < 0.5:  # the other diagonal
            corners = np.array([[0.0, self.size], [self.size, 0.0]])
        ends = []
        for corner in corners:
            order = np.argsort(np.hypot(*(pts - corner).T), kind="stable")
            ends.append([round(float(v), 3) for v in pts[order[int(gen.integers(0, 3))]]])
        return ends[0], ends[1]


def generate_scene(density: str = "medium", seed: int | np.random.Generator | None = None,
                   *, max_draws: int = 100) -> Scenario:
    """A random 100 m scene of ``density`` ``low``, ``medium`` or ``high`` (see the module
    docstring); raises :class:`~flypath.errors.OptionError` if ``max_draws`` draws all fail."""
    if density not in DENSITY_COUNTS:
        raise OptionError("density", density, f"must be one of {', '.join(DENSITY_COUNTS)}")
    gen = _rng(seed)
    start, goal = np.array([10.0, 10.0]), np.array([90.0, 90.0])
    count = DENSITY_COUNTS[density]
    for _ in range(max_draws):
        obstacles: list[dict[str, Any]] = []
        while len(obstacles) < count:
            if gen.uniform() < 0.6:
                w, h = gen.uniform(6.0, 16.0, 2)
                x, y = gen.uniform(0.0, 100.0 - w), gen.uniform(0.0, 100.0 - h)
                lo, hi = np.array([x, y]), np.array([x + w, y + h])
                gap = min(float(np.hypot(*np.maximum(np.maximum(lo - p, p - hi), 0.0)))
                          for p in (start, goal))
                if gap < 4.0:
                    continue
                obstacles.append({"type": "rect", "min": [round(x, 2), round(y, 2)],
                                  "max": [round(x + w, 2), round(y + h, 2)]})
            else:
                r = gen.uniform(3.0, 5.0)
                c = gen.uniform(r, 100.0 - r, 2)
                if min(float(np.hypot(*(c - p))) for p in (start, goal)) < r + 4.0:
                    continue
                obstacles.append({"type": "circle", "center": [round(c[0], 2), round(c[1], 2)],
                                  "radius": round(r, 2)})
        data = {
            "name": f"{density}-generated",
            "description": f"generated {density}-density scene, {count} obstacles, 100 m x 100 m",
            "units": "m",
            "bounds": {"min": [0.0, 0.0], "max": [100.0, 100.0]},
            "start": start.tolist(),
            "goal": goal.tolist(),
            "obstacles": obstacles,
        }
        scenario = scenario_from_dict(data, source="flypath generate scene")
        world = scenario.world()
        length, _ = lower_bound(world.obstacles, start, goal, world.lo, world.hi,
                                margin=world.margin)
        if math.isfinite(length):
            return scenario
    raise OptionError("density", density, f"no connected scene in {max_draws} draws")


GENERATORS: dict[str, Callable[..., Scenario]] = {"city": generate_city, "scene": generate_scene}
"""Scene generators by name (``flypath generate KIND``)."""
