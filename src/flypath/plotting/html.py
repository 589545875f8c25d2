"""The map page: one self-contained HTML file (inline SVG, script and style; no network) that
draws a scene and any number of routes and flights, with pan, zoom and a readout.

:func:`load_view` reads what ``flypath view FILE...`` is given: at most one scenario (a file
or a bundled scene's name), route files (``flypath plan``), flight files (``flypath fly``),
each optionally as ``DRONE=FILE`` (a tour: several routes, each with its drone id, drawn in
colours of their own). Without a scenario the first route's or flight's ``scenario`` field names
it, as for ``flypath export``. :func:`view_html` writes the page: obstacle footprints as their
true shapes with the safety margin as their exact offset (a round-joined stroke of twice the
margin), no-fly zones, the outside of the keep-in boundary, pop-up obstacles, the map's bounds,
every route as its cubic Bézier segments (SVG ``C`` commands: the curves themselves, not
samples), start, goal, each route's stops (its ends) and a flight's detections. Its script
(``viewer.js``) pans (drag), zooms (wheel, about the pointer; the Fit button), and reads out
the segment under the pointer (route, drone, segment index, length, curvature, sampled
clearance; the route's length, flight time and exact-check clearance where its file has them)
and the pointer's position, in latitude and longitude where the scene has a geographic origin.

Only numpy, shapely's scene and flypath's own checks are used: no matplotlib here.
"""

from __future__ import annotations

import html
import json
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flypath import formats
from flypath._files import atomic_open, parse_json, read_regular
from flypath.checking import clearance
from flypath.errors import FlypathError, ScenarioError
from flypath.geometry import bezier
from flypath.mission import planned_scene, route_scenario
from flypath.path import as_chain, planned_altitude, read_path
from flypath.world import Scenario, bundled_scenario_names, load_scenario
from flypath.world.obstacles import Circle, Obstacle, Polygon, Rect, World

__all__ = ["ViewError", "ViewInput", "RouteLayer", "MapView", "ViewPage", "load_view",
           "map_view", "read_view_file", "view_html", "write_view", "geo_fit", "PALETTE",
           "SEGMENT_SAMPLES"]

Float = NDArray[np.float64]

PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#17becf", "#bcbd22", "#7f7f7f")
"""Route colours, in the order the routes are given (matplotlib's tab10, as the PNG figures)."""
SEGMENT_SAMPLES = 64
"""Points per segment (plus one) at which the readout's segment curvature and clearance are
sampled; the route's own clearance is its file's exact verification."""
KINDS = ("scenario", "route", "flight")


class ViewError(FlypathError, ValueError):
    """A file ``flypath view`` cannot draw: one line naming it."""


@dataclass(frozen=True, eq=False)
class ViewInput:
    """One file read for the page: ``kind`` is ``scenario``, ``route`` or ``flight``."""

    kind: str
    source: str
    drone: str | None = None
    scenario: Scenario | None = None
    record: dict[str, Any] = field(default_factory=dict)
    segments: Float = field(default_factory=lambda: np.zeros((0, 4, 2)))


STRIP_POINTS = 1200
"""About this many samples of a 3-D route's altitude go into the page's profile strip."""
STRIP_W, STRIP_H = 1000.0, 100.0
"""The profile strip's drawing units (it is stretched to the page's width)."""


@dataclass(frozen=True, eq=False)
class AltitudeStrip:
    """A 3-D route's altitude along it, for the page's profile strip: per sample, the
    horizontal distance ``s`` (m from the take-off), the altitude ``z`` and ``roofs``, the
    highest roof top plus the safety margin within the margin of the route there (0 where
    none: what the route must stay above); and the vertical legs' ends."""

    s: Float
    z: Float
    roofs: Float
    start_z: float
    goal_z: float


