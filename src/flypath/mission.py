"""Mission items: one autopilot mission item, as the MAVLink mission protocol carries it.

A mission is a list of :class:`MissionItem`; its sequence number is its index in the list. The
mission files (QGroundControl ``.plan``, ``QGC WPL 110``) and the MAVLink upload and download
are written from, and read back into, this one form.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from flypath._files import atomic_open, parse_json, read_regular
from flypath.errors import FlypathError, ScenarioError
from flypath.world import Scenario, bundled_scenario, bundled_scenario_names, scenario_from_dict

if TYPE_CHECKING:
    from flypath.path import PathFile

__all__ = ["MissionItem", "UnsafeRouteError", "MissionFileError", "require_safe_route",
           "route_scenario", "write_plan", "read_plan", "write_wpl", "read_wpl",
           "mission_difference", "MAV_CMD", "MAV_FRAME", "FIRMWARE_TYPE"]

MAV_CMD = {"waypoint": 16, "loiter_unlim": 17, "rtl": 20, "land": 21, "takeoff": 22,
           "spline_waypoint": 82, "change_speed": 178}
"""The ``MAV_CMD`` values flypath writes (MAVLink common.xml)."""
MAV_FRAME = {"global": 0, "mission": 2, "global_relative_alt": 3}
"""``MAV_FRAME``: ``global`` (altitude above mean sea level: the home item), ``mission`` (a
command without a position), ``global_relative_alt`` (altitude above home)."""
FIRMWARE_TYPE = {"px4": 12, "ardupilot": 3}
"""QGroundControl's ``firmwareType`` (``MAV_AUTOPILOT``: 12 PX4, 3 ArduPilot)."""
_NO_POSITION = (MAV_FRAME["mission"],)


@dataclass(frozen=True)
class MissionItem:
    """One ``MISSION_ITEM_INT``, its sequence number aside.

    Attributes
    ----------
    command : int
        ``MAV_CMD`` (16 = ``NAV_WAYPOINT``, 22 = ``NAV_TAKEOFF``, 21 = ``NAV_LAND``, ...).
    frame : int
        ``MAV_FRAME`` (3 = ``GLOBAL_RELATIVE_ALT``, 2 = ``MISSION`` for commands without a
        position, ...).
    params : tuple of 4 float
        ``param1`` to ``param4``, as the command defines them.
    lat, lon : float
        WGS84 degrees (on the wire ``x = round(lat * 1e7)``, ``y = round(lon * 1e7)``); 0 for a
        command without a position.
    alt : float
        Metres, in the frame's altitude reference.
    autocontinue : bool
        Go on to the next item when this one completes.
    """

    command: int
    frame: int
    params: tuple[float, float, float, float]
    lat: float
    lon: float
    alt: float
    autocontinue: bool = True


class MissionFileError(FlypathError, ValueError):
    """A mission file cannot be read back as a mission."""


class UnsafeRouteError(FlypathError, ValueError):
    """A route whose exact verification failed (or cannot be told) is not made a mission."""


def route_scenario(ref: str, route: str) -> Scenario:
    """The scenario a route file's ``scenario`` field names: a bundled scene's name is that
    scene; anything else is a file path taken relative to the route file's folder (not the
    working directory), read only if it is a regular file within the ``file_bytes`` limit (a
    FIFO, a device, a directory: one-line errors)."""
    if ref in bundled_scenario_names():
        return bundled_scenario(ref)
    path = Path(route).parent / ref
    try:
        data = parse_json(read_regular(path, field="scenario").decode("utf-8"))
    except ScenarioError as exc:
        raise ScenarioError("scenario", ref, f"the route's scenario, taken beside the route "
                                             f"as {str(path)!r}: {exc.message}") from None
    except ValueError as exc:  # not UTF-8, not JSON
        raise ScenarioError("scenario", ref, f"{str(path)!r} is not a scenario file: "
                                             f"{exc}") from None
    return scenario_from_dict(data, source=str(path))


