"""Scenarios from the maps operators have: GeoJSON building footprints, ROS map_server
occupancy grids and Moving AI grid maps.

* **GeoJSON** (``Polygon`` / ``MultiPolygon`` features in lon/lat, as exported from
  OpenStreetMap): each footprint is projected to local metres about ``origin`` (azimuthal
  equidistant, :class:`flypath.world.geo.LocalFrame`) and written as a ``polygon`` obstacle as
  it is: any orientation, convex or not, with its holes (courtyards); every part of a
  ``MultiPolygon`` is a footprint of its own. A self-intersecting ring is repaired
  (``shapely.make_valid``, the area it encloses kept) and counted in the description. With
  ``simplify`` (m) every footprint is simplified *outwards*: grown by the tolerance, simplified
  within it, and joined with the original, so the result is never smaller than the footprint
  (it may be up to the tolerance larger). No-fly zones come from features whose property
  ``flypath`` is ``"zone"`` (``"name"`` names them; a ``Point`` with a ``radius`` in metres is a
  circular zone; ``"floor"`` and ``"ceiling"``, in metres above the ground, the altitudes it
  restricts), or from a second file where every feature is a zone; a feature with
  ``flypath: "boundary"`` is the keep-in operating area.
* **Occupancy grids** (ROS ``map.yaml`` + PGM/PNG; Moving AI ``type octile`` maps): occupied
  cells are merged into one outline per connected block (holes kept, collinear vertices
  dropped): no seams between touching cells, and a few vertices per block instead of a
  rectangle per run of cells. An outline that is a rectangle is written as a ``rect``. Unknown
  cells of a ROS map count as occupied (conservative).

Every importer writes a safety margin into the scene (:data:`DEFAULT_MARGIN_M`; for grid maps
at most :data:`GRID_MARGIN_CELLS` of a cell, see there) and returns scenario data (a dict in the
scenario file format) that :func:`flypath.world.scenario_from_dict` validates; bad input raises
:class:`flypath.errors.ScenarioError` naming the problem.
"""

from __future__ import annotations

import io
import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from flypath._files import parse_json, read_regular
from flypath.errors import ScenarioError
from flypath.limits import check_limit
from flypath.world.geo import LocalFrame

__all__ = ["import_geojson", "import_ros_map", "import_movingai", "grid_rectangles",
           "grid_outlines", "import_map", "DEFAULT_MARGIN_M", "GRID_MARGIN_CELLS"]

DEFAULT_MARGIN_M = 2.0
"""The safety margin (m) importers and ``flypath generate city`` write into a scene: the
clearance every route keeps from every footprint, zone and the boundary. Our choice from
operator practice, not a regulation: about 1 m of half-span for a mid-size delivery multirotor
plus about 1 m for position error between buildings. Regulators' fixed distances (the UK
Drone Code's 50 m from buildings, Norway's 50 m) cannot be kept in a street at all: flying
there is a specific-category operation whose operator sets and justifies this buffer, so set
yours with ``--safety-margin``."""
GRID_MARGIN_CELLS = 0.45
"""Grid maps get ``min(DEFAULT_MARGIN_M, 0.45 cell)``: a start or goal on a free cell's centre
is only half a cell from a blocked neighbour, so a larger default would make every cell beside a
wall unusable (on 2 m cells: 0.9 m; the blocked cells themselves already cover each building
with up to a cell to spare)."""

MOVINGAI_BLOCKED = set("@OTW")
"""Moving AI terrain: ``.`` ``G`` ``S`` passable; ``@`` ``O`` out of bounds, ``T`` trees and
``W`` water blocked (a drone at fixed altitude treats all as obstacles to be safe)."""