@dataclass(frozen=True, eq=False)
class RouteLayer:
    """A drawn route: the planned route of a route file, the flown route of a flight
    (``kind="flight"``) or one of its abandoned plans (``kind="plan"``)."""

    label: str
    kind: str
    segments: Float
    color: str
    length_m: float
    flight_time_s: float | None = None
    min_clearance_m: float | None = None
    """The file's exact verification (to the true obstacles; a flight's includes pop-ups)."""
    source: str = ""
    altitudes: Float | None = None
    """A 3-D route's (``flypath plan3d``): per segment, the least and greatest altitude of its
    profile over it ``(m, 2)`` (m above the ground)."""
    summary3d: str = ""
    """A 3-D route's take-off, cruise, landing, 3-D length, trip and checks, in words."""
    strip: AltitudeStrip | None = None
    """A 3-D route's altitude along it, for the profile strip under the map."""


@dataclass(frozen=True, eq=False)
class MapView:
    """What the page draws: the scene, the routes in drawing order, and a flight's detection
    points."""

    scenario: Scenario
    routes: tuple[RouteLayer, ...]
    detections: Float = field(default_factory=lambda: np.zeros((0, 2)))


@dataclass(frozen=True)
class ViewPage:
    """A written page: its size and what it holds."""

    path: str
    bytes: int
    obstacles: int
    routes: int
    segments: int
    geographic: bool


def _json_file(path: str) -> Any:
    try:
        text = read_regular(path).decode("utf-8")
    except ScenarioError as exc:
        raise ViewError(f"{path}: {exc.message}") from None
    except UnicodeDecodeError:
        raise ViewError(f"{path}: not a flypath file (not UTF-8 text)") from None
    try:
        return parse_json(text)
    except ValueError as exc:
        raise ViewError(f"{path}: not a flypath file (not valid JSON: {exc})") from None


def _kind_of(path: str, data: Any) -> str:
    """``scenario``, ``route`` or ``flight``, from the ``format`` field or, in files written
    before it, from the keys only that kind has."""
    if not isinstance(data, dict):
        raise ViewError(f"{path}: not a flypath file (expected a JSON object)")
    tag = data.get("format")
    if isinstance(tag, str) and tag.startswith("flypath-") and "/" in tag:
        kind = tag[len("flypath-"):].split("/", 1)[0]
        if kind in formats.KINDS and kind not in KINDS:
            raise ViewError(f"{path}: a flypath {kind} file: view draws scenario, route and "
                            "flight files")
        if kind in KINDS:
            return kind
    if tag is None:
        if "bounds" in data and "obstacles" in data:
            return "scenario"
        if "segments" in data and "plans" in data and "joins" in data:
            return "flight"
        if "segments" in data:
            return "route"
    raise ViewError(f"{path}: not a flypath scenario, route or flight file"
                    + (f" (format {tag!r})" if tag is not None else ""))


def read_view_file(arg: str) -> ViewInput:
    """One argument of ``flypath view``: ``FILE``, ``DRONE=FILE`` or a bundled scene's name."""
    drone, path = None, arg
    if not os.path.exists(arg) and "=" in arg:
        drone, path = arg.split("=", 1)
        if not drone:
            raise ViewError(f"{arg}: expected DRONE=FILE with a drone id before '='")
    if not os.path.exists(path):
        if path in bundled_scenario_names():
            if drone is not None:
                raise ViewError(f"{arg}: a scenario takes no drone id")
            return ViewInput("scenario", path, scenario=load_scenario(path))
        raise ViewError(f"{path}: no such file (nor a bundled scene: "
                        f"{', '.join(bundled_scenario_names())})")
    data = _json_file(path)
    kind = _kind_of(path, data)
    if kind == "scenario":
        if drone is not None:
            raise ViewError(f"{arg}: a scenario takes no drone id")
        return ViewInput(kind, path, scenario=load_scenario(path))
    if kind == "route":
        pf = read_path(path)
        return ViewInput(kind, path, drone, record=dict(pf.record), segments=pf.segments)
    problem = formats.format_problem("flight", data) or formats.violation("flight", data)
    if problem is not None:
        said = problem if isinstance(problem, str) else formats.describe(problem)
        raise ViewError(f"{path}: {said}")
    try:
        segs = np.zeros((0, 4, 2)) if data["segments"] == [] else as_chain(data["segments"])
    except FlypathError as exc:
        raise ViewError(f"{path}: {exc}") from None
    return ViewInput(kind, path, drone, record=data, segments=segs)


def _number(value: Any) -> float | None:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    return float(value) if ok and math.isfinite(value) else None