def planned_scene(scene: Scenario, record: Any, layer: bool = True) -> Scenario:
    """``scene`` as a route or flight file was planned on: with the margin it kept (a route's
    ``params.safety_margin``, a flight's ``verification.safety_margin_m``; else the scene's)
    and, planned at a cruise altitude (``plan --altitude``) and ``layer``, its layer there."""
    from flypath.path import planned_altitude

    for outer, key in (("params", "safety_margin"), ("verification", "safety_margin_m")):
        part = record.get(outer) if isinstance(record, dict) else None
        margin = part.get(key) if isinstance(part, dict) else None
        if isinstance(margin, int | float) and not isinstance(margin, bool) \
                and math.isfinite(margin) and margin >= 0:
            scene = scene.with_safety_margin(float(margin))
            break
    alt = planned_altitude(record)
    return scene if alt is None or not layer else scene.at_altitude(alt)


OVERRIDE = "--allow-unverified"
"""The flag that writes or sends an unsafe route anyway (``flypath export``, ``upload``)."""


def _verdict_3d(scene: Scenario, route3d: Any, rec: Any) -> tuple[bool, str]:
    """A 3-D route re-verified in 3-D (:func:`flypath.route3d.verify_route3d`) on ``scene``:
    walls and roofs, at its own altitudes."""
    from flypath.route3d import verify_route3d

    limits = {"kappa_max": math.inf, "kappa_tau_max": math.inf, "climb_slope": math.inf,
              "descent_slope": math.inf}  # the verdict is on collisions alone
    v = verify_route3d(scene, route3d, limits)
    if not v.collides:
        return False, "re-verified in 3-D"
    pt = v.first_hit_point
    where = f" at ({pt[0]:.2f}, {pt[1]:.2f}, {pt[2]:.2f}) m" if pt else " in its layer"
    return True, f"3-D verification on {rec['scenario']!r} fails{where}"


def _verdict(pf: PathFile, route_path: str) -> tuple[bool | None, str]:
    """(collides, how it is known): re-verified on the route's scenario where it loads, else
    the file's recorded verification; ``None`` when neither can tell."""
    from flypath.checking import verify_path

    rec: Any = pf.record
    scene, why = None, "it names no scenario"
    if isinstance(rec.get("scenario"), str) and rec["scenario"]:
        try:
            scene = route_scenario(rec["scenario"], route_path)
        except (FlypathError, OSError) as exc:
            why = f"its scenario does not load ({exc})"
    if scene is not None:
        from flypath.plan3d import route_of

        route3d = route_of(rec, pf.segments)
        if route3d is not None:
            return _verdict_3d(planned_scene(scene, rec, layer=False), route3d, rec)
        v = verify_path(planned_scene(scene, rec).world(), pf.segments)
        if not v.collides:
            return False, "re-verified"
        seg, pt = v.first_hit_segment, v.first_hit_point
        where = "" if pt is None else f" at ({pt[0]:.2f}, {pt[1]:.2f}) m"
        return True, (f"exact verification on {rec['scenario']!r} fails: first hit in "
                      f"segment {seg}{where}")
    recorded = rec.get("verification")
    if isinstance(recorded, dict) and isinstance(recorded.get("collides"), bool):
        if not recorded["collides"]:
            return False, "recorded"
        return True, f"its recorded verification says it collides ({why})"
    return None, f"it cannot be verified: {why} and it records no verification"


def require_safe_route(pf: PathFile, *, route_path: str, allow_unverified: bool) -> str | None:
    """Let a route become a mission only when its exact verification passes.

    The route is verified again (:func:`flypath.checking.verify_path`) on the scenario its
    file names, with the safety margin it was planned with, where that scenario loads
    (:func:`route_scenario`); otherwise the file's recorded ``verification.collides`` decides.
    A route that collides, or that neither can vouch for, raises :class:`UnsafeRouteError`
    naming the first hit, unless ``allow_unverified``: then the one-line warning to show is
    returned. ``None``: the route is safe.
    """
    collides, how = _verdict(pf, route_path)
    if collides is False:
        return None
    head = "route collides" if collides else "route unverified"
    if not allow_unverified:
        raise UnsafeRouteError(f"{route_path}: {head}: {how}; not written (give {OVERRIDE} "
                               f"to write it anyway)")
    return f"warning: {route_path}: {head}: {how}; written anyway ({OVERRIDE})"


