r"""Certified 3-D checks: a proof over the whole 3-D route, not a test at its samples.

:func:`certify_route3d` proves a :class:`~flypath.route3d.Route3D` free of every obstacle,
roof and zone (with the scene's margin) and within the curvature and slope limits, or says
where the proof fails:

* **What reaches the route's top** (walls, the buildings taller than the cruise altitude,
  no-fly zones, the keep-in boundary): the horizontal segments get the certified 2-D check
  (:mod:`flypath.checking.certified`: the hull of the control points against the true
  footprints, with adaptive subdivision) in the layer at the route's highest altitude.
* **The roofs lower than that.** A piece of a segment lies, horizontally, in the convex hull
  of its control points, and its altitude is no lower than the profile's least altitude over
  the piece's span of horizontal distance: each piece of the profile is monotone, so that
  least altitude is at an end of the span or at a knot inside it. The piece is cleared of a
  roof when its hull keeps the margin from the roof's footprint, or that least altitude is at
  least the roof's top plus the margin (the same rule as the sampled check: a point collides
  when it is within the margin of a footprint, horizontally, and lower than its top plus the
  margin). A piece not cleared is split in two (de Casteljau) and both halves examined,
  level by level, all pieces of a level at once (shapely's vectorised hulls and distances
  over an STRtree of the roofs). The ends of every piece are points of the route: one that
  collides is a real collision. A piece still not cleared when its control polygon is smaller
  than ``tolerance`` is left **undecided**: the route then passes within ``tolerance``
  (horizontally) of a roof's margin and within its altitude. The vertical take-off and landing
  stand at one point each, and are checked exactly.
* **Curvature.** The 3-D curvature is at most :math:`\sqrt{\kappa_h^2 + z''^2}`
  (:mod:`flypath.route3d`). The profile's :math:`|z''|` and slope take their maxima per
  piece at its ends or where the next derivative vanishes (a polynomial's roots:
  :meth:`~flypath.route3d.Profile.piece_curvature`,
  :meth:`~flypath.route3d.Profile.piece_slopes`; a smoothstep's are
  :data:`~flypath.route3d.Q_CURV` and :data:`~flypath.route3d.Q_SLOPE`); the horizontal
  curvature is certified within
  :math:`\sqrt{\kappa_{max}^2 - \max z''^2}` (at least :data:`~flypath.route3d.SPLIT` of
  ``kappa_max``, what the horizontal route was planned with), so the bound is
  ``kappa_max``.

The profile is a function of the horizontal arc length; the arc lengths here are 16-point
Gauss-Legendre quadratures of each piece (relative error below 1e-12 away from cusps), and
each piece's span is widened by :data:`SPAN_PAD_M` on both sides. Torsion (``kappa_tau``) is
not certified here (:func:`~flypath.route3d.verify_route3d` measures it on dense samples):
:func:`flypath.bezier3d.certify_curve3d` bounds it on the route written as 3-D Bézier curves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from flypath.geometry import bezier
from flypath.route3d import SPLIT, Profile, Roofs, Route3D, top_layer

__all__ = ["Certificate3D", "certify_route3d", "profile_bounds", "profile_min", "profile_max",
           "SPAN_PAD_M", "MAX_LEVELS"]

FloatArray = NDArray[np.float64]

SPAN_PAD_M = 1e-6
"""Each piece's span of horizontal distance is widened by this much (m) on both sides, for the
quadrature's rounding."""
MAX_LEVELS = 48
"""Subdivision levels at most (a piece halves each level)."""