def grid_rectangles(occupied: NDArray[np.bool_]) -> list[tuple[int, int, int, int]]:
    """Cover the True cells of ``occupied`` ``(rows, cols)`` exactly with rectangles
    ``(row0, col0, row1, col1)`` (inclusive), merging row runs with equal columns downwards."""
    rows, cols = occupied.shape
    open_runs: dict[tuple[int, int], int] = {}  # (c0, c1) -> first row
    out: list[tuple[int, int, int, int]] = []
    for r in range(rows + 1):
        runs: set[tuple[int, int]] = set()
        if r < rows:
            line = occupied[r]
            padded = np.concatenate([[False], line, [False]]).astype(np.int8)
            d = np.diff(padded)
            starts = np.nonzero(d == 1)[0]
            ends = np.nonzero(d == -1)[0] - 1
            runs = set(zip(starts.tolist(), ends.tolist(), strict=True))
        for key in list(open_runs):
            if key not in runs:
                out.append((open_runs.pop(key), key[0], r - 1, key[1]))
        for key in runs:
            open_runs.setdefault(key, r)
    return out


def grid_outlines(occupied: NDArray[np.bool_], cell: float, origin_xy: tuple[float, float]
                  ) -> list[shapely.Polygon]:
    """The occupied cells as polygons in metres, one per connected block (cells sharing an
    edge; blocks that touch only at a corner stay apart), holes kept, collinear vertices
    dropped. Row 0 is the top of the grid; y grows upwards."""
    rows = occupied.shape[0]
    x0, y0 = origin_xy
    rects = grid_rectangles(occupied)
    if not rects:
        return []
    r = np.array(rects, dtype=float)
    boxes = shapely.box(x0 + r[:, 1] * cell, y0 + (rows - 1 - r[:, 2]) * cell,
                        x0 + (r[:, 3] + 1) * cell, y0 + (rows - r[:, 0]) * cell)
    union = shapely.union_all(boxes)
    parts = [shapely.simplify(g, 0.0) for g in shapely.get_parts(union)]
    return [shapely.geometry.polygon.orient(g, 1.0) for g in parts if g.area > 0]


def _polygon_entry(g: shapely.Polygon, digits: int | None = None, rects: bool = False
                   ) -> dict[str, Any]:
    """A polygon as a scenario obstacle (with ``rects``: a ``rect`` when it is an
    axis-aligned rectangle)."""
    def ring(coords: Any) -> list[list[float]]:
        pts = np.asarray(coords, dtype=float)[:-1]
        if digits is not None:
            pts = np.round(pts, digits)
        return pts.tolist()

    ext = ring(g.exterior.coords)
    if rects and not g.interiors and len(ext) == 4:
        xs = sorted({p[0] for p in ext})
        ys = sorted({p[1] for p in ext})
        if len(xs) == 2 and len(ys) == 2:
            return {"type": "rect", "min": [xs[0], ys[0]], "max": [xs[1], ys[1]]}
    out: dict[str, Any] = {"type": "polygon", "points": ext}
    if g.interiors:
        out["holes"] = [ring(h.coords) for h in g.interiors]
    return out


def _grid_scene(occupied: NDArray[np.bool_], cell: float, origin_xy: tuple[float, float],
                name: str, start: Any, goal: Any, source: str,
                safety_margin: float | None = None) -> dict[str, Any]:
    rows, cols = occupied.shape
    x0, y0 = origin_xy
    outlines = grid_outlines(occupied, cell, origin_xy)
    obstacles = [_polygon_entry(g, rects=True) for g in outlines]
    margin = min(DEFAULT_MARGIN_M, GRID_MARGIN_CELLS * cell) if safety_margin is None \
        else _margin(safety_margin)
    return {
        "name": name, "units": "m",
        "description": f"imported from {source}: {int(occupied.sum())} occupied cells of "
                       f"{cell:g} m merged into {len(obstacles)} outlines",
        "bounds": {"min": [x0, y0], "max": [x0 + cols * cell, y0 + rows * cell]},
        "start": _pt(start, "start"), "goal": _pt(goal, "goal"), "obstacles": obstacles,
        "safety_margin": margin,
    }


