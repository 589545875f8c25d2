"""Mission items: one autopilot mission item, as the MAVLink mission protocol carries it.

A mission is a list of :class:`MissionItem`; its sequence number is its index in the list. The
mission files (QGroundControl ``.plan``, ``QGC WPL 110``) and the MAVLink upload and download
are written from, and read back into, this one form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from flypath._files import parse_json, read_regular
from flypath.errors import FlypathError, ScenarioError
from flypath.world import Scenario, bundled_scenario, bundled_scenario_names, scenario_from_dict

if TYPE_CHECKING:
    from flypath.path import PathFile

__all__ = ["MissionItem", "UnsafeRouteError", "require_safe_route", "route_scenario"]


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


OVERRIDE = "--allow-unverified"
"""The flag that writes or sends an unsafe route anyway (``flypath export``, ``upload``)."""


def _verdict(pf: PathFile, route_path: str) -> tuple[bool | None, str]:
    """(collides, how it is known): re-verified on the route's scenario where it loads, else
    the file's recorded verification; ``None`` when neither can tell."""
    from flypath.checking import verify_path

    rec: Any = pf.record
    params = rec.get("params") if isinstance(rec.get("params"), dict) else {}
    margin = params.get("safety_margin")
    scene, why = None, "it names no scenario"
    if isinstance(rec.get("scenario"), str) and rec["scenario"]:
        try:
            scene = route_scenario(rec["scenario"], route_path)
        except (FlypathError, OSError) as exc:
            why = f"its scenario does not load ({exc})"
    if scene is not None:
        ok_margin = isinstance(margin, int | float) and not isinstance(margin, bool) \
            and math.isfinite(margin) and margin >= 0
        v = verify_path(scene.world(float(margin) if ok_margin else None),  # type: ignore[arg-type]
                        pf.segments)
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