def _nested(record: dict[str, Any], *keys: str) -> Any:
    for key in keys:
        if not isinstance(record, dict):
            return None
        record = record.get(key)  # type: ignore[assignment]
    return record


def _scene_of(inputs: list[ViewInput]) -> Scenario:
    scenes = [i for i in inputs if i.kind == "scenario"]
    if len(scenes) > 1:
        raise ViewError(f"{scenes[1].source}: a second scenario (give at most one)")
    if scenes:
        assert scenes[0].scenario is not None
        return scenes[0].scenario
    if not inputs:
        raise ViewError("nothing to draw: give a scenario, route or flight file")
    first = inputs[0]
    ref = first.record.get("scenario")
    if not isinstance(ref, str) or not ref:
        raise ViewError(f"{first.source}: names no scenario: give the scene file too")
    for other in inputs[1:]:
        theirs = other.record.get("scenario")
        if isinstance(theirs, str) and theirs != ref:
            raise ViewError(f"{other.source}: on scenario {theirs!r}, {first.source} on "
                            f"{ref!r}: give the scene to draw them on")
    try:
        return route_scenario(ref, first.source)
    except (FlypathError, OSError) as exc:
        raise ViewError(f"{first.source}: its scenario {ref!r} does not load ({exc}): give "
                        "the scene file too") from None


def _layers(item: ViewInput, color: str, scene: Scenario) -> list[RouteLayer]:
    label = item.drone or Path(item.source).stem
    rec = item.record
    length = float(bezier.arc_length(item.segments).sum()) if item.segments.size else 0.0
    clear = _number(_nested(rec, "verification", "min_clearance_m"))
    if item.kind == "route":
        time = _number(_nested(rec, "flyability", "flight_time_s"))
        alts, text, route = _altitudes(item)
        return [RouteLayer(label, "route", item.segments, color, length, time, clear,
                           item.source, alts, text,
                           None if route is None else _strip(route, scene))]
    out = []
    plans = rec.get("plans") or []
    for i, plan in enumerate(plans[:-1] if len(plans) > 1 else []):
        segs = np.asarray(plan.get("segments") or np.zeros((0, 4, 2)), dtype=float)
        if segs.ndim == 3 and segs.shape[0] and segs.shape[1:] == (4, 2):
            out.append(RouteLayer(f"{label} plan {i}", "plan", segs, "#8a8a8a",
                                  float(bezier.arc_length(segs).sum()), source=item.source))
    alts, text, route = _altitudes(item)  # a 3-D flight (fly --3d): its flown profile
    strip = None
    if route is not None:
        from flypath.replanning.flight3d import with_popups

        strip = _strip(route, with_popups(scene))  # the roofs beneath: the pop-ups met too
    out.append(RouteLayer(label, "flight", item.segments, color, length,
                          _number(rec.get("flight_time_s")), clear, item.source, alts, text,
                          strip))
    return out


def _altitudes(item: ViewInput) -> tuple[Float | None, str, Any]:
    """A 3-D route file's per-segment altitude range, its summary (:class:`RouteLayer`) and
    its :class:`~flypath.route3d.Route3D`; ``(None, "", None)`` for a level route."""
    from flypath.certified3d import profile_max, profile_min
    from flypath.plan3d import route_of

    try:
        route = route_of(item.record, item.segments)
    except FlypathError as exc:
        raise ViewError(f"{item.source}: {exc}") from None
    if route is None:
        return None, "", None
    length = bezier.arc_length(item.segments)
    s1 = np.cumsum(length)
    s0 = s1 - length
    alts = np.column_stack([profile_min(route.profile, s0, s1),
                            profile_max(route.profile, s0, s1)])
    block = item.record["route3d"]
    cert = (block.get("certificate") or {}).get("ok")
    ver = (block.get("verification") or {}).get("ok")
    parts = [f"3-D: take-off {route.start_z:g} to {route.profile.z[0]:.1f} m, cruise "
             f"{route.cruise_m:g} m, landing {route.profile.z[-1]:.1f} to {route.goal_z:g} m"]
    if _number(block.get("length_m")) is not None:
        parts.append(f"{block['length_m']:.1f} m in 3-D")
    if _number(block.get("trip_s")) is not None:
        parts.append(f"trip {block['trip_s']:.1f} s")
    if ver is not None:
        parts.append("verified in 3-D" if ver else "3-D check FAILED")
    if cert is not None:
        parts.append("certified" if cert else "not certified")
    return alts, ", ".join(parts), route