def _margin(value: Any) -> float:
    try:
        m = float(value)
    except (TypeError, ValueError):
        raise ScenarioError("safety_margin", value, "must be a number >= 0 (m)") from None
    if not (math.isfinite(m) and m >= 0):
        raise ScenarioError("safety_margin", value, "must be a number >= 0 (m)")
    return m


def _pt(value: Any, name: str) -> list[float]:
    if value is None:
        raise ScenarioError(name, None, "give it with --" + name + " X,Y (metres)")
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ScenarioError(name, value, "expected X,Y in metres") from None
    return [x, y]


def _read_geojson(path: str | os.PathLike[str]) -> list[Any]:
    try:
        doc = parse_json(read_regular(path).decode("utf-8"))  # no duplicate keys, no deep nest
    except ScenarioError:
        raise
    except ValueError as exc:
        raise ScenarioError("<file>", str(path), f"not valid JSON: {exc}") from None
    if not isinstance(doc, dict) or doc.get("type") not in ("FeatureCollection", "Feature",
                                                             "Polygon", "MultiPolygon", "Point"):
        raise ScenarioError("type", doc.get("type") if isinstance(doc, dict) else doc,
                            "not GeoJSON: expected a FeatureCollection, Feature or Polygon")
    features = doc.get("features") if doc["type"] == "FeatureCollection" else [doc]
    if not isinstance(features, list):
        raise ScenarioError("features", features, "expected a list of features")
    check_limit("features", len(features), field="features", error=ScenarioError,
                shown=f"{len(features)} features")
    return features


def _ring_lonlat(ring: Any, where: str) -> NDArray[np.float64]:
    """A GeoJSON ring as ``(n, 2)`` lon/lat, checked (projected later, all rings at once)."""
    if not isinstance(ring, list):
        raise ScenarioError(where, ring, "expected a ring of [lon, lat] positions")
    pts = list(ring)
    if len(pts) >= 2 and pts[0] == pts[-1]:
        pts = pts[:-1]  # GeoJSON rings repeat the first position
    if len(pts) < 3:
        raise ScenarioError(where, ring, "a footprint needs at least 3 distinct points")
    try:
        lonlat = np.array([[float(p[0]), float(p[1])] for p in pts])
    except (TypeError, ValueError, IndexError):
        raise ScenarioError(where, ring, "positions must be [lon, lat] numbers") from None
    if not np.isfinite(lonlat).all():
        raise ScenarioError(where, ring, "positions must be finite numbers")
    return lonlat


def _projected(features: list[tuple[str, str, list[Any]]], frame: LocalFrame
               ) -> list[tuple[str, str, list[Any]]]:
    """:func:`_feature_shapes`' results with every footprint's rings (lon/lat) projected to
    metres in one call (one projection for the whole file, not one per footprint) and made
    shapely polygons; circle zones (dicts) as they are."""
    rings = [r for _, _, shapes in features for s in shapes if isinstance(s, list) for r in s]
    if not rings:
        return features
    xy = np.asarray(frame.to_xy(np.concatenate(rings)), dtype=float)
    parts = iter(np.split(xy, np.cumsum([len(r) for r in rings])[:-1]))
    out = []
    for role, name, shapes in features:
        made = []
        for s in shapes:
            if isinstance(s, list):
                ring_xy = [next(parts) for _ in s]
                s = shapely.Polygon(ring_xy[0], ring_xy[1:])
            made.append(s)
        out.append((role, name, made))
    return out


def osm_base(props: Any, height: float | None) -> float:
    """A footprint's base (m) from its OSM tags: ``min_height`` (metres, or feet), else
    ``building:min_level`` times :data:`LEVEL_M`; 0 (on the ground, the safe side) where there
    is none, it cannot be read, or it is not below ``height``."""
    if not isinstance(props, dict) or height is None:
        return 0.0
    for key in ("min_height", "building:min_level"):
        if key in props:
            value, bad = osm_height({"height" if key == "min_height" else "building:levels":
                                     props[key]})
            return value if not bad and value is not None and value < height else 0.0
    return 0.0


