r"""The safe manoeuvre of an aircraft that cannot hover: a loiter loop clear of every obstacle.

A fixed-wing cannot stop short of an obstacle while it waits for a route. It leaves its route at
a point of zero curvature ahead and flies a closed loop that starts and ends there with the
route's heading, around and around, re-planning from the loop as a multirotor re-plans while it
hovers.

The loop
    A regular polygon of ``n`` sides whose first side runs along the aircraft's heading from the
    entry point (the entry point is the middle of that side), each corner a Yang–Sukkarieh
    spiral pair (:func:`~flypath.geometry.corners.spiral_corner`) with the legs that keep
    ``kappa <= kappa_max`` and ``|dkappa/ds|`` within the vehicle's curvature rate at the speed
    it flies the corner and never below its minimum airspeed
    (:func:`~flypath.geometry.corners.spiral_min_leg`). The sides are exactly two legs long, so
    the spirals meet end to end at zero curvature: the loop is G2 (position, heading and
    curvature continuous), at its entry too, where the route's curvature is zero. Of
    :data:`LOOP_SIDES` the polygon with the shortest loop is used
    (:func:`shortest_loop_sides`): with a curvature limit alone that is the one with the most
    sides, 15 % longer than the circle of radius ``1 / kappa_max`` (the spirals need room to
    build the curvature up: no G2 loop entered from a straight line can be that circle
    itself); with a jerk limit, few long corners (the fixed-wing preset: a square, 1.7 times
    the circle's length).

Where
    :func:`find_loiter` tries the zero-curvature points of the route ahead (every
    :data:`ENTRY_STEP_M` along its straight pieces, and its zero-curvature segment ends) up to
    where the route is blocked, turning left and right, and takes the first loop that the
    certified check finds clear of every known obstacle (offset by the safety margin) and inside
    the map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flypath.checking import OK, SegmentChecker
from flypath.geometry import bezier
from flypath.geometry.corners import (
    LEG_FLOOR_M,
    LEG_MARGIN,
    TurnJerk,
    spiral_corner,
    spiral_min_leg,
)
from flypath.replanning.chain import RouteChain

__all__ = ["LOOP_SIDES", "ENTRY_STEP_M", "Loiter", "loiter_loop", "loop_legs",
           "shortest_loop_sides", "find_loiter"]

Float = NDArray[np.float64]
LOOP_SIDES = (3, 4, 5, 6, 8, 10, 12, 16)
"""The polygons a loiter loop may be made of."""
ENTRY_STEP_M = 2.0
"""Spacing (m) of the entry points tried along a straight piece of the route."""


@dataclass(frozen=True)
class Loiter:
    """A loiter loop found ahead: it leaves the route at ``(k, t)``, arc length ``s``."""

    k: int
    t: float
    s: float
    segments: Float
    """The closed loop ``(2 n, 4, 2)``, from the entry point back to it."""
    sides: int
    turn: str
    """``"left"`` or ``"right"``."""

    @property
    def length_m(self) -> float:
        return float(bezier.arc_length(self.segments).sum())

    @property
    def radius_m(self) -> float:
        """The largest distance of the loop from its centre (m)."""
        pts = bezier.evaluate(self.segments, np.linspace(0.0, 1.0, 9)).reshape(-1, 2)
        return float(np.hypot(*(pts - pts.mean(axis=0)).T).max())


def loop_legs(sides: int, kappa_max: float, turn: TurnJerk | None = None) -> float:
    """The spiral legs (m) of a loop of ``sides`` corners (each turning ``2 pi / sides``)."""
    if sides < 3:
        raise ValueError(f"a loop needs at least 3 sides, got {sides}")
    gamma = 2.0 * math.pi / sides
    return max(spiral_min_leg(gamma, kappa_max, turn) * LEG_MARGIN, LEG_FLOOR_M)


def shortest_loop_sides(kappa_max: float, turn: TurnJerk | None = None) -> int:
    """The number of sides in :data:`LOOP_SIDES` whose loop is the shortest."""
    lengths = {n: float(bezier.arc_length(loiter_loop(np.zeros(2), np.array([1.0, 0.0]),
                                                      kappa_max, turn, sides=n)[0]).sum())
               for n in LOOP_SIDES}
    return min(lengths, key=lengths.__getitem__)


def loiter_loop(entry: Float, heading: Float, kappa_max: float, turn: TurnJerk | None = None,
                *, sides: int | None = None, left: bool = True) -> tuple[Float, int]:
    """The closed G2 loop from ``entry`` along the unit vector ``heading`` and back (see the
    module docstring), turning left or right: its segments ``(2 n, 4, 2)`` and ``n`` (given, or
    the one of :data:`LOOP_SIDES` with the shortest loop)."""
    if sides is None:
        sides = shortest_loop_sides(kappa_max, turn)
    d = loop_legs(sides, kappa_max, turn)
    gamma = (1.0 if left else -1.0) * 2.0 * math.pi / sides
    p = np.asarray(entry, dtype=float)
    u = np.asarray(heading, dtype=float) / math.hypot(*heading)
    angles = math.atan2(u[1], u[0]) + gamma * np.arange(sides + 1)
    dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    # corner j at p + d u + 2 d (dir_1 + ... + dir_(j-1)): sides 2 d long, entry mid-side
    corners = p + d * dirs[0] + 2.0 * d * np.concatenate([np.zeros((1, 2)),
                                                           np.cumsum(dirs[1:sides], axis=0)])
    segs = np.concatenate([spiral_corner(w - dirs[j], w, w + dirs[j + 1], d)
                           for j, w in enumerate(corners)])
    segs[0, 0] = p  # exactly closed: it starts and ends at the entry point (rounding: 1e-13)
    segs[-1, 3] = p
    return segs, sides


def _straight(seg: Float) -> bool:
    chord = seg[3] - seg[0]
    scale = float(chord @ chord)
    if scale <= 0.0:
        return False
    cross = [abs(float(c[0] * chord[1] - c[1] * chord[0])) for c in (seg[1] - seg[0],
                                                                       seg[2] - seg[0])]
    return max(cross) <= 1e-12 * scale


def _entries(chain: RouteChain, s_from: float, s_to: float) -> list[tuple[int, float, float]]:
    """Zero-curvature points ``(k, t, s)`` of ``chain`` with ``s_from <= s <= s_to``."""
    out: list[tuple[int, float, float]] = []
    k0, _ = chain.locate(s_from)
    for k in range(k0, chain.segments.shape[0]):
        a, b = float(chain.offsets[k]), float(chain.offsets[k + 1])
        if a > s_to:
            break
        seg = chain.segments[k]
        if _straight(seg):
            lo, hi = max(a, s_from), min(b, s_to)
            for s in np.arange(lo, hi + 1e-9, ENTRY_STEP_M) if hi >= lo else ():
                kk, t = chain.locate(float(s))
                out.append((kk, t, float(s)))
        elif s_from <= b <= s_to and float(bezier.curvature(seg, [1.0])[0]) <= 1e-9:
            out.append((k, 1.0, b))
    return out


def find_loiter(chain: RouteChain, s_from: float, s_to: float, checker: SegmentChecker,
                kappa_max: float, turn: TurnJerk | None = None) -> Loiter | None:
    """The first loiter loop leaving ``chain`` between arc lengths ``s_from`` and ``s_to``
    that ``checker`` (certified, the known map) finds clear; None if there is none."""
    lo, hi = checker.world.lo, checker.world.hi
    n = shortest_loop_sides(kappa_max, turn)
    for k, t, s in _entries(chain, s_from, s_to):
        point = bezier.evaluate(chain.segments[k], [t])[0]
        heading = chain.tangent(k, t)
        for left in (True, False):
            segs, _ = loiter_loop(point, heading, kappa_max, turn, sides=n, left=left)
            box = segs.reshape(-1, 2)  # a quick first test: the control points in the map
            if np.any(box < lo) or np.any(box > hi):
                continue
            if all(checker.check(seg) == OK for seg in segs):
                return Loiter(k, t, s, segs, n, "left" if left else "right")
    return None