@dataclass(frozen=True)
class Certificate3D:
    """:func:`certify_route3d`'s verdict. ``clear``: proven free of everything, with the
    margin. ``collides``: a point of the route found within a lower roof's margin and below
    its top plus the margin (a real collision)."""

    clear: bool
    collides: bool
    layer_failing: int
    """Horizontal segments the certified 2-D check did not accept in the layer at the top (a
    collision there, or a pass within ``tolerance_m`` of what reaches that altitude)."""
    layer_reasons: tuple[str, ...]
    """Their reasons (``collision``, ``out_of_map``, ``curvature``), one per failing segment."""
    roof_undecided: int
    """Pieces left undecided against a roof (closer than ``tolerance_m`` to its margin)."""
    first_hit_point: tuple[float, float, float] | None
    kappa_h_certified: float
    """The horizontal curvature the 2-D check proved (1/m)."""
    kappa_bound: float
    """A bound on the 3-D curvature everywhere (1/m)."""
    climb_slope_bound: float
    descent_slope_bound: float
    limits: dict[str, float]
    tolerance_m: float
    levels: int
    """Subdivision levels the roof proof used."""

    @property
    def within_limits(self) -> bool:
        lim, tol = self.limits, 1.0 + 1e-9
        return (self.kappa_bound <= lim["kappa_max"] * tol
                and self.climb_slope_bound <= lim["climb_slope"] * tol
                and self.descent_slope_bound <= lim["descent_slope"] * tol)

    @property
    def ok(self) -> bool:
        return self.clear and self.within_limits

    def to_dict(self) -> dict[str, Any]:
        return {"ok": self.ok, "clear": self.clear, "collides": self.collides,
                "layer_failing": self.layer_failing, "layer_reasons": list(self.layer_reasons),
                "roof_undecided": self.roof_undecided,
                "first_hit_point": None if self.first_hit_point is None
                else list(self.first_hit_point),
                "kappa_h_certified": self.kappa_h_certified, "kappa_bound": self.kappa_bound,
                "climb_slope_bound": self.climb_slope_bound,
                "descent_slope_bound": self.descent_slope_bound, "limits": dict(self.limits),
                "tolerance_m": self.tolerance_m, "levels": self.levels}


def profile_min(profile: Profile, a: FloatArray, b: FloatArray) -> FloatArray:
    """The least altitude of ``profile`` over each span ``[a, b]`` of horizontal distance
    (exact: each piece is monotone, so it is at an end or at a knot inside)."""
    return profile.span_extreme(a, b, np.minimum)


def profile_max(profile: Profile, a: FloatArray, b: FloatArray) -> FloatArray:
    """The greatest altitude of ``profile`` over each span ``[a, b]`` (as :func:`profile_min`)."""
    return profile.span_extreme(a, b, np.maximum)


def profile_bounds(profile: Profile) -> tuple[float, float, float]:
    """The maxima over the profile, piece by piece at its ends and where the next derivative
    vanishes: ``|z''|``, the climb slope and the descent slope."""
    zpp = float(profile.piece_curvature().max(initial=0.0))
    lo, hi = profile.piece_slopes()
    return zpp, float(max(0.0, hi.max(initial=0.0))), float(max(0.0, -lo.min(initial=0.0)))


def _layer_check(scene: Any, segs: FloatArray, top: float, kappa_h: float, tolerance: float
                 ) -> tuple[str, ...]:
    from flypath.checking import REASONS, SegmentChecker

    checker = SegmentChecker(top_layer(scene, top).world(), kappa_max=kappa_h,
                             mode="certified", tolerance=tolerance)
    codes = checker.check_batch(segs)
    return tuple(REASONS[int(c)] for c in codes if c != 0)


def _hits(roofs: Roofs, hulls: NDArray[Any], zmin: FloatArray, margin: float
          ) -> NDArray[np.bool_]:
    """Per geometry in ``hulls``: some roof within ``margin`` of it whose top plus the
    margin is above ``zmin``."""
    out = np.zeros(len(hulls), dtype=bool)
    if not len(roofs.obstacles) or not len(hulls):
        return out
    reach = margin + float(roofs.radius.max(initial=0.0))
    ih, io = roofs.tree.query(hulls, predicate="dwithin", distance=reach)
    d = shapely.distance(hulls[ih], roofs.geoms[io]) - roofs.radius[io]
    bad = (d < margin) & (roofs.ceilings[io] > zmin[ih])
    out[ih[bad]] = True
    return out