def _heights_and_limits(feats: list[Any]) -> list[tuple[Any, ...]]:
    """Per feature: its OSM height, whether a height tag was unreadable
    (:func:`osm_height`), its zone altitudes (:func:`_zone_limits`) and its base
    (:func:`osm_base`)."""
    out = []
    for f in feats:
        props = f.get("properties") if isinstance(f, dict) else None
        h, bad = osm_height(props)
        out.append((h, bad, _zone_limits(f), osm_base(props, h)))
    return out


def _tops(height: float | None, base: float) -> dict[str, float]:
    """An obstacle entry's ``height`` and ``base`` where it has them."""
    return {} if height is None else {"height": height, **({"base": base} if base else {})}


def _zone_limits(feat: Any) -> dict[str, Any]:
    """A zone feature's ``floor`` and ``ceiling`` properties (m above the ground), as given:
    the scenario checks them."""
    props = feat.get("properties") if isinstance(feat, dict) else None
    if not isinstance(props, dict):
        return {}
    return {k: props[k] for k in ("floor", "ceiling") if k in props}


def _feature_shapes(feat: Any, where: str, frame: LocalFrame
                    ) -> tuple[str, str, list[Any]]:
    """(role, name, shapes) of one feature: role ``obstacle``, ``zone``, ``boundary`` or
    ``skip`` (points and lines that are not zones); shapes are polygons as lists of lon/lat
    rings (see :func:`_projected`), or a circle zone's scenario entry (in metres)."""
    if isinstance(feat, dict) and feat.get("type") == "Feature" and feat.get("geometry") is None:
        return "skip", "", []  # a feature without a location (legal GeoJSON): nothing to avoid
    geom = feat.get("geometry", feat) if isinstance(feat, dict) else None
    if not isinstance(geom, dict):
        raise ScenarioError(where, feat, "expected a GeoJSON feature")
    props = feat.get("properties") if isinstance(feat.get("properties"), dict) else {}
    role = str(props.get("flypath", "obstacle"))
    if role not in ("obstacle", "zone", "boundary"):
        raise ScenarioError(f"{where}.properties.flypath", role,
                            "expected 'zone' or 'boundary' (or no such property)")
    name = str(props.get("name", "") or "")
    kind = geom.get("type")
    coords = geom.get("coordinates")
    if kind == "Point" and role == "zone":
        radius = props.get("radius")
        if not isinstance(radius, int | float) or not (math.isfinite(radius) and radius > 0):
            raise ScenarioError(f"{where}.properties.radius", radius,
                                "a point zone needs a radius > 0 (m)")
        try:
            xy = frame.to_xy(np.array([[float(coords[0]), float(coords[1])]]))[0]  # type: ignore[index]
        except (TypeError, ValueError, IndexError):
            raise ScenarioError(f"{where}.geometry.coordinates", coords,
                                "expected [lon, lat]") from None
        return role, name, [{"type": "circle", "center": [round(float(xy[0]), 4),
                                                          round(float(xy[1]), 4)],
                             "radius": float(radius)}]
    if kind == "Polygon":
        polys = [coords]
    elif kind == "MultiPolygon":
        polys = coords if isinstance(coords, list) else [None]
    else:
        return "skip", name, []
    out = []
    for j, rings in enumerate(polys):
        at = f"{where}.geometry.coordinates" + (f"[{j}]" if kind == "MultiPolygon" else "")
        if not isinstance(rings, list) or not rings:
            raise ScenarioError(at, rings, "expected a list of rings")
        out.append([_ring_lonlat(r, f"{at}[{k}]") for k, r in enumerate(rings)])
    return role, name, out


LEVEL_M = 3.0
"""Metres per storey, for an OSM footprint that gives ``building:levels`` but no ``height``."""
_NUMBER = re.compile(r"^\s*([0-9]+(?:\.[0-9]*)?|\.[0-9]+)\s*(m|metres|meters|ft|feet|')?\s*$")