def map_view(inputs: list[ViewInput]) -> MapView:
    """The scene and the layers of the files read, routes coloured in the order given."""
    scene = _scene_of(inputs)
    routes: list[RouteLayer] = []
    detections: list[Any] = []
    drawn = [i for i in inputs if i.kind != "scenario"]
    for n, item in enumerate(drawn):
        routes.extend(_layers(item, PALETTE[n % len(PALETTE)], scene))
        events = (item.record.get("events") or []) if item.kind == "flight" else []
        for ev in events:
            pos = ev.get("position") if isinstance(ev, dict) else None
            if isinstance(pos, list) and len(pos) == 2 and all(_number(v) is not None
                                                               for v in pos):
                detections.append(pos)
    routes.sort(key=lambda r: r.kind != "plan")  # abandoned plans beneath the routes
    det = np.asarray(detections, dtype=float).reshape(-1, 2)
    return MapView(_layer_of(scene, drawn), tuple(routes), det)


def _layer_of(scene: Scenario, drawn: list[ViewInput]) -> Scenario:
    """The scene, or its layer at the altitude the drawn routes were planned at (``plan
    --altitude``), so that what they fly over is drawn as such and not as in their way."""
    alts = {planned_altitude(i.record) for i in drawn}
    if len(alts) > 1:
        raise ViewError("the files were planned at different altitudes ("
                        + ", ".join("none" if a is None else f"{a:g} m" for a in alts)
                        + "): view them apart")
    alt = next(iter(alts), None)
    if alt is None:
        return scene
    try:
        return planned_scene(scene, drawn[0].record)
    except FlypathError as exc:
        raise ViewError(f"{drawn[0].source}: its layer at {alt:g} m: {exc}") from None


def load_view(args: list[str]) -> MapView:
    """:func:`map_view` of the files (or ``DRONE=FILE``, or a bundled scene) named."""
    return map_view([read_view_file(a) for a in args])


def geo_fit(scenario: Scenario, degree: int = 3, n: int = 15) -> dict[str, Any] | None:
    """Latitude and longitude over the map as two polynomials of ``degree`` in the map's
    normalised coordinates, fitted to the scene's local frame (pyproj's azimuthal
    equidistant projection about its ``geo.origin``) on an ``n`` x ``n`` grid, with the
    largest error on a grid between those points, in metres. ``None`` without an origin;
    ``{"error": ...}`` where pyproj is missing."""
    origin = _nested(dict(scenario.geo or {}), "origin")
    if not isinstance(origin, list | tuple) or len(origin) != 2:
        return None
    from flypath.world.geo import LocalFrame

    lo, hi = np.asarray(scenario.lo, float), np.asarray(scenario.hi, float)
    mid, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, 1e-9)
    powers = [(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)]

    def basis(u: Float) -> Float:
        return np.stack([u[:, 0] ** i * u[:, 1] ** j for i, j in powers], axis=1)

    try:
        frame = LocalFrame(float(origin[0]), float(origin[1]))
        g = np.linspace(-1, 1, n)
        u = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
        lonlat = frame.to_lonlat(mid + u * half)
        h = (g[:-1] + g[1:]) / 2
        v = np.stack(np.meshgrid(h, h), axis=-1).reshape(-1, 2)
        truth = frame.to_lonlat(mid + v * half)
    except FlypathError as exc:
        return {"error": str(exc)}
    coef, *_ = np.linalg.lstsq(basis(u), lonlat, rcond=None)
    err = basis(v) @ coef - truth
    m_per_deg = 111_320.0 * np.array([math.cos(math.radians(float(origin[0]))), 1.0])
    return {"origin": [float(origin[0]), float(origin[1])], "mid": mid.tolist(),
            "half": half.tolist(), "powers": powers, "lon": coef[:, 0].tolist(),
            "lat": coef[:, 1].tolist(),
            "max_error_m": float(np.abs(err * m_per_deg).max())}