def _roof_proof(route: Route3D, roofs: Roofs, margin: float, tolerance: float
                ) -> tuple[bool, int, tuple[float, float, float] | None, int]:
    """(a collision found, pieces undecided, the first colliding point, levels used)."""
    segs = np.asarray(route.segments, dtype=float)
    prof = route.profile
    lengths = bezier.arc_length(segs)
    q = segs.copy()
    s0 = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    s1 = s0 + lengths
    undecided, level = 0, 0
    while len(q) and level < MAX_LEVELS:
        zmin = profile_min(prof, s0 - SPAN_PAD_M, s1 + SPAN_PAD_M)
        hulls = shapely.convex_hull(shapely.multipoints(q))
        bad = _hits(roofs, hulls, zmin, margin)
        if not bad.any():
            return False, undecided, None, level
        q, s0, s1 = q[bad], s0[bad], s1[bad]
        # the pieces' ends lie on the route: one inside is a real collision
        ends = np.concatenate([q[:, 0], q[:, 3]])
        ends_z = prof.at(np.concatenate([s0, s1]))
        hit = _hits(roofs, shapely.points(ends), ends_z, margin)
        if hit.any():
            (x, y), z = ends[np.argmax(hit)], ends_z[np.argmax(hit)]
            return True, undecided, (float(x), float(y), float(z)), level
        small = np.linalg.norm(q[:, :, None] - q[:, None, :], axis=-1).max(axis=(1, 2)) \
            < tolerance
        undecided += int(small.sum())
        q, s0, s1 = q[~small], s0[~small], s1[~small]
        left, right = bezier.split(q, 0.5)
        mid = s0 + bezier.arc_length(left)
        q = np.concatenate([left, right])
        s0, s1 = np.concatenate([s0, mid]), np.concatenate([mid, s1])
        level += 1
    return False, undecided + len(q), None, level


def _legs_hit(route: Route3D, roofs: Roofs, margin: float
              ) -> tuple[float, float, float] | None:
    """The vertical take-off and landing, exactly: a roof within the margin of the point
    they stand at, above their lower end."""
    segs = np.asarray(route.segments, dtype=float)
    xy = np.array([segs[0, 0], segs[-1, 3]])
    low = np.array([min(route.start_z, route.profile.z[0]),
                    min(route.goal_z, route.profile.z[-1])])
    hit = _hits(roofs, shapely.points(xy), low, margin)
    if not hit.any():
        return None
    i = int(np.argmax(hit))
    return float(xy[i, 0]), float(xy[i, 1]), float(low[i])


def certify_route3d(scene: Any, route: Route3D, limits: dict[str, float],
                    tolerance: float = 1e-3) -> Certificate3D:
    """Prove ``route`` on ``scene`` (its margin settled: the one the route was planned with)
    free of every obstacle, roof and zone, and within ``limits``
    (:func:`~flypath.route3d.route_limits`; the curvature and slopes, not ``kappa_tau``), or
    say where the proof fails (module docstring). ``tolerance`` (m): pieces smaller than that
    are not split further."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be a finite number > 0 (m), got {tolerance!r}")
    segs = np.asarray(route.segments, dtype=float)
    margin = float(scene.safety_margin)
    top = route.top_m
    zpp, up, down = profile_bounds(route.profile)
    kmax = float(limits["kappa_max"])
    kappa_h = max(SPLIT * kmax, math.sqrt(max(0.0, kmax * kmax - zpp * zpp)))
    reasons = _layer_check(scene, segs, top, kappa_h, tolerance)
    roofs = Roofs.of_scene(scene, margin, below=top)
    first = _legs_hit(route, roofs, margin)
    collides, undecided, levels = first is not None, 0, 0
    if first is None:
        collides, undecided, first, levels = _roof_proof(route, roofs, margin, tolerance)
    return Certificate3D(
        clear=not reasons and not collides and undecided == 0, collides=collides,
        layer_failing=len(reasons), layer_reasons=reasons, roof_undecided=undecided,
        first_hit_point=first, kappa_h_certified=kappa_h,
        kappa_bound=math.hypot(kappa_h, zpp), climb_slope_bound=up,
        descent_slope_bound=down, limits=dict(limits), tolerance_m=tolerance, levels=levels)