def osm_height(props: Any) -> tuple[float | None, bool]:
    """A footprint's height (m) from its OSM tags, and whether a tag was there but unreadable:
    ``height`` (metres, or feet with ``ft`` / ``'``), else ``building:levels`` (plus
    ``roof:levels``) times :data:`LEVEL_M` (an estimate: a taller storey is higher); ``None``:
    no usable height (the footprint is then a wall to any altitude, which is safe)."""
    if not isinstance(props, dict):
        return None, False
    for key, scale in (("height", 1.0), ("building:levels", LEVEL_M)):
        raw = props.get(key)
        if raw is None:
            continue
        if isinstance(raw, bool) or not isinstance(raw, int | float | str):
            return None, True
        m = _NUMBER.match(str(raw))
        if m is None:
            return None, True
        value = round(float(m.group(1)) * scale
                      * (0.3048 if m.group(2) in ("ft", "feet", "'") else 1.0), 3)
        if key == "building:levels":
            roof, bad = osm_height({"building:levels": props["roof:levels"]}) \
                if "roof:levels" in props else (0.0, False)
            if bad:
                return None, True
            value += roof or 0.0
        if not (math.isfinite(value) and 0 < value <= 10_000):
            return None, True
        return value, False
    return None, False


def _heights_note(obstacles: list[dict[str, Any]], unreadable: int) -> str:
    """What the description says of the footprints' heights."""
    with_height = sum("height" in o for o in obstacles)
    if not (with_height or unreadable):
        return ""
    return f", {with_height} with heights" + (
        f" ({unreadable} unreadable, taken as walls)" if unreadable else "")


def _repaired(g: shapely.Polygon) -> tuple[list[shapely.Polygon], bool]:
    """``g`` as valid polygons (a self-intersecting ring keeps the area it encloses) and
    whether it needed repair."""
    if g.is_valid:
        return [g], False
    parts = shapely.get_parts(shapely.get_parts(shapely.make_valid(g)))
    return [q for q in parts if isinstance(q, shapely.Polygon) and q.area > 0], True


def simplify_outwards(g: shapely.Polygon, tolerance: float) -> shapely.Polygon:
    """``g`` with fewer vertices and never smaller: grown by ``tolerance`` (mitred corners),
    simplified within it (Douglas-Peucker moves the boundary at most that far, so the result
    still contains ``g``), and joined with ``g`` to make containment exact in floating point.
    The result lies within about ``tolerance`` of ``g``; holes narrower than it close."""
    if tolerance <= 0:
        return g
    grown = g.buffer(tolerance, join_style="mitre", mitre_limit=2.0)
    simple = shapely.simplify(grown, tolerance, preserve_topology=True)
    out = shapely.union(simple, g)
    parts = [p for p in shapely.get_parts(out) if isinstance(p, shapely.Polygon)]
    return max(parts, key=lambda p: p.area) if len(parts) != 1 else parts[0]


