"""Scenario files (``docs/formats.md``): load, validate, reduce footprints, write back.

Every problem raises :class:`flypath.errors.ScenarioError` naming the field path
(``obstacles[3].radius``) and the offending value. Unknown keys are errors that name them.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from flypath import formats
from flypath._files import parse_json, read_regular
from flypath.errors import ScenarioError
from flypath.limits import check_limit
from flypath.world.obstacles import Circle, Obstacle, Polygon, Rect, World, reduce_polygon

__all__ = [
    "Scenario",
    "Event",
    "Zone",
    "FOOTPRINTS",
    "world_obstacles",
    "load_scenario",
    "scenario_from_dict",
    "bundled_scenario",
    "bundled_scenario_names",
    "DEFAULT_SCENARIO",
    "DEFAULT_ALTITUDE_BAND",
]

DEFAULT_SCENARIO = "medium"
DEFAULT_ALTITUDE_BAND = (0.0, 120.0)
"""The altitudes a scenario without an ``altitude`` band may be flown at (m above the ground):
up to the 120 m (400 ft) ceiling of the EU's open category and the US Part 107 rules."""

_TOP_REQUIRED = ("name", "bounds", "start", "goal", "obstacles")
_TOP_OPTIONAL = (
    "format",
    "units",
    "description",
    "events",
    "kappa_max",
    "safety_margin",
    "altitude",
    "start_heading",
    "geo",
    "footprints",
    "zones",
    "boundary",
)
FOOTPRINTS = ("true", "paper")
"""How polygon footprints become obstacles: ``true`` (as they are: the default) or ``paper``
(each reduced to its bounding rectangle or enclosing circle, the paper's rule, kept to reproduce
its results)."""


@dataclass(frozen=True)
class Event:
    """An obstacle unknown at take-off (a scenario's ``events``)."""

    obstacle: Obstacle
    detected_at: tuple[float, float] | None = None
    reduced_from: Polygon | None = None
    """The footprint the obstacle was reduced from (``footprints: "paper"``), or ``None``."""
    height: float | None = None
    """Height of its top above the ground (m), or ``None``: a wall to any altitude."""


