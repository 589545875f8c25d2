"""Mission items: one autopilot mission item, as the MAVLink mission protocol carries it.

A mission is a list of :class:`MissionItem`; its sequence number is its index in the list. The
mission files (QGroundControl ``.plan``, ``QGC WPL 110``) and the MAVLink upload and download
are written from, and read back into, this one form.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["MissionItem"]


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