def import_geojson(path: str | os.PathLike[str], *, origin: tuple[float, float],
                   start: Any, goal: Any, name: str | None = None, pad: float = 10.0,
                   zones: str | os.PathLike[str] | None = None, simplify: float = 0.0,
                   safety_margin: float | None = None) -> dict[str, Any]:
    """Building footprints (lon/lat) -> scenario data in metres about ``origin`` (lat, lon);
    see the module docstring. ``pad`` (m): room left around everything in the bounds;
    ``zones``: a second GeoJSON file whose features are all no-fly zones; ``simplify`` (m):
    outward simplification tolerance (0: footprints as they are); ``safety_margin`` (m, default
    :data:`DEFAULT_MARGIN_M`)."""
    if not (math.isfinite(simplify) and simplify >= 0):
        raise ScenarioError("simplify", simplify, "must be a number >= 0 (m)")
    frame = LocalFrame(*origin)
    tagged = [(f"features[{i}]", f) for i, f in enumerate(_read_geojson(path))]
    if zones is not None:
        tagged += [(f"{Path(zones).name}: features[{i}]", {**f, "properties": {
            **(f.get("properties") or {} if isinstance(f, dict) else {}), "flypath": "zone"}})
            for i, f in enumerate(_read_geojson(zones))]
    obstacles: list[dict[str, Any]] = []
    zone_list: list[dict[str, Any]] = []
    boundary: list[shapely.Polygon] = []
    repaired = unreadable = 0
    tall = _heights_and_limits([f for _, f in tagged])
    for (role, zname, shapes), (height, bad, lim, base) in zip(
            _projected([_feature_shapes(f, w, frame) for w, f in tagged], frame), tall,
            strict=True):
        if role == "obstacle":
            unreadable += bad
        for shape in shapes:
            if isinstance(shape, dict):  # a circular zone
                zone_list.append({**shape, **({"name": zname} if zname else {}), **lim})
                continue
            parts, fixed = _repaired(shape)
            repaired += fixed
            for g in parts:
                if role == "boundary":
                    boundary.append(g)
                    continue
                entry = _polygon_entry(simplify_outwards(g, simplify) if role == "obstacle"
                                       else g, digits=4)
                if role == "zone":
                    zone_list.append({**entry, **({"name": zname} if zname else {}), **lim})
                else:
                    obstacles.append({**entry, **_tops(height, base)})
    if not obstacles and not zone_list:
        raise ScenarioError("features", len(tagged), "no Polygon or MultiPolygon footprints")
    if len(boundary) > 1:
        raise ScenarioError("boundary", len(boundary), "expected one keep-in boundary polygon")
    s = _pt(start, "start")
    g = _pt(goal, "goal")
    pts = [s, g]
    for e in obstacles + zone_list:
        if e["type"] == "circle":
            c, r = e["center"], e["radius"]
            pts += [[c[0] - r, c[1] - r], [c[0] + r, c[1] + r]]
        else:
            pts += e.get("points", [e.get("min"), e.get("max")]) if e["type"] == "polygon" \
                else [e["min"], e["max"]]
    if boundary:
        pts += np.asarray(boundary[0].exterior.coords).tolist()
    allpts = np.array(pts, dtype=float)
    lo = np.floor(allpts.min(axis=0) - pad)
    hi = np.ceil(allpts.max(axis=0) + pad)
    note = (f", {repaired} self-intersecting repaired" if repaired else "") \
        + _heights_note(obstacles, unreadable)
    out: dict[str, Any] = {
        "name": name or Path(path).stem, "units": "m",
        "description": f"{len(obstacles)} building footprints from {Path(path).name} about "
                       f"({origin[0]}, {origin[1]}){note}"
                       + (f", simplified outwards within {simplify:g} m" if simplify else ""),
        "bounds": {"min": lo.tolist(), "max": hi.tolist()}, "start": s, "goal": g,
        "obstacles": obstacles,
        "safety_margin": DEFAULT_MARGIN_M if safety_margin is None else _margin(safety_margin),
        "geo": {"origin": [float(origin[0]), float(origin[1])]},
    }
    if zone_list:
        out["zones"] = zone_list
    if boundary:
        out["boundary"] = {"points": np.round(np.asarray(boundary[0].exterior.coords)[:-1], 4)
                           .tolist()}
    return out


def _read_image(path: Path) -> NDArray[np.uint8]:
    """The image as grey levels: a regular file (:func:`flypath._files.read_regular`) whose
    header's width x height is within the ``grid_pixels`` limit, checked before decoding (a
    small PNG can decompress to gigabytes)."""
    from PIL import Image, UnidentifiedImageError

    data = read_regular(path, field="image")
    try:
        with Image.open(io.BytesIO(data)) as im:
            check_limit("grid_pixels", im.width * im.height, field="image", error=ScenarioError,
                        shown=f"{path.name}: {im.width} x {im.height} pixels")
            im.load()
            return np.asarray(im.convert("L"))
    except Image.DecompressionBombError as exc:  # Pillow's own cap, checked at its header
        most = 2 * int(Image.MAX_IMAGE_PIXELS or 0)
        check_limit("grid_pixels", most + 1, field="image", error=ScenarioError,
                    shown=f"{path.name}: over {most} pixels")
        raise ScenarioError("image", str(path), f"cannot read the image ({exc})") from None
    except (UnidentifiedImageError, OSError, SyntaxError) as exc:
        raise ScenarioError("image", str(path), f"cannot read the image ({exc})") from None