def _segment_stats(world: World, segs: Float) -> dict[str, list[float]]:
    """Per segment: length, its start's distance along the route, the largest curvature and
    the smallest clearance to the true obstacles at :data:`SEGMENT_SAMPLES` + 1 points."""
    if not segs.shape[0]:
        return {"len": [], "s0": [], "kmax": [], "clear": []}
    t = np.linspace(0.0, 1.0, SEGMENT_SAMPLES + 1)
    length = bezier.arc_length(segs)
    kmax = bezier.curvature(segs, t).max(axis=1)
    if world.obstacles:
        clear = clearance(world, bezier.evaluate(segs, t)).min(axis=1)
    else:
        clear = np.full(segs.shape[0], np.inf)
    s0 = np.concatenate([[0.0], np.cumsum(length)[:-1]])

    def rounded(a: Float, digits: int) -> list[float]:
        return [round(float(x), digits) if math.isfinite(x) else -1.0 for x in a]

    return {"len": rounded(length, 3), "s0": rounded(s0, 3), "kmax": rounded(kmax, 5),
            "clear": rounded(clear, 3)}


def _num(x: float, digits: int) -> str:
    s = f"{x:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _ring_d(ring: Any, digits: int) -> str:
    xy = np.asarray(ring, dtype=float)
    pts = " ".join(f"{_num(x, digits)} {_num(y, digits)}" for x, y in xy)
    return f"M{pts}Z"


def _shape_svg(obs: Obstacle, digits: int, attrs: str = "") -> str:
    if isinstance(obs, Rect):
        (x0, y0), (x1, y1) = obs.min, obs.max
        return (f'<rect x="{_num(x0, digits)}" y="{_num(y0, digits)}" '
                f'width="{_num(x1 - x0, digits)}" height="{_num(y1 - y0, digits)}"{attrs}/>')
    if isinstance(obs, Circle):
        (cx, cy), r = obs.center, obs.radius
        return (f'<circle cx="{_num(cx, digits)}" cy="{_num(cy, digits)}" '
                f'r="{_num(r, digits)}"{attrs}/>')
    assert isinstance(obs, Polygon)
    d = "".join(_ring_d(r, digits) for r in (obs.exterior, *obs.holes))
    return f'<path d="{d}"{attrs}/>'


def _segments_d(segs: Float, digits: int) -> list[str]:
    """Each cubic as an SVG path: ``M p0 C p1 p2 p3``."""
    out = []
    for seg in segs:
        (a, b), *rest = seg
        ctrl = " ".join(f"{_num(x, digits)} {_num(y, digits)}" for x, y in rest)
        out.append(f"M{_num(a, digits)} {_num(b, digits)}C{ctrl}")
    return out


def _digits(scenario: Scenario) -> int:
    """Decimals of the coordinates written: centimetres, or finer on a small map."""
    span = max(scenario.hi[0] - scenario.lo[0], scenario.hi[1] - scenario.lo[1])
    return 2 if span >= 50 else 3


def _map_svg(view: MapView, digits: int) -> list[str]:
    sc = view.scenario
    (x0, y0), (x1, y1) = sc.lo, sc.hi
    shapes = "".join(_shape_svg(o, digits) for o in sc.obstacles)
    out = [f'<defs><g id="obstacle-shapes">{shapes}</g></defs>']
    if sc.safety_margin > 0:  # the exact offset: a round-joined stroke twice the margin wide
        out.append(f'<use href="#obstacle-shapes" class="margin" '
                   f'style="stroke-width:{_num(2 * sc.safety_margin, digits)}"/>')
    out.append('<use href="#obstacle-shapes" class="obstacles"/>')
    if sc.below:  # a layer's: what its routes fly over
        out.insert(0, '<g class="flown-over">' + "".join(_shape_svg(o, digits)
                                                         for o in sc.below) + "</g>")
    footprints = [fp for fp in sc.reduced_from if fp is not None]
    if footprints:
        out.append('<g class="footprint">' + "".join(_shape_svg(fp, digits)
                                                    for fp in footprints) + "</g>")
    for z in sc.zones:
        title = f"<title>{html.escape(z.name)}</title>" if z.name else ""
        out.append(f'<g class="zone">{_shape_svg(z.shape, digits)}{title}</g>')
    if sc.boundary is not None:
        box = _ring_d([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], digits)
        out.append(f'<path class="outside" d="{box}{_ring_d(sc.boundary.exterior, digits)}"/>')
    if sc.events:
        out.append('<g class="popup">' + "".join(_shape_svg(ev.obstacle, digits)
                                                for ev in sc.events) + "</g>")
    out.append(f'<rect class="bounds" x="{_num(x0, digits)}" y="{_num(y0, digits)}" '
               f'width="{_num(x1 - x0, digits)}" height="{_num(y1 - y0, digits)}"/>')
    return out