@dataclass(frozen=True)
class Zone:
    """A no-fly zone (an airport, a school, a crowd): a polygon or a circle the route must not
    enter, like an obstacle, but reported as a zone. It restricts the altitudes from ``floor``
    to ``ceiling`` (m above the ground; ``None``: every altitude above the floor): with the
    safety margin kept below the floor and above the ceiling, it may be flown under or over
    (:meth:`Scenario.at_altitude`)."""

    shape: Polygon | Circle
    name: str = ""
    floor: float = 0.0
    ceiling: float | None = None

    def blocks(self, altitude: float, margin: float) -> bool:
        """Whether ``altitude`` lies within the zone's altitudes widened by ``margin``."""
        top = math.inf if self.ceiling is None else self.ceiling
        return self.floor - margin <= altitude <= top + margin

    def to_dict(self) -> dict[str, Any]:
        out = dict(self.shape.to_dict())
        if self.name:
            out["name"] = self.name
        if self.floor:
            out["floor"] = self.floor
        if self.ceiling is not None:
            out["ceiling"] = self.ceiling
        return out


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario. ``obstacles`` are what is planned around: the true shapes, or,
    with ``footprints == "paper"``, polygons replaced by their bounding rectangle or circle; the
    safety margin is not in them (the world applies it, :meth:`world`)."""

    name: str
    lo: tuple[float, float]
    hi: tuple[float, float]
    start: tuple[float, float]
    goal: tuple[float, float]
    obstacles: tuple[Obstacle, ...]
    reduced_from: tuple[Polygon | None, ...] = ()
    """Per obstacle, the footprint it was reduced from (``footprints == "paper"``), or
    ``None``."""
    footprints: str = "true"
    """``true`` or ``paper`` (:data:`FOOTPRINTS`)."""
    zones: tuple[Zone, ...] = ()
    boundary: Polygon | None = None
    """The keep-in operating area (``None``: the whole map)."""
    events: tuple[Event, ...] = ()
    description: str = ""
    units: str = "m"
    kappa_max: float | None = None
    safety_margin: float = 0.0
    start_heading: float | None = None
    geo: Mapping[str, Any] | None = None
    source: str | None = field(default=None, compare=False)
    heights: tuple[float | None, ...] = ()
    """Per obstacle, the height of its top above the ground (m), or ``None``: a wall to any
    altitude (``()``: none has a height)."""
    altitude_band: tuple[float, float] | None = None
    """The altitudes routes may cruise at (m above the ground; ``None``:
    :data:`DEFAULT_ALTITUDE_BAND`)."""
    cruise_altitude: float | None = None
    """The altitude this scenario is the layer of (:meth:`at_altitude`), or ``None``."""
    start_altitude: float = 0.0
    """Altitude of the start above the ground (m; 0: a depot on the ground): where a 3-D route
    takes off from (:mod:`flypath.route3d`)."""
    goal_altitude: float = 0.0
    """Altitude of the goal above the ground (m; 0: landing; above: a drop or winch altitude):
    where a 3-D route ends."""
    below: tuple[Obstacle, ...] = ()
    """In a layer, the obstacles flown over (lower than its altitude less the margin), or
    under (a base above it plus the margin)."""
    bases: tuple[float, ...] = ()
    """Per obstacle, the altitude of its underside above the ground (m; 0: it stands on the
    ground; ``()``: every one does): a bridge or an overhang."""

    def _layer_settled(self) -> str:
        return (f"set it before taking the layer at {self.cruise_altitude:g} m (which roofs it "
                f"flies over, {self.safety_margin:g} m clear, depends on it)")

    def height_of(self, i: int) -> float | None:
        """Obstacle ``i``'s height (m), or ``None`` (a wall to any altitude)."""
        return self.heights[i] if self.heights else None

    def base_of(self, i: int) -> float:
        """Obstacle ``i``'s base (m above the ground; 0: on the ground)."""
        return self.bases[i] if self.bases else 0.0

    def grounded(self) -> Scenario:
        """This scenario without what a route may pass under at some altitude: the obstacles
        whose base is above the safety margin and the zones whose floor is (what bars every
        route from the ground up, as a lower bound needs)."""
        m = self.safety_margin
        keep = [i for i in range(len(self.obstacles)) if self.base_of(i) <= m]
        return dataclasses.replace(self, **{**self._obstacles_kept(keep), "bases": ()},
                                   zones=tuple(z for z in self.zones if z.floor <= m))

    def _obstacles_kept(self, keep: list[int]) -> dict[str, Any]:
        """The fields that hold one entry per obstacle, of the obstacles ``keep`` only."""
        return {"obstacles": tuple(self.obstacles[i] for i in keep),
                "reduced_from": tuple(self.reduced_from[i] for i in keep)
                if self.reduced_from else (),
                "heights": tuple(self.height_of(i) for i in keep) if self.heights else (),
                "bases": tuple(self.base_of(i) for i in keep) if self.bases else ()}

    def at_altitude(self, altitude: float, around: tuple[int, ...] = ()) -> Scenario:
        """The layer at ``altitude`` (m above the ground), a 2-D scenario as every planner
        takes: the obstacles (and pop-ups) whose height plus the safety margin reaches it; the
        lower ones are flown over, the margin kept above them too. The no-fly zones whose
        floor and ceiling, widened by the margin, hold it (:meth:`Zone.blocks`); the others are
        flown under or over. The boundary reaches every altitude. ``altitude`` must lie
        above 0 and within the band (:attr:`altitude_band`); set the margin first
        (:meth:`with_safety_margin` refuses a layer). ``around``: indices of obstacles kept
        too though lower, flown around (those beside a pad that a climb from it could not
        clear)."""
        lo, hi = self.altitude_band or DEFAULT_ALTITUDE_BAND
        if isinstance(altitude, bool) or not isinstance(altitude, int | float) \
                or not (math.isfinite(altitude) and altitude > 0 and lo <= altitude <= hi):
            raise ScenarioError("altitude", altitude, f"must lie in the scenario's altitude "
                                                      f"band [{lo:g}, {hi:g}] m, above 0")
        if self.cruise_altitude is not None:
            raise ScenarioError("altitude", altitude, f"this scenario is already the layer at "
                                                      f"{self.cruise_altitude:g} m")

        def reaches(h: float | None, base: float = 0.0) -> bool:
            return (h is None or h + self.safety_margin >= altitude) \
                and base - self.safety_margin <= altitude

        if any(not 0 <= i < len(self.obstacles) for i in around):
            raise ScenarioError("around", list(around), f"obstacle indices are 0 to "
                                                        f"{len(self.obstacles) - 1}")
        also = set(around)
        keep = [i for i in range(len(self.obstacles))
                if reaches(self.height_of(i), self.base_of(i)) or i in also]
        kept = set(keep)
        return dataclasses.replace(
            self, **self._obstacles_kept(keep),
            events=tuple(e for e in self.events if reaches(e.height)),
            zones=tuple(z for z in self.zones if z.blocks(altitude, self.safety_margin)),
            cruise_altitude=float(altitude),
            below=tuple(o for i, o in enumerate(self.obstacles) if i not in kept))

    def world(self, safety_margin: float | None = None) -> World:
        """The planning world: the obstacles, the no-fly zones and the outside of the keep-in
        boundary, with the safety margin ``safety_margin`` (default: the scenario's; a layer,
        :meth:`at_altitude`, refuses one larger than its own)."""
        margin = self.safety_margin if safety_margin is None else safety_margin
        if self.cruise_altitude is not None and margin > self.safety_margin:
            # a smaller one measures against the true shapes; a larger one would keep less
            # than itself above the roofs the layer flies over
            raise ScenarioError("safety_margin", margin, self._layer_settled())
        obstacles, kinds = world_obstacles(self)
        return World.from_obstacles(self.lo, self.hi, obstacles, margin=margin, kinds=kinds)

    def with_footprints(self, footprints: str) -> Scenario:
        """This scenario with its polygon footprints taken as ``footprints``
        (:data:`FOOTPRINTS`)."""
        if footprints == self.footprints:
            return self
        if self.cruise_altitude is not None:
            raise ScenarioError("footprints", footprints, f"take them before the layer at "
                                                          f"{self.cruise_altitude:g} m")
        return scenario_from_dict({**self.to_dict(), "footprints": footprints},
                                  source=self.source)

    def with_safety_margin(self, margin: float) -> Scenario:
        """This scenario with the safety margin ``margin`` (m), checked as the file's own
        would be: a start or goal within the margin of anything is a :class:`ScenarioError`."""
        if margin == self.safety_margin:
            return self
        if self.cruise_altitude is not None:
            raise ScenarioError("safety_margin", margin, self._layer_settled())
        if isinstance(margin, bool) or not isinstance(margin, int | float) \
                or not (math.isfinite(margin) and margin >= 0):
            raise ScenarioError("safety_margin", margin, "must be a finite number >= 0 (m)")
        out = dataclasses.replace(self, safety_margin=float(margin))
        _check_ends(out)
        return out

    def to_dict(self) -> dict[str, Any]:
        """The scenario as JSON data (the file format; polygons written back as polygons)."""
        obstacles = []
        for i, (obs, fp) in enumerate(zip(self.obstacles,
                                          self.reduced_from or (None,) * len(self.obstacles),
                                          strict=True)):
            entry = _with_height(fp.to_dict() if fp is not None else obs.to_dict(),
                                 self.height_of(i))
            obstacles.append({**entry, "base": self.base_of(i)} if self.base_of(i) else entry)
        out: dict[str, Any] = {
            "format": formats.format_tag("scenario"),
            "name": self.name,
            "units": self.units,
            "bounds": {"min": list(self.lo), "max": list(self.hi)},
            "start": list(self.start),
            "goal": list(self.goal),
            "obstacles": obstacles,
        }
        if self.description:
            out["description"] = self.description
        if self.events:
            evs = []
            for ev in self.events:
                d: dict[str, Any] = {
                    "type": "obstacle_appears",
                    "obstacle": _with_height((ev.reduced_from or ev.obstacle).to_dict(),
                                             ev.height),
                }
                if ev.detected_at is not None:
                    d["detected_at"] = list(ev.detected_at)
                evs.append(d)
            out["events"] = evs
        if self.kappa_max is not None:
            out["kappa_max"] = self.kappa_max
        if self.safety_margin:
            out["safety_margin"] = self.safety_margin
        if self.altitude_band is not None or self.start_altitude or self.goal_altitude:
            lo, hi = self.altitude_band or DEFAULT_ALTITUDE_BAND
            band: dict[str, float] = {"min": lo, "max": hi}
            if self.start_altitude:
                band["start"] = self.start_altitude
            if self.goal_altitude:
                band["goal"] = self.goal_altitude
            out["altitude"] = band
        if self.start_heading is not None:
            out["start_heading"] = self.start_heading
        if self.geo is not None:
            out["geo"] = dict(self.geo)
        if self.footprints != "true":
            out["footprints"] = self.footprints
        if self.zones:
            out["zones"] = [z.to_dict() for z in self.zones]
        if self.boundary is not None:
            out["boundary"] = {"points": [list(p) for p in self.boundary.exterior]}
        return out