# -- mission files: a list of MissionItem, item 0 the home position -----------------------------
#
# Both files hold the home position and the mission: item 0 of the list is home (a
# ``NAV_WAYPOINT`` in ``MAV_FRAME_GLOBAL``, as ArduPilot numbers its mission and as WPL writes
# it); a PX4 vehicle keeps its own home, so an upload to it sends ``items[1:]``.


def _param(x: float) -> float | None:
    """A parameter as QGroundControl writes it: ``null`` for NaN (unused / no change)."""
    return None if math.isnan(x) else float(x)


def _plan_item(item: MissionItem, seq: int) -> dict[str, Any]:
    params = [_param(p) for p in item.params]
    row: dict[str, Any] = {"autoContinue": item.autocontinue, "command": item.command,
                           "doJumpId": seq, "frame": item.frame, "type": "SimpleItem"}
    if item.frame in _NO_POSITION:
        row["params"] = [*params, 0, 0, 0]
        return row
    relative = item.frame == MAV_FRAME["global_relative_alt"]
    return {"AMSLAltAboveTerrain": None, "Altitude": item.alt,
            "AltitudeMode": 1 if relative else 2, **row,
            "params": [*params, item.lat, item.lon, item.alt]}


def write_plan(items: list[MissionItem], path: str | os.PathLike[str], *, autopilot: str,
               cruise_speed: float, hover_speed: float) -> None:
    """Write ``items`` (item 0 home) as a QGroundControl ``.plan`` (JSON, mission version 2):
    home as ``plannedHomePosition`` ``[lat, lon, alt AMSL]``, the rest as ``SimpleItem``s with
    ``doJumpId`` 1, 2, ... and, for a position, ``Altitude`` and ``AltitudeMode`` (1: relative
    to home, 2: above mean sea level)."""
    if not items:
        raise MissionFileError("a mission needs a home item")
    home = items[0]
    plan = {
        "fileType": "Plan", "groundStation": "flypath", "version": 1,
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "mission": {"cruiseSpeed": cruise_speed, "firmwareType": FIRMWARE_TYPE[autopilot],
                    "globalPlanAltitudeMode": 1, "hoverSpeed": hover_speed,
                    "items": [_plan_item(it, i) for i, it in enumerate(items[1:], start=1)],
                    "plannedHomePosition": [home.lat, home.lon, home.alt],
                    "vehicleType": 2, "version": 2},
    }
    with atomic_open(path) as fh:
        json.dump(plan, fh, indent=1, allow_nan=False)
        fh.write("\n")


PLAN_KEYS = ("fileType", "groundStation", "version", "mission", "geoFence", "rallyPoints")
PLAN_MISSION_KEYS = ("cruiseSpeed", "firmwareType", "hoverSpeed", "items",
                     "plannedHomePosition", "vehicleType", "version")
PLAN_ITEM_KEYS = ("autoContinue", "command", "doJumpId", "frame", "params", "type")
"""The keys QGroundControl requires of a plan, of its mission and of a ``SimpleItem``."""


def _number(x: Any) -> float:
    return math.nan if x is None else float(x)