def _routes_svg(view: MapView, digits: int) -> list[str]:
    out = []
    for r, layer in enumerate(view.routes):
        paths = "".join(f'<path class="seg" data-r="{r}" data-s="{s}" d="{d}"/>'
                        for s, d in enumerate(_segments_d(layer.segments, digits)))
        out.append(f'<g class="route {layer.kind}" data-r="{r}" '
                   f'style="stroke:{layer.color}">{paths}</g>')
    return out


def _markers_svg(view: MapView, digits: int) -> list[str]:
    """Start, goal, each route's stops (its ends) and detections: circles whose radius the
    script keeps at a few pixels."""
    def dot(p: Any, cls: str, extra: str = "") -> str:
        return (f'<circle class="marker {cls}" cx="{_num(p[0], digits)}" '
                f'cy="{_num(p[1], digits)}" r="1"{extra}/>')

    sc = view.scenario
    out = [dot(p, "detection") for p in view.detections]
    for r, layer in enumerate(view.routes):
        if layer.kind != "plan" and layer.segments.shape[0]:
            extra = f' data-r="{r}" style="fill:{layer.color}"'
            out += [dot(layer.segments[0, 0], "stop", extra),
                    dot(layer.segments[-1, 3], "stop", extra)]
    out += [dot(sc.start, "start"), dot(sc.goal, "goal")]
    return out


def _page_data(view: MapView) -> dict[str, Any]:
    sc = view.scenario
    world = sc.world(0.0).of_kinds("obstacle")
    routes = []
    for layer in view.routes:
        w = world
        if layer.kind == "flight" and sc.events:  # a flight is measured to its pop-ups too
            w = World.from_obstacles(world.lo, world.hi,
                                     (*world.obstacles, *(e.obstacle for e in sc.events)))
        routes.append({"label": layer.label, "kind": layer.kind, "color": layer.color,
                       "source": Path(layer.source).name, "length_m": round(layer.length_m, 3),
                       "flight_time_s": layer.flight_time_s,
                       "min_clearance_m": layer.min_clearance_m,
                       "ctrl": np.round(layer.segments.reshape(-1, 8), 3).tolist(),
                       "alt": None if layer.altitudes is None
                       else np.round(layer.altitudes, 2).tolist(),
                       "summary3d": layer.summary3d, "strip": layer.strip is not None,
                       **_segment_stats(w, layer.segments)})
    scale = _strip_scale(view)
    return {"scene": {"name": sc.name, "lo": list(sc.lo), "hi": list(sc.hi),
                      "margin": sc.safety_margin, "obstacles": len(sc.obstacles),
                      "zones": len(sc.zones), "popups": len(sc.events)},
            "geo": geo_fit(sc), "routes": routes,
            "strip": None if scale is None else {"smax": scale[0], "width": STRIP_W}}


def _asset(name: str) -> str:
    return (resources.files("flypath") / "plotting" / name).read_text(encoding="utf-8")