def _with_height(entry: dict[str, Any], height: float | None) -> dict[str, Any]:
    return entry if height is None else {**entry, "height": height}


def world_obstacles(scenario: Scenario) -> tuple[tuple[Obstacle, ...], tuple[str, ...]]:
    """What a scenario's world holds, and the kind of each (``obstacle``, ``zone``,
    ``outside``: a part of the map outside the keep-in boundary)."""
    obstacles: list[Obstacle] = list(scenario.obstacles)
    kinds = ["obstacle"] * len(obstacles)
    for z in scenario.zones:
        obstacles.append(z.shape)
        kinds.append("zone")
    if scenario.boundary is not None:
        area = shapely.box(*scenario.lo, *scenario.hi).difference(scenario.boundary.geometry())
        for part in shapely.get_parts(area):
            if part.area > 0:
                obstacles.append(Polygon.of(np.asarray(part.exterior.coords),
                                            [np.asarray(r.coords) for r in part.interiors]))
                kinds.append("outside")
    return tuple(obstacles), tuple(kinds)


# --------------------------------------------------------------------------- validation helpers


def _require_mapping(value: Any, path: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(path, value, f"expected an object, got {type(value).__name__}")
    return value


def _check_keys(
    obj: Mapping[str, Any], path: str, required: tuple[str, ...], optional: tuple[str, ...] = ()
) -> None:
    prefix = f"{path}." if path else ""
    for key in required:
        if key not in obj:
            raise ScenarioError(f"{prefix}{key}", None, "missing required key")
    unknown = sorted(set(obj) - set(required) - set(optional))
    if unknown:
        allowed = ", ".join(required + optional)
        raise ScenarioError(
            f"{prefix}{unknown[0]}", obj[unknown[0]],
            f"unknown key{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}"
            f" (allowed: {allowed})",
        )


def _number(value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(path, value, f"expected a number, got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise ScenarioError(path, value, "expected a finite number")
    return x


def _point(value: Any, path: str) -> tuple[float, float]:
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ScenarioError(path, value, "expected a point [x, y]")
    return (_number(value[0], f"{path}[0]"), _number(value[1], f"{path}[1]"))


def _string(value: Any, path: str) -> str:
    if not isinstance(value, str):
        raise ScenarioError(path, value, f"expected a string, got {type(value).__name__}")
    return value


def _ring_points(raw: Any, path: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(raw, list):
        raise ScenarioError(path, raw, "expected a list of points")
    pts = tuple(_point(p, f"{path}[{i}]") for i, p in enumerate(raw))
    if len(set(pts)) < 3:
        raise ScenarioError(path, raw, "a polygon needs at least 3 distinct points")
    return pts


def _polygon(obj: Mapping[str, Any], path: str) -> Polygon:
    """A simple polygon (``points``, optional ``holes``), validated: no self-intersection,
    non-zero area, holes inside."""
    pts = _ring_points(obj["points"], f"{path}.points")
    raw_holes = obj.get("holes", [])
    if not isinstance(raw_holes, list):
        raise ScenarioError(f"{path}.holes", raw_holes, "expected a list of rings")
    holes = [_ring_points(h, f"{path}.holes[{i}]") for i, h in enumerate(raw_holes)]
    geom = shapely.Polygon(pts, holes)
    # all points on a line (the points as one array: a Point object each cost 30 us)
    if shapely.area(shapely.convex_hull(shapely.multipoints(np.asarray(pts, float)))) <= 0:
        raise ScenarioError(f"{path}.points", obj["points"], "polygon has zero area")
    if not geom.is_valid:
        reason = shapely.is_valid_reason(geom)
        raise ScenarioError(f"{path}.points", obj["points"], f"invalid polygon ({reason})")
    return Polygon.of(pts, holes)


def _height(obj: Mapping[str, Any], path: str) -> float | None:
    """An obstacle's optional ``height`` (m, > 0)."""
    if "height" not in obj:
        return None
    h = _number(obj["height"], f"{path}.height")
    if h <= 0:
        raise ScenarioError(f"{path}.height", obj["height"], "must be > 0 (m above the ground)")
    return h


def _base(obj: Any, path: str, height: float | None) -> float:
    """An obstacle's optional ``base`` (m, >= 0, below its height, which it needs)."""
    if not isinstance(obj, Mapping) or "base" not in obj:
        return 0.0
    b = _number(obj["base"], f"{path}.base")
    if height is None:
        raise ScenarioError(f"{path}.base", obj["base"], "an obstacle with a base needs a "
                                                         "height (its top)")
    if not 0.0 <= b < height:
        raise ScenarioError(f"{path}.base", obj["base"], f"must lie in [0, height = "
                                                         f"{height:g}) (m above the ground)")
    return b


def _altitude(raw: Any) -> tuple[tuple[float, float], float, float]:
    """The ``altitude`` object: the band ``{"min": a, "max": b}``, 0 <= a < b (m), and the
    optional ``start`` and ``goal`` altitudes, in [0, b] (m; default 0, the ground)."""
    obj = _require_mapping(raw, "altitude")
    _check_keys(obj, "altitude", ("min", "max"), ("start", "goal"))
    a, b = _number(obj["min"], "altitude.min"), _number(obj["max"], "altitude.max")
    if a < 0:
        raise ScenarioError("altitude.min", obj["min"], "must be >= 0 (m above the ground)")
    if not b > a:
        raise ScenarioError("altitude.max", obj["max"], f"must be greater than min = {a:g}")
    ends = []
    for key in ("start", "goal"):
        z = _number(obj.get(key, 0.0), f"altitude.{key}")
        if not 0.0 <= z <= b:
            raise ScenarioError(f"altitude.{key}", obj[key], f"must lie in [0, max = {b:g}] "
                                                             f"(m above the ground)")
        ends.append(z)
    return (a, b), ends[0], ends[1]


def _obstacle(value: Any, path: str, footprints: str = "true"
              ) -> tuple[Obstacle, Polygon | None, float | None]:
    """An obstacle, under the paper's rule the footprint it was reduced from, and its
    height."""
    obj = _require_mapping(value, path)
    if "type" not in obj:
        raise ScenarioError(f"{path}.type", None, "missing required key")
    obs, fp = _shape(obj, path, footprints)
    return obs, fp, _height(obj, path)


def _shape(obj: Mapping[str, Any], path: str, footprints: str
           ) -> tuple[Obstacle, Polygon | None]:
    kind = obj["type"]
    if kind == "rect":
        _check_keys(obj, path, ("type", "min", "max"), ("height", "base"))
        lo = _point(obj["min"], f"{path}.min")
        hi = _point(obj["max"], f"{path}.max")
        for axis, name in enumerate("xy"):
            if not lo[axis] < hi[axis]:
                raise ScenarioError(
                    f"{path}.max[{axis}]", hi[axis],
                    f"rectangle max {name} must be greater than min {name} = {lo[axis]}",
                )
        return Rect(lo, hi), None
    if kind == "circle":
        _check_keys(obj, path, ("type", "center", "radius"), ("height", "base"))
        center = _point(obj["center"], f"{path}.center")
        radius = _number(obj["radius"], f"{path}.radius")
        if radius <= 0:
            raise ScenarioError(f"{path}.radius", obj["radius"], "radius must be > 0")
        return Circle(center, radius), None
    if kind == "polygon":
        _check_keys(obj, path, ("type", "points"), ("holes", "height", "base"))
        poly = _polygon(obj, path)
        if footprints == "paper":  # the outer ring's bounding rectangle or circle
            return reduce_polygon(np.array(poly.exterior)), poly
        return poly, None
    raise ScenarioError(f"{path}.type", kind, "expected 'rect', 'circle' or 'polygon'")


def _zone_altitudes(obj: Mapping[str, Any], path: str) -> tuple[float, float | None]:
    """A zone's optional ``floor`` (m, >= 0, default 0) and ``ceiling`` (m, above the floor)."""
    floor = 0.0
    if "floor" in obj:
        floor = _number(obj["floor"], f"{path}.floor")
        if floor < 0:
            raise ScenarioError(f"{path}.floor", obj["floor"], "must be >= 0 (m above the "
                                                               "ground)")
    ceiling = None
    if "ceiling" in obj:
        ceiling = _number(obj["ceiling"], f"{path}.ceiling")
        if not ceiling > floor:
            raise ScenarioError(f"{path}.ceiling", obj["ceiling"], f"must lie above the floor "
                                                                   f"({floor:g} m)")
    return floor, ceiling


def _zones(raw: Any) -> tuple[Zone, ...]:
    if not isinstance(raw, list):
        raise ScenarioError("zones", raw, "expected a list")
    out = []
    for i, z in enumerate(raw):
        path = f"zones[{i}]"
        obj = _require_mapping(z, path)
        name = _string(obj.get("name", ""), f"{path}.name")
        for key in ("height", "base"):
            if key in obj:
                raise ScenarioError(f"{path}.{key}", obj[key], f"a no-fly zone has a floor "
                                                               f"and a ceiling, not a {key}")
        floor, ceiling = _zone_altitudes(obj, path)
        shape, _, _ = _obstacle({k: v for k, v in obj.items()
                                 if k not in ("name", "floor", "ceiling")}, path)
        if isinstance(shape, Rect):  # a no-fly rectangle is a polygon
            shape = Polygon.of([shape.min, (shape.max[0], shape.min[1]), shape.max,
                                (shape.min[0], shape.max[1])])
        out.append(Zone(shape, name, floor, ceiling))
    return tuple(out)


def _boundary(raw: Any, lo: tuple[float, float], hi: tuple[float, float]) -> Polygon:
    obj = _require_mapping(raw, "boundary")
    _check_keys(obj, "boundary", ("points",))
    poly = _polygon(obj, "boundary")
    if not shapely.box(*lo, *hi).buffer(1e-9).contains(poly.geometry()):
        raise ScenarioError("boundary.points", obj["points"], "must lie inside the bounds")
    return poly


def _offset_contains(obs: Obstacle, p: tuple[float, float], margin: float) -> bool:
    """True when ``p`` is in the obstacle or within ``margin`` of it (as the checks)."""
    x, y = p
    if isinstance(obs, Rect):
        gx = max(obs.min[0] - x, x - obs.max[0], 0.0)
        gy = max(obs.min[1] - y, y - obs.max[1], 0.0)
        return gx * gx + gy * gy <= margin * margin
    if isinstance(obs, Circle):
        return math.hypot(x - obs.center[0], y - obs.center[1]) <= obs.radius + margin
    return bool(shapely.distance(shapely.Point(x, y), obs.geometry()) <= margin)


def _check_ends(scenario: Scenario) -> None:
    lo, hi, margin = scenario.lo, scenario.hi, scenario.safety_margin
    obstacles, kinds = world_obstacles(scenario)
    n_obs = len(scenario.obstacles)
    for key, p, alt in (("start", scenario.start, scenario.start_altitude),
                        ("goal", scenario.goal, scenario.goal_altitude)):
        if not all(lo[a] <= p[a] <= hi[a] for a in (0, 1)):
            raise ScenarioError(key, list(p), f"must lie inside the bounds {list(lo)}-{list(hi)}")
        extra = f" grown by safety_margin {margin} m" if margin else ""
        for i, (obs, kind) in enumerate(zip(obstacles, kinds, strict=True)):
            if kind == "zone" and not scenario.zones[i - n_obs].blocks(alt, margin):
                continue  # under the zone's floor or over its ceiling
            if kind == "obstacle" and scenario.base_of(i) - margin > alt:
                continue  # under a bridge
            if not _offset_contains(obs, p, margin):
                continue
            if kind == "obstacle":
                raise ScenarioError(key, list(p), f"lies inside obstacles[{i}]{extra}")
            if kind == "zone":
                raise ScenarioError(key, list(p), f"lies inside zones[{i - n_obs}]{extra}")
            raise ScenarioError(key, list(p), f"lies outside the boundary{extra}")


def _bounds(value: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    bounds = _require_mapping(value, "bounds")
    _check_keys(bounds, "bounds", ("min", "max"))
    lo = _point(bounds["min"], "bounds.min")
    hi = _point(bounds["max"], "bounds.max")
    for axis in (0, 1):
        if not lo[axis] < hi[axis]:
            raise ScenarioError(
                f"bounds.max[{axis}]", hi[axis], f"must be greater than bounds.min[{axis}]"
            )
    return lo, hi


def _geo(value: Any) -> dict[str, Any]:
    g = _require_mapping(value, "geo")
    _check_keys(g, "geo", ("origin",))
    lat, lon = _point(g["origin"], "geo.origin")
    if not -90 <= lat <= 90:
        raise ScenarioError("geo.origin[0]", lat, "latitude must lie in [-90, 90]")
    if not -180 <= lon <= 180:
        raise ScenarioError("geo.origin[1]", lon, "longitude must lie in [-180, 180]")
    return {"origin": [lat, lon]}


def _events(raw: Any, lo: tuple[float, float], hi: tuple[float, float], footprints: str
            ) -> list[Event]:
    if not isinstance(raw, list):
        raise ScenarioError("events", raw, "expected a list")
    events: list[Event] = []
    for i, ev in enumerate(raw):
        path = f"events[{i}]"
        e = _require_mapping(ev, path)
        _check_keys(e, path, ("type", "obstacle"), ("detected_at",))
        if e["type"] != "obstacle_appears":
            raise ScenarioError(f"{path}.type", e["type"], "expected 'obstacle_appears'")
        obs, fp, height = _obstacle(e["obstacle"], f"{path}.obstacle", footprints)
        if isinstance(e["obstacle"], Mapping) and "base" in e["obstacle"]:
            raise ScenarioError(f"{path}.obstacle.base", e["obstacle"]["base"],
                                "a pop-up obstacle stands on the ground (no base)")
        det = _point(e["detected_at"], f"{path}.detected_at") if "detected_at" in e else None
        if det is not None and not all(lo[a] <= det[a] <= hi[a] for a in (0, 1)):
            raise ScenarioError(f"{path}.detected_at", list(det), "must lie inside the bounds")
        events.append(Event(obs, det, fp, height))
    return events


def scenario_from_dict(data: Any, source: str | None = None, *,
                       schema: bool = True) -> Scenario:
    """Validate JSON data (already parsed) and build a :class:`Scenario`.

    The data must be a scenario file of a version this flypath reads (its ``format`` field,
    absent in version 1) and conform to the scenario schema (:mod:`flypath.formats`; skipped
    with ``schema=False``, as for the bundled scenes, which the tests hold to it), then pass the
    geometric checks. Every error is one :class:`ScenarioError` naming the field: where the
    schema and the checks both object, the checks' own words are used."""
    problem = formats.format_problem("scenario", data)
    if problem is not None:
        raise ScenarioError("format", data["format"], problem)
    if isinstance(data, Mapping) and isinstance(data.get("obstacles"), list):  # before the schema
        check_limit("obstacles", len(data["obstacles"]), field="obstacles", error=ScenarioError,
                    shown=f"{len(data['obstacles'])} obstacles")
    broken = formats.violation("scenario", data) if schema else None
    if broken is None:
        return _build_scenario(data, source)
    try:  # the data is invalid: the checks' own words for it where they have them
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")  # overflow in geometry on the refused values
            _build_scenario(data, source)
    except ScenarioError:
        raise
    except Exception:  # what the checks do on data the schema refused is beside the point
        pass
    raise ScenarioError(*broken)


def _build_scenario(data: Any, source: str | None) -> Scenario:
    obj = _require_mapping(data, "<scenario>")
    _check_keys(obj, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    name = _string(obj["name"], "name")
    if not name:
        raise ScenarioError("name", name, "must not be empty")
    units = _string(obj.get("units", "m"), "units")
    if units != "m":
        raise ScenarioError("units", units, "only 'm' (metres) is supported")
    description = _string(obj.get("description", ""), "description")

    lo, hi = _bounds(obj["bounds"])

    footprints = _string(obj.get("footprints", "true"), "footprints")
    if footprints not in FOOTPRINTS:
        raise ScenarioError("footprints", footprints, "expected 'true' or 'paper'")
    raw_obs = obj["obstacles"]
    if not isinstance(raw_obs, list):
        raise ScenarioError("obstacles", raw_obs, "expected a list")
    parsed = [_obstacle(o, f"obstacles[{i}]", footprints) for i, o in enumerate(raw_obs)]
    obstacles = tuple(o for o, _, _ in parsed)
    reduced_from = tuple(fp for _, fp, _ in parsed)
    heights = tuple(h for _, _, h in parsed)
    bases = tuple(_base(o, f"obstacles[{i}]", h) for i, (o, (_, _, h)) in
                  enumerate(zip(raw_obs, parsed, strict=True)))
    band, start_z, goal_z = _altitude(obj["altitude"]) if "altitude" in obj else (None, 0., 0.)
    zones = _zones(obj.get("zones", []))
    boundary = _boundary(obj["boundary"], lo, hi) if "boundary" in obj else None

    kappa_max = None
    if "kappa_max" in obj:
        kappa_max = _number(obj["kappa_max"], "kappa_max")
        if kappa_max <= 0:
            raise ScenarioError("kappa_max", obj["kappa_max"], "must be > 0 (1/m)")
    margin = 0.0
    if "safety_margin" in obj:
        margin = _number(obj["safety_margin"], "safety_margin")
        if margin < 0:
            raise ScenarioError("safety_margin", obj["safety_margin"], "must be >= 0 (m)")
    heading = None
    if "start_heading" in obj:
        heading = _number(obj["start_heading"], "start_heading")

    geo = _geo(obj["geo"]) if "geo" in obj else None

    events = _events(obj.get("events", []), lo, hi, footprints)

    scenario = Scenario(
        name=name, lo=lo, hi=hi, start=_point(obj["start"], "start"),
        goal=_point(obj["goal"], "goal"), obstacles=obstacles, reduced_from=reduced_from,
        footprints=footprints, zones=zones, boundary=boundary, events=tuple(events),
        description=description, units=units, kappa_max=kappa_max, safety_margin=margin,
        start_heading=heading, geo=geo, source=source,
        heights=heights if any(h is not None for h in heights) else (), altitude_band=band,
        start_altitude=start_z, goal_altitude=goal_z, bases=bases if any(bases) else (),
    )
    _check_ends(scenario)
    return scenario


def load_scenario(source: str | os.PathLike[str] | Mapping[str, Any]) -> Scenario:
    """Load and validate a scenario from a JSON file path, or from already-parsed data.

    A bare name of a bundled scene (``"medium"``) that is not an existing file loads that scene.

    Raises
    ------
    ScenarioError
        For a missing or unreadable file, text that is not JSON, or any invalid field.
    """
    if isinstance(source, Mapping):
        return scenario_from_dict(source)
    path = Path(source)
    if not path.exists() and str(source) in bundled_scenario_names():
        return bundled_scenario(str(source))
    if not path.exists():
        raise ScenarioError("<file>", str(path), _not_found(str(source)))
    try:  # a regular file of bounded size only (not a FIFO, a device or a directory)
        text = read_regular(path).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError("<file>", str(path), f"cannot read file: {exc}") from None
    try:
        data = parse_json(text)  # NaN / Infinity parse, so that validation names the field
    except ValueError as exc:
        raise ScenarioError("<file>", str(path), f"not valid JSON: {exc}") from None
    return scenario_from_dict(data, source=str(path))


def _not_found(name: str) -> str:
    """What to say of a scenario that is neither a file nor a bundled scene: the bundled
    names, and the nearest of them to a mistyped one."""
    names = bundled_scenario_names()
    close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
    hint = f"did you mean '{close[0]}'? " if close else ""
    return f"no such file or bundled scene ({hint}bundled: {', '.join(names)})"


def bundled_scenario_names() -> list[str]:
    """Names of the reference scenes shipped as package data."""
    root = resources.files("flypath") / "data" / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".json"))


def bundled_scenario(name: str = DEFAULT_SCENARIO) -> Scenario:
    """A reference scene shipped with the package (``low``, ``medium``, ``high``, ...)."""
    names = bundled_scenario_names()
    if name not in names:
        raise ScenarioError("<scenario>", name, f"no bundled scene of that name (have: {names})")
    res = resources.files("flypath") / "data" / "scenarios" / f"{name}.json"
    data = json.loads(res.read_text(encoding="utf-8"))
    return scenario_from_dict(data, source=f"bundled:{name}", schema=False)