def _image_path(p: Path, image: str, allow_outside: bool) -> Path:
    """The map's ``image:`` taken relative to the YAML's folder, and kept inside it (after
    resolving ``..`` and links) unless ``allow_outside``: a map file cannot make flypath read,
    or say whether there is, a file elsewhere (the refusal is the same either way)."""
    path = p.parent / image
    if allow_outside:
        return path
    folder = p.parent.resolve()
    if not path.resolve().is_relative_to(folder):
        raise ScenarioError("image", image, f"lies outside the folder of {p.name} (pass "
                                            "--allow-outside-image to read it anyway)")
    return path


def _simple_yaml(text: str, path: Path) -> dict[str, Any]:
    """The flat ``key: value`` YAML of map_server (no nesting beyond one inline list)."""
    out: dict[str, Any] = {}
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if ":" not in line:
            raise ScenarioError(f"{path.name}:{n}", raw, "expected 'key: value'")
        key, value = (v.strip() for v in line.split(":", 1))
        if value.startswith("["):
            try:
                out[key] = [float(v) for v in value.strip("[]").split(",")]
            except ValueError:
                raise ScenarioError(key, value, "expected a list of numbers") from None
        else:
            try:
                out[key] = float(value)
            except ValueError:
                out[key] = value.strip("'\"")
    return out


def import_ros_map(path: str | os.PathLike[str], *, start: Any, goal: Any,
                   name: str | None = None, safety_margin: float | None = None,
                   allow_outside_image: bool = False) -> dict[str, Any]:
    """A ROS map_server map (YAML + PGM/PNG) -> scenario data (metres of the map frame). The
    ``image:`` must lie in the YAML's folder unless ``allow_outside_image``."""
    p = Path(path)
    try:
        meta = _simple_yaml(read_regular(p).decode("utf-8"), p)
    except UnicodeDecodeError:
        raise ScenarioError("<file>", str(p), "not a text file (UTF-8)") from None
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise ScenarioError(key, None, f"missing in {p.name}")
    res = meta["resolution"]
    if not isinstance(res, float) or not (math.isfinite(res) and res > 0):
        raise ScenarioError("resolution", meta["resolution"], "must be a number > 0 (m/cell)")
    origin = meta["origin"]
    if not (isinstance(origin, list) and len(origin) >= 2):
        raise ScenarioError("origin", origin, "expected [x, y, yaw]")
    if len(origin) > 2 and origin[2] != 0:
        raise ScenarioError("origin", origin, "a rotated map (yaw != 0) is not supported")
    img = _read_image(_image_path(p, str(meta["image"]), allow_outside_image))
    for key, axis in (("height", 0), ("width", 1)):
        if key in meta and _meta_number(meta, key, 0) != img.shape[axis]:
            raise ScenarioError(key, meta[key],
                                f"the image is {img.shape[1]} x {img.shape[0]} cells")
    negate = _meta_number(meta, "negate", 0)
    if negate not in (0, 1):
        raise ScenarioError("negate", meta["negate"], "expected 0 or 1")
    free_t = _meta_number(meta, "free_thresh", 0.196)
    if not 0.0 <= free_t <= 1.0:
        raise ScenarioError("free_thresh", meta["free_thresh"], "must lie in [0, 1]")
    value = img.astype(float) / 255.0
    occupancy = value if negate else 1.0 - value
    # map_server: above occupied_thresh occupied, below free_thresh free, between unknown;
    # occupied and unknown cells are both blocked
    occupied = occupancy >= free_t
    return _grid_scene(occupied, res, (float(origin[0]), float(origin[1])),
                       name or p.stem, start, goal, p.name, safety_margin)