def _script_json(data: Any) -> str:
    """JSON safe inside a ``<script>`` element (no ``</script>`` or ``<!--`` can close it)."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _legend(view: MapView) -> str:
    rows = []
    if view.scenario.cruise_altitude is not None:
        rows.append(f"<small>planned at {view.scenario.cruise_altitude:g} m: "
                    f"{len(view.scenario.below)} obstacles flown over (dashed)</small>")
    for r, layer in enumerate(view.routes):
        what = {"route": "route", "flight": "flown route", "plan": "abandoned plan"}[layer.kind]
        time = f", {layer.flight_time_s:.1f} s" if layer.flight_time_s is not None else ""
        rows.append(f'<label><input type="checkbox" checked data-r="{r}">'
                    f'<span class="swatch" style="background:{layer.color}"></span>'
                    f"{html.escape(layer.label)} <small>{what}, {layer.length_m:.1f} m{time}"
                    "</small></label>")
        if layer.summary3d:
            rows.append(f"<small>{html.escape(layer.summary3d)}</small>")
    return "".join(rows)


def _strip(route: Any, scene: Scenario) -> AltitudeStrip:
    """The :class:`AltitudeStrip` of a :class:`~flypath.route3d.Route3D` over ``scene``'s
    roofs (as the figure of ``plan3d`` draws its profile panel)."""
    from flypath.route3d import Roofs, roof_floor, sample_route

    per = max(4, min(64, -(-STRIP_POINTS // max(1, route.segments.shape[0]))))
    smp = sample_route(route, per)
    # a route of many segments: every k-th sample, the last kept (about STRIP_POINTS)
    keep = np.unique(np.r_[np.arange(0, smp.s.shape[0], max(1, smp.s.shape[0] // STRIP_POINTS)),
                           smp.s.shape[0] - 1])
    pts, s = smp.points[keep], smp.s[keep]
    margin = scene.safety_margin
    roofs = roof_floor(Roofs.of_scene(scene, margin), pts[:, :2], margin)
    return AltitudeStrip(s, pts[:, 2], roofs, float(route.start_z), float(route.goal_z))


def _nice_step(span: float, most: int) -> float:
    """The smallest of 1, 2, 2.5, 5 times a power of ten giving at most ``most`` steps."""
    if span <= 0:
        return 1.0
    base = 10.0 ** math.floor(math.log10(span / most))
    return next(k * base for k in (1.0, 2.0, 2.5, 5.0, 10.0) if span / (k * base) <= most)


def _strip_scale(view: MapView) -> tuple[float, float] | None:
    """The profile strip's distance and altitude ranges (m), or None (no 3-D route)."""
    strips = [r.strip for r in view.routes if r.strip is not None]
    if not strips:
        return None
    from flypath.world.scenario import DEFAULT_ALTITUDE_BAND

    top = (view.scenario.altitude_band or DEFAULT_ALTITUDE_BAND)[1]
    smax = max(float(st.s[-1]) for st in strips) or 1.0
    zmax = 1.08 * max(top, *(float(max(st.z.max(), st.start_z, st.goal_z)) for st in strips))
    return smax, zmax


def _strip_html(view: MapView) -> str:
    """The profile strip under the map (empty without a 3-D route): each 3-D route's altitude
    against the distance along it, the roofs beneath it, the altitude band; an SVG stretched
    to the page's width, its tick labels as HTML placed by fractions of it."""
    scale = _strip_scale(view)
    if scale is None:
        return ""
    smax, zmax = scale

    def xy(s: Float, z: Float) -> str:
        x = np.round(STRIP_W * np.asarray(s) / smax, 2)
        y = np.round(STRIP_H * (1.0 - np.asarray(z) / zmax), 2)
        return " ".join(f"{a:g},{b:g}" for a, b in zip(x.tolist(), y.tolist(), strict=True))

    from flypath.world.scenario import DEFAULT_ALTITUDE_BAND

    band = view.scenario.altitude_band or DEFAULT_ALTITUDE_BAND
    out = [f'<polyline class="band" points="{xy(np.array([0.0, smax]), np.array([z, z]))}"/>'
           for z in band]
    for r, layer in enumerate(view.routes):
        st = layer.strip
        if st is None:
            continue
        under = xy(np.r_[st.s[0], st.s, st.s[-1]], np.r_[0.0, st.roofs, 0.0])
        legs = (f"M{xy(st.s[:1], np.array([st.start_z]))}L{xy(st.s[:1], st.z[:1])}"
                f"M{xy(st.s[-1:], st.z[-1:])}L{xy(st.s[-1:], np.array([st.goal_z]))}")
        # the roofs beneath first (under every route's line), each in its route's group
        out.insert(0, f'<g class="route strip-roofs" data-r="{r}">'
                      f'<polygon class="roofs" points="{under}"/></g>')
        out.append(f'<g class="route strip-route" data-r="{r}" style="stroke:{layer.color}">'
                   f'<polyline class="alt" points="{xy(st.s, st.z)}"/>'
                   f'<path class="leg" d="{legs}"/></g>')
    out.append('<rect id="strip-hl" class="hidden" x="0" y="0" width="0" '
               f'height="{STRIP_H:g}"/>')
    ticks = []
    dz, ds = _nice_step(zmax, 5), _nice_step(smax, 8)
    for z in np.arange(0.0, zmax, dz):
        f = 1.0 - z / zmax
        ticks.append(f'<span class="tick y" style="top:calc(22px + {100 * f:.3f}% - '
                     f'{44 * f:.3f}px)">{z:g}</span>')
    for s in np.arange(0.0, smax * (1 + 1e-9), ds):
        f = s / smax
        ticks.append(f'<span class="tick x" style="left:calc(46px + {100 * f:.3f}% - '
                     f'{58 * f:.3f}px)">{s:g}</span>')
    caption = (f"altitude (m) along the route (m); grey: the roofs beneath plus the "
               f"{view.scenario.safety_margin:g} m margin; dashed: the band "
               f"{band[0]:g}-{band[1]:g} m")
    return (f'<div id="profile"><span class="caption">{html.escape(caption)}</span>'
            f'<svg id="strip" xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {STRIP_W:g} '
            f'{STRIP_H:g}" preserveAspectRatio="none">{"".join(out)}</svg>{"".join(ticks)}'
            "</div>")