def read_plan(path: str | os.PathLike[str]) -> list[MissionItem]:
    """The mission of a QGroundControl ``.plan`` (item 0 its ``plannedHomePosition``); a file
    without the keys QGroundControl requires (:data:`PLAN_KEYS`, ...) is a
    :class:`MissionFileError` naming the first missing one."""
    try:
        plan = parse_json(read_regular(path).decode("utf-8"))
        mission = plan["mission"]
        for keys, obj, where in ((PLAN_KEYS, plan, ""), (PLAN_MISSION_KEYS, mission, "mission.")):
            missing = [k for k in keys if k not in obj]
            if missing:
                raise MissionFileError(f"{path}: not a QGroundControl plan: no {where}"
                                       f"{missing[0]}")
        lat, lon, alt = (float(v) for v in mission["plannedHomePosition"])
        items = [MissionItem(MAV_CMD["waypoint"], MAV_FRAME["global"], (0.0, 0.0, 0.0, 0.0),
                             lat, lon, alt)]
        for i, it in enumerate(mission["items"]):
            missing = [k for k in PLAN_ITEM_KEYS if k not in it]
            if missing or it["type"] != "SimpleItem":
                raise MissionFileError(f"{path}: mission.items[{i}]: not a SimpleItem with "
                                       f"{', '.join(PLAN_ITEM_KEYS)}")
            p = [_number(v) for v in it["params"]]
            items.append(MissionItem(int(it["command"]), int(it["frame"]),
                                     (p[0], p[1], p[2], p[3]), p[4], p[5], p[6],
                                     bool(it["autoContinue"])))
    except (KeyError, TypeError, IndexError, ValueError) as exc:
        if isinstance(exc, MissionFileError):
            raise
        raise MissionFileError(f"{path}: not a QGroundControl plan ({exc})") from None
    return items


def _wpl_number(x: float) -> str:
    """Enough digits for a round trip (``repr``); pymavlink's own ``MAVWPLoader.save`` writes
    ``%f``, six decimals: 1e-6 degrees is up to 11 cm, more than an export tolerance."""
    return "nan" if math.isnan(x) else repr(float(x))


def write_wpl(items: list[MissionItem], path: str | os.PathLike[str]) -> None:
    """Write ``items`` as ``QGC WPL 110`` (tab separated; row 0 is home, ``current`` 1)."""
    lines = ["QGC WPL 110"]
    for seq, it in enumerate(items):
        vals = [str(seq), "1" if seq == 0 else "0", str(it.frame), str(it.command),
                *(_wpl_number(p) for p in it.params), _wpl_number(it.lat),
                _wpl_number(it.lon), _wpl_number(it.alt), "1" if it.autocontinue else "0"]
        lines.append("\t".join(vals))
    with atomic_open(path) as fh:
        fh.write("\n".join(lines) + "\n")


def read_wpl(path: str | os.PathLike[str]) -> list[MissionItem]:
    """The mission of a ``QGC WPL 110`` file, read with pymavlink's ``mavwp.MAVWPLoader``
    (row 0, home, is item 0)."""
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    try:
        loader.load(str(path))
    except Exception as exc:  # pymavlink raises MAVWPError, ValueError, IndexError ...
        raise MissionFileError(f"{path}: not a QGC WPL 110 file ({exc})") from None
    return [MissionItem(int(w.command), int(w.frame),
                        (float(w.param1), float(w.param2), float(w.param3), float(w.param4)),
                        float(w.x), float(w.y), float(w.z), bool(w.autocontinue))
            for w in loader.wpoints]


def mission_difference(a: list[MissionItem], b: list[MissionItem], *, deg: float = 1e-9,
                       metres: float = 1e-6) -> str | None:
    """The first difference between two missions (NaN equal to NaN; positions within ``deg``
    degrees, altitudes and parameters within ``metres``), or ``None`` when they are equal."""
    if len(a) != len(b):
        return f"{len(a)} items against {len(b)}"
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        if (x.command, x.frame, x.autocontinue) != (y.command, y.frame, y.autocontinue):
            return f"item {i}: command/frame/autocontinue {x} against {y}"
        pairs = [(p, q, metres) for p, q in zip(x.params, y.params, strict=True)]
        pairs += [(x.lat, y.lat, deg), (x.lon, y.lon, deg), (x.alt, y.alt, metres)]
        for p, q, tol in pairs:
            if not (math.isnan(p) and math.isnan(q)) and not abs(p - q) <= tol:
                return f"item {i}: {x} against {y}"
    return None