def _meta_number(meta: dict[str, Any], key: str, default: float) -> float:
    """A number of a ROS map's YAML (``default`` where it is missing), or a one-line error."""
    value = meta.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(key, value, "expected a number")
    return float(value)


MOVINGAI_LETTERS = set(".GS") | MOVINGAI_BLOCKED
"""Every terrain letter of the Moving AI format; another one is an error, not free space."""


def import_movingai(path: str | os.PathLike[str], *, start: Any, goal: Any, cell: float = 1.0,
                    name: str | None = None, safety_margin: float | None = None
                    ) -> dict[str, Any]:
    """A Moving AI ``type octile`` map -> scenario data (cells of ``cell`` metres)."""
    p = Path(path)
    try:
        lines = read_regular(p).decode("utf-8").splitlines()
    except UnicodeDecodeError:
        raise ScenarioError("<file>", str(p), "not a text file (UTF-8)") from None
    if not (math.isfinite(cell) and cell > 0):
        raise ScenarioError("cell", cell, "must be a number > 0 (m)")
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip() != "map":
        parts = lines[i].split()
        if len(parts) == 2:
            header[parts[0]] = parts[1]
        i += 1
    if header.get("type") != "octile":
        raise ScenarioError("type", header.get("type"), "expected a Moving AI 'type octile' map")
    try:
        h, w = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise ScenarioError("height/width", header, "missing or not integers") from None
    if h < 1 or w < 1:
        raise ScenarioError("height/width", f"{w} x {h}", "a map needs at least one cell")
    check_limit("grid_pixels", h * w, field="height/width", error=ScenarioError,
                shown=f"{w} x {h} cells")
    rows = lines[i + 1 : i + 1 + h]
    if len(rows) != h or any(len(r) < w for r in rows):
        raise ScenarioError("map", f"{len(rows)} rows", f"expected {h} rows of {w} cells")
    for y, r in enumerate(rows):
        bad = [x for x, c in enumerate(r[:w]) if c not in MOVINGAI_LETTERS]
        if bad:
            letters = " ".join(sorted(MOVINGAI_LETTERS))
            raise ScenarioError(f"map row {y}, column {bad[0]}", r[bad[0]],
                                f"not a Moving AI terrain letter ({letters})")
    occupied = np.array([[c in MOVINGAI_BLOCKED for c in r[:w]] for r in rows], dtype=bool)
    return _grid_scene(occupied, cell, (0.0, 0.0), name or p.stem, start, goal, p.name,
                       safety_margin)


def import_map(path: str | os.PathLike[str], **kw: Any) -> dict[str, Any]:
    """Dispatch on the file: ``.geojson``/``.json`` (needs ``origin``), ``.yaml``/``.yml``
    (ROS), ``.map`` (Moving AI)."""
    suffix = Path(path).suffix.lower()
    allow = kw.pop("allow_outside_image", False)
    if allow and suffix not in (".yaml", ".yml"):
        raise ScenarioError("allow_outside_image", allow, "only for ROS maps (.yaml)")
    if suffix in (".geojson", ".json"):
        if kw.get("origin") is None:
            raise ScenarioError("origin", None, "GeoJSON import needs --origin LAT,LON")
        kw.pop("cell", None)
        return import_geojson(path, **kw)
    for key in ("origin", "zones", "simplify"):
        value = kw.pop(key, None)
        if value not in (None, 0, 0.0):
            raise ScenarioError(key, value, "only for GeoJSON footprints")
    if suffix in (".yaml", ".yml"):
        kw.pop("cell", None)
        return import_ros_map(path, allow_outside_image=bool(allow), **kw)
    if suffix == ".map":
        return import_movingai(path, **kw)
    raise ScenarioError("<file>", str(path), "expected .geojson, .yaml (ROS map) or .map "
                                             "(Moving AI)")