def view_html(view: MapView, *, title: str | None = None) -> str:
    """The page, as text: self-contained (inline SVG, style and script; no network)."""
    return _page(view, title, _page_data(view))


def _page(view: MapView, title: str | None, data: dict[str, Any]) -> str:
    sc = view.scenario
    digits = _digits(sc)
    (x0, y0), (x1, y1) = sc.lo, sc.hi
    pad = 0.03 * max(x1 - x0, y1 - y0)
    box = (f"{_num(x0 - pad, digits)} {_num(-y1 - pad, digits)} "
           f"{_num(x1 - x0 + 2 * pad, digits)} {_num(y1 - y0 + 2 * pad, digits)}")
    name = html.escape(title or f"flypath: {sc.name}")
    strip = _strip_html(view)
    body_class = ' class="with-strip"' if strip else ""
    body = "".join(_map_svg(view, digits) + _routes_svg(view, digits)
                   + ['<path id="highlight" d=""/>'] + _markers_svg(view, digits))
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
        f"<title>{name}</title><style>{_asset('viewer.css')}</style></head>"
        f"<body{body_class}>"
        f'<header><b>{html.escape(sc.name)}</b> <span id="counts">{len(sc.obstacles)} '
        f"obstacles, {len(sc.zones)} no-fly zones, {len(sc.events)} pop-ups, "
        f'{sum(r.kind != "plan" for r in view.routes)} routes</span>'
        '<button id="fit" type="button">Fit</button></header>'
        f'<div id="legend">{_legend(view)}</div>'
        f'<svg id="map" xmlns="http://www.w3.org/2000/svg" viewBox="{box}" '
        f'data-home="{box}"><g id="world" transform="scale(1 -1)">{body}</g></svg>'
        f'{strip}<div id="readout" hidden></div><div id="pointer"></div>'
        f'<script type="application/json" id="flypath-data">{_script_json(data)}'
        f"</script><script>{_asset('viewer.js')}</script></body></html>\n")


def write_view(path: str | os.PathLike[str], view: MapView, *, title: str | None = None
               ) -> ViewPage:
    """Write :func:`view_html` to ``path`` (whole or not at all). ``geographic`` in the answer:
    the page reads out latitude and longitude (the scene has an origin and pyproj is there)."""
    data = _page_data(view)
    text = _page(view, title, data)
    with atomic_open(path) as fh:
        fh.write(text)
    geo = data["geo"]
    return ViewPage(str(path), len(text.encode("utf-8")), len(view.scenario.obstacles),
                    sum(r.kind != "plan" for r in view.routes),
                    sum(int(r.segments.shape[0]) for r in view.routes),
                    geo is not None and "error" not in geo)
