r"""3-D routes: take-off, climb, cruise, descent and landing, over buildings lower than the
cruise altitude and around the others.

A :class:`Route3D` is a horizontal route (cubic segments ``(m, 4, 2)``, planned in the layer
at its cruise altitude, :meth:`flypath.world.Scenario.at_altitude`) lifted by an altitude
:class:`Profile` :math:`z(s)`, a function of the horizontal distance flown :math:`s`:

1. a vertical take-off above the start, from its altitude (the ground at a depot) to
   :math:`z(0)`, at least :data:`VERTICAL_MIN_M` (a vehicle that cannot hover has none: it
   climbs out along the route);
2. a climb along the route, the flight over the lower roofs, a descent (:func:`build_profile`:
   the taut profile, the shortest over the roofs; or the ramps, a climb to the cruise
   altitude, level, a descent);
3. a vertical landing above the goal, from :math:`z(H)` to the goal's altitude (the ground, or
   the altitude a parcel is lowered from).

Between two knots the profile is the quintic with the knots' altitudes and slopes whose second
derivative is 0 at both (with both slopes 0 the smoothstep :math:`z = a + (b - a)\,q(u)`,
:math:`q(u) = 10u^3 - 15u^4 + 6u^5`, :math:`u = (s - s_0)/L`), so the profile is :math:`C^2`
and the 3-D curve is curvature-continuous wherever the horizontal route is. How the limits
hold:

* **Curvature.** With :math:`z` a function of the horizontal distance, the 3-D curvature is
  :math:`K^2 = \kappa_h^2/(1 + z'^2)^2 + z''^2/(1 + z'^2)^3 \le \kappa_h^2 + z''^2`. The
  horizontal route is planned (and its curvature certified) with :data:`SPLIT` of
  ``kappa_max`` and every climb keeps :math:`|z''| \le \sqrt{1 - SPLIT^2}\,\kappa_{max}`, so
  :math:`K \le \kappa_{max}`.
* **Climb and descent.** :math:`|z'|` stays within :meth:`flypath.vehicle.Vehicle.slope_max`:
  along that slope at ``v_max`` the vertical speed is ``climb_mps`` (``descent_mps``), so at
  any speed the 3-D speed allows it is less.
* **The band.** Below its floor only on the climb-out and the approach (:func:`holds_floor`:
  within the run of the steepest climb from the take-off to the route's top, and of the
  steepest descent from there to the landing), never above its ceiling.
* **Obstacles.** The horizontal route keeps the margin from everything that reaches the
  cruise altitude (the layer's exact verification); the climbs and descents keep it above the
  roofs they pass over: the profile clears every roof within the margin (plus the spacing of
  the samples) of the route, at its top plus the margin, and
  :func:`verify_route3d` checks it again, densely, against the true footprints: a point at
  altitude :math:`z` within the margin (horizontally) of a footprint of height :math:`h`
  collides when :math:`z < h + m`.
* **Torsion.** Where the route climbs on a straight, the curve is planar (no torsion); where a
  climb meets a turn, the osculating plane turns. Torsion itself is unbounded where the
  curvature vanishes (the plane is undefined there), so what is bounded is what the vehicle
  feels: :math:`K\tau`, the rate at which the curvature vector leaves its plane (the jerk
  :math:`v^3 K \tau` across it). That jerk is what is held, to the vehicle's ``j_max``, at the
  speed the route is flown with: the speed profile slows where the plane turns fast
  (:func:`flight_ceiling`), as it slows for the horizontal jerk, and :func:`verify_route3d`
  measures :math:`v^3 K \tau` along it (and reports the torsion where the route turns,
  :math:`K \ge` :data:`TURNING` ``kappa_max``). Held as a fixed limit on :math:`K\tau`
  (``sigma_max``, the tightest turn's), it would be loose at cruise speed, where a climb into a
  turn pulls a jerk above ``j_max``, and too tight in the slow corners re-planning fits.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from flypath.errors import FlypathError
from flypath.geometry import bezier
from flypath.world.obstacles import Circle, Obstacle, Polygon, Rect

__all__ = [
    "SPLIT",
    "VERTICAL_SHARE",
    "TURNING",
    "Profile",
    "Route3D",
    "Samples3D",
    "Verification3D",
    "sample_route",
    "curvature_torsion",
    "speed_ceiling",
    "flight_ceiling",
    "flown_profile",
    "speed_limits",
    "jerk_across",
    "ACROSS_SHARE",
    "verify_route3d",
    "roof_floor",
    "route_floor",
    "spaced_points",
    "vertical_leg_m",
    "floor_stretch",
    "holds_floor",
    "build_profile",
    "PROFILE_SHAPES",
    "Route3DError",
    "VERTICAL_MIN_M",
    "footprint_geometry",
    "top_layer",
]

FloatArray = NDArray[np.float64]

SPLIT = 0.98
"""The share of ``kappa_max`` the horizontal route is planned with; the rest,
:data:`VERTICAL_SHARE` of it, is the climbs' vertical curvature."""
VERTICAL_SHARE = math.sqrt(1.0 - SPLIT**2)
"""The share of ``kappa_max`` (and of ``sigma_max``) the climbs' vertical curvature (and its
rate) may use: 0.199."""
TURNING = 0.1
"""Torsion is reported where the curvature is at least this share of ``kappa_max``."""
VERTICAL_MIN_M = 5.0
"""A vehicle that hovers takes off and lands vertically over at least this height (m), so it
leaves and reaches the pad straight up and down, clear of what stands around it (PX4's default
take-off altitude is 2.5 m)."""


def vertical_leg_m(hover: bool) -> float:
    """The least height (m) of the vertical take-off and landing: :data:`VERTICAL_MIN_M` for a
    vehicle that hovers, none for one that cannot."""
    return VERTICAL_MIN_M if hover else 0.0


TAUT_ROUNDS = 16
"""At most this many hulls for the taut profile (each raised where the last one's rounded
corners dipped below a roof), then the ramps."""
PROFILE_SHAPES = ("taut", "ramps")
"""The shapes of :func:`build_profile`'s profiles."""
MIN_RUN_M = 1e-3
"""The shortest piece of a profile (m): a climb over less is a step."""
ROOF_SLACK_M = 0.01
"""A climb or descent keeps at least this (m) above a roof's top plus the margin where it
passes within the margin of its footprint, so that the certified check
(:mod:`flypath.certified3d`) has room to prove it."""
Q_SLOPE = 15.0 / 8.0
"""Largest slope of the smoothstep ``q`` (at u = 1/2): a climb of ``dz`` over ``L`` rises at
most ``Q_SLOPE dz / L``."""
Q_CURV = 10.0 / math.sqrt(3.0)
"""Largest ``|q''|`` (at u = 1/2 -+ sqrt(3)/6)."""
Q_RATE = 60.0
"""Largest ``|q'''|`` (at u = 0 and 1)."""


class Route3DError(FlypathError, ValueError):
    """A 3-D route or profile is malformed."""


_BASIS = np.array([[1.0, 0.0, 0.0, -10.0, 15.0, -6.0],   # the altitude at u = 0
                   [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],    # at u = 1: the smoothstep q(u)
                   [0.0, 1.0, 0.0, -6.0, 8.0, -3.0],     # the slope at u = 0 (times the run)
                   [0.0, 0.0, 0.0, -4.0, 7.0, -3.0],     # at u = 1
                   [0.0, 0.0, 0.5, -1.5, 1.5, -0.5],     # z'' at u = 0 (times the run^2)
                   [0.0, 0.0, 0.0, 0.5, -1.0, 0.5]])     # at u = 1
"""Quintic Hermite basis in ``u`` (coefficients of ``u^0..u^5``): the altitudes, slopes and
second derivatives at both ends. With the second derivatives 0 (every knot but where a
flight re-planned mid-piece) a piece with both slopes 0 is the smoothstep."""


def _extremes(coef: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Per row of polynomial coefficients (``u^0..``), its least and greatest value on
    ``[0, 1]``: at an end or at a real root of its derivative inside (numpy's roots)."""
    poly = np.polynomial.polynomial
    lo, hi = np.empty(len(coef)), np.empty(len(coef))
    for k, c in enumerate(coef):  # one polynomial a piece: a profile has few
        d = np.trim_zeros(poly.polyder(c), "b")
        u = [0.0, 1.0]
        if d.size > 1:
            r = poly.polyroots(d)
            u += [float(x.real) for x in r if abs(x.imag) < 1e-9 and 0.0 < x.real < 1.0]
        v = poly.polyval(np.array(u), c)
        lo[k], hi[k] = v.min(), v.max()
    return lo, hi


@dataclass(frozen=True)
class Profile:
    """Altitude along a route: knots ``s`` (horizontal distance, m, strictly increasing from 0
    to the route's horizontal length), ``z`` (m above the ground) there, the slopes ``dz``
    (``dz/ds``; default 0) and the second derivatives ``ddz`` (1/m; default 0). Between two
    knots the quintic with the knots' altitudes, slopes and second derivatives: with the slopes
    and second derivatives 0 the smoothstep, with both slopes the chord's the straight line.
    The profile is C2 (a knot with ``ddz`` not 0 is where a flight re-planned its descent
    mid-piece: :mod:`flypath.replanning.flight3d`). Each piece is monotone (checked): its least
    and greatest altitudes are at its ends."""

    s: FloatArray
    z: FloatArray
    dz: FloatArray | None = None
    ddz: FloatArray | None = None
    _coef: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        s = np.asarray(self.s, dtype=float).reshape(-1)
        z = np.asarray(self.z, dtype=float).reshape(-1)
        dz, ddz = (np.zeros_like(z) if a is None else np.asarray(a, dtype=float).reshape(-1)
                   for a in (self.dz, self.ddz))
        if s.size < 2 or s.size != z.size or dz.size != z.size or ddz.size != z.size:
            raise Route3DError(f"a profile needs >= 2 knots and one altitude, one slope and "
                               f"one second derivative per knot, got {s.size} knots, "
                               f"{z.size} altitudes, {dz.size} slopes and {ddz.size} second "
                               f"derivatives")
        if not all(np.isfinite(a).all() for a in (s, z, dz, ddz)):
            raise Route3DError("a profile's knots, altitudes, slopes and second derivatives "
                               "must be finite")
        if s[0] != 0.0 or not (np.diff(s) >= MIN_RUN_M).all():
            raise Route3DError(f"a profile's knots must start at 0 and increase by at least "
                               f"{MIN_RUN_M:g} m")
        if (z < 0).any():
            raise Route3DError("a profile's altitudes must be >= 0 (m above the ground)")
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "dz", dz)
        object.__setattr__(self, "ddz", ddz)
        run = np.diff(s)
        coef = np.column_stack([z[:-1], z[1:], dz[:-1] * run, dz[1:] * run,
                                ddz[:-1] * run**2, ddz[1:] * run**2]) @ _BASIS
        object.__setattr__(self, "_coef", coef)
        rise = np.diff(z)
        d_lo, d_hi = _extremes(np.polynomial.polynomial.polyder(coef, axis=1))
        tol = 1e-9 * np.maximum(1.0, np.abs(rise))
        if ((rise >= 0) & (d_lo < -tol)).any() or ((rise <= 0) & (d_hi > tol)).any():
            raise Route3DError("each piece of a profile must be monotone: its slopes at both "
                               "knots of its rise's sign (0 on a level piece), and not so "
                               "steep that it turns back")

    def cut(self, at: float) -> Profile:
        """The profile up to ``at`` (m, inside its span, at least ``MIN_RUN_M`` past a knot),
        with a knot there that carries the altitude, slope and second derivative the profile
        has there: the same curve, since a piece is the quintic its ends' values fix."""
        k = int(np.searchsorted(self.s, at, side="right"))
        if not self.s[0] + MIN_RUN_M <= at <= self.s[-1] or at - self.s[k - 1] < MIN_RUN_M:
            raise Route3DError(f"a profile is cut inside its span, at least {MIN_RUN_M:g} m "
                               f"past a knot, got {at:g} m")
        assert self.dz is not None and self.ddz is not None
        z, dz, ddz = (float(self.at(at, order)) for order in (0, 1, 2))
        return Profile(np.r_[self.s[:k], at], np.r_[self.z[:k], z], np.r_[self.dz[:k], dz],
                       np.r_[self.ddz[:k], ddz])

    @classmethod
    def level(cls, length: float, z: float) -> Profile:
        return cls(np.array([0.0, length]), np.array([z, z]))

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def slopes(self) -> FloatArray:
        """The slopes at the knots (``dz/ds``)."""
        assert self.dz is not None
        return self.dz

    def _piece_poly(self, order: int) -> FloatArray:
        c = self._coef
        return np.asarray(np.polynomial.polynomial.polyder(c, order, axis=1)) if order else c

    def at(self, s: ArrayLike, order: int = 0) -> FloatArray:
        """``z`` (``order`` 0) or its ``order``-th derivative in ``s`` (1-4) at ``s``
        (clamped to the profile's span)."""
        if order not in range(5):
            raise ValueError(f"order must be 0-4, got {order}")
        s = np.asarray(s, dtype=float)
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, self.s.size - 2)
        s0, run = self.s[i], self.s[i + 1] - self.s[i]
        u = np.clip((s - s0) / run, 0.0, 1.0)
        c = self._piece_poly(order)[i]
        out = c[..., -1]
        for k in range(c.shape[-1] - 2, -1, -1):  # Horner
            out = out * u + c[..., k]
        return np.asarray(out / run**order)

    def span_extreme(self, a: ArrayLike, b: ArrayLike, pick: np.ufunc) -> FloatArray:
        """``pick`` (``np.minimum`` or ``np.maximum``) of the profile over each span ``[a, b]``
        of horizontal distance, exactly: each piece is monotone, so it is at an end of the
        span or at a knot inside."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        none = np.inf if pick is np.minimum else -np.inf
        ends = pick(self.at(a), self.at(b))
        inner = (self.s > a[..., None]) & (self.s < b[..., None])
        knots = pick.reduce(np.where(inner, self.z, none), axis=-1, initial=none)
        return np.asarray(pick(ends, knots))

    def piece_curvature(self) -> FloatArray:
        """Per piece, the largest ``|z''|`` (1/m), at an end or where the third derivative
        vanishes: ``Q_CURV |rise| / run^2`` for a smoothstep, 0 on a straight or level
        piece."""
        lo, hi = _extremes(self._piece_poly(2))
        return np.asarray(np.maximum(np.abs(lo), np.abs(hi)) / np.diff(self.s) ** 2)

    def piece_rate(self) -> FloatArray:
        """Per piece, the largest third derivative ``|d3z/ds3|`` (1/m^2), at an end or where
        the fourth vanishes."""
        lo, hi = _extremes(self._piece_poly(3))
        return np.asarray(np.maximum(np.abs(lo), np.abs(hi)) / np.diff(self.s) ** 3)

    def piece_slopes(self) -> tuple[FloatArray, FloatArray]:
        """Per piece, the least and greatest slope ``z'``, at an end or where ``z''``
        vanishes: ``Q_SLOPE rise / run`` for a smoothstep."""
        lo, hi = _extremes(self._piece_poly(1))
        run = np.diff(self.s)
        return np.asarray(lo / run), np.asarray(hi / run)

    def to_dict(self) -> dict[str, Any]:
        """``{"s", "z"}``, ``"dz"`` where a slope is not 0 and ``"ddz"`` where a second
        derivative is not."""
        out: dict[str, Any] = {"s": self.s.tolist(), "z": self.z.tolist()}
        assert self.ddz is not None
        if np.any(self.slopes != 0):
            out["dz"] = self.slopes.tolist()
        if np.any(self.ddz != 0):
            out["ddz"] = self.ddz.tolist()
        return out

    @classmethod
    def from_dict(cls, d: Any) -> Profile:
        if not isinstance(d, dict) or not {"s", "z"} <= set(d) <= {"s", "z", "dz", "ddz"}:
            raise Route3DError('a profile is {"s": [...], "z": [...]}, with an optional '
                               '"dz": [...] and "ddz": [...]')
        try:
            dz, ddz = (None if k not in d else np.asarray(d[k], dtype=float)
                       for k in ("dz", "ddz"))
            return cls(np.asarray(d["s"], dtype=float), np.asarray(d["z"], dtype=float), dz,
                       ddz)
        except (TypeError, ValueError) as exc:
            if isinstance(exc, Route3DError):
                raise
            raise Route3DError(f"a profile's knots, altitudes, slopes and second derivatives "
                               f"must be numbers ({exc})") from None


def ramp_length(rise: float, slope: float, zpp: float, zppp: float) -> float:
    """The shortest smoothstep run (m) for a climb of ``|rise|`` within ``slope``, a vertical
    curvature ``zpp`` (1/m) and its rate ``zppp`` (1/m^2; ``inf``: unbounded)."""
    rise = abs(rise)
    return max(Q_SLOPE * rise / slope, math.sqrt(Q_CURV * rise / zpp),
               (Q_RATE * rise / zppp) ** (1.0 / 3.0))


def ramp_rise(run: float, slope: float, zpp: float, zppp: float) -> float:
    """The largest climb (m) a smoothstep of ``run`` (m) may make (inverse of
    :func:`ramp_length`)."""
    rate = zppp * run**3 / Q_RATE if math.isfinite(zppp) else math.inf
    return min(run * slope / Q_SLOPE, zpp * run * run / Q_CURV, rate)


FLOOR_TOL_M = 1e-6
"""A profile holds the band's floor (:func:`holds_floor`) to within this (m)."""


def floor_stretch(z0: float, z1: float, top: float, length: float, slope_up: float,
                  slope_down: float, zpp: float, zppp: float) -> tuple[float, float]:
    """Where a profile of horizontal ``length`` from ``z0`` to ``z1`` (the tops of the
    take-off and the landing) whose highest altitude is ``top`` must hold the band's floor:
    from the run of the steepest ramp from ``z0`` up to ``top`` (:func:`ramp_length`, the
    climb of the ramps) to that of the steepest ramp down from ``top`` to ``z1`` before the
    end. Below the floor is the climb-out before the first, the approach after the second."""
    up = ramp_length(top - z0, slope_up, zpp, zppp) if top > z0 else 0.0
    down = ramp_length(top - z1, slope_down, zpp, zppp) if top > z1 else 0.0
    return up, length - down


def holds_floor(profile: Profile, floor: float, slope_up: float, slope_down: float,
                zpp: float, zppp: float, approach: float = math.inf) -> bool:
    """Whether ``profile`` keeps to the band's ``floor`` (m) but on its climb-out and its
    approach (:func:`floor_stretch`; the approach from ``approach`` m on where that is sooner:
    where a flight's descent began, :func:`flypath.replanning.fly_3d`): it reaches the floor,
    and over the stretch between (if the two do not overlap) its least altitude is the
    floor's (exact: each piece is monotone, so the least altitude is at an end of the
    stretch or at a knot inside)."""
    if floor <= 0.0:
        return True
    z = profile.z
    top = float(z.max())  # at a knot: each piece is monotone
    if top < floor - FLOOR_TOL_M:
        return False
    lo, hi = floor_stretch(float(z[0]), float(z[-1]), top, profile.length, slope_up,
                           slope_down, zpp, zppp)
    hi = min(hi, approach)
    return bool(lo >= hi or profile.span_extreme(lo, hi, np.minimum) >= floor - FLOOR_TOL_M)


@dataclass(frozen=True, eq=False)
class Route3D:
    """A 3-D route (module docstring): the horizontal ``segments`` ``(m, 4, 2)``, the altitude
    ``profile`` over them, the altitudes of the start and goal (the vertical legs run between
    them and the profile's ends) and the cruise altitude whose layer the horizontal route was
    planned in."""

    segments: FloatArray
    profile: Profile
    start_z: float
    goal_z: float
    cruise_m: float

    @property
    def takeoff_m(self) -> float:
        """Height of the vertical take-off (m)."""
        return float(self.profile.z[0] - self.start_z)

    @property
    def landing_m(self) -> float:
        """Height of the vertical landing (m; negative: a climb to the goal's altitude)."""
        return float(self.profile.z[-1] - self.goal_z)

    @property
    def top_m(self) -> float:
        return float(self.profile.z.max())

    def to_dict(self) -> dict[str, Any]:
        """The ``route3d`` entry of a route file."""
        return {"profile": self.profile.to_dict(), "start_z": self.start_z,
                "goal_z": self.goal_z, "cruise_m": self.cruise_m}


@dataclass(frozen=True, eq=False)
class Samples3D:
    """A 3-D route sampled densely (:func:`sample_route`); per sample: ``points`` ``(n, 3)``,
    the horizontal distance ``s``, the distance flown in 3-D ``s3`` (the curve alone, without
    the vertical legs), the slope ``dz/ds``, the curvature ``kappa``, ``kappa_tau`` (curvature
    times torsion), the torsion ``tau`` (NaN where the route is straight) and
    ``across_rate``."""

    points: FloatArray
    s: FloatArray
    s3: FloatArray
    slope: FloatArray
    kappa: FloatArray
    kappa_tau: FloatArray
    tau: FloatArray = field(repr=False)
    across_rate: FloatArray = field(repr=False, default_factory=lambda: np.zeros(0))
    """A bound of ``|kappa_tau|`` that sampling cannot miss: where the profile bends
    (``z'' != 0``), :func:`curvature_rate`; elsewhere ``|kappa_tau|`` itself, which has no
    sharp peak there (the curve climbs at a constant slope: a helix where it turns)."""


def _horizontal(segs: FloatArray, samples: int) -> tuple[FloatArray, ...]:
    """Points, first three derivatives in t and the horizontal distance, per sample of one
    grid over the chain (each segment's first sample after the first segment dropped)."""
    t = np.linspace(0.0, 1.0, samples + 1)
    pts = bezier.evaluate(segs, t)
    d = [bezier.derivative(segs, t, k) for k in (1, 2, 3)]
    speed = np.hypot(d[0][..., 0], d[0][..., 1])
    ds = 0.5 * (speed[:, 1:] + speed[:, :-1]) * np.diff(t)
    s = np.concatenate([[0.0], np.cumsum(ds)])
    keep = [np.concatenate([[True], np.ones(samples, bool)])] + \
        [np.concatenate([[False], np.ones(samples, bool)])] * (segs.shape[0] - 1)
    mask = np.concatenate(keep)

    def flat(a: FloatArray) -> FloatArray:
        return a.reshape(-1, *a.shape[2:])[mask]

    return flat(pts), flat(d[0]), flat(d[1]), flat(d[2]), s


def curvature_torsion(r1: FloatArray, r2: FloatArray, r3: FloatArray
                      ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The curvature, ``kappa_tau`` (signed; 0 where the curve is straight) and the torsion
    (NaN there) of a curve from its first three derivatives ``(..., 3)`` in any parameter."""
    c = np.cross(r1, r2)
    cn = np.linalg.norm(c, axis=-1)
    n1 = np.linalg.norm(r1, axis=-1)
    triple = (c * r3).sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = cn / n1**3
        ktau = np.where(cn > 0, triple / (cn * n1**3), 0.0)
        tau = np.where(cn > 0, triple / cn**2, np.nan)
    return kappa, ktau, tau


def curvature_rate(r1: FloatArray, r2: FloatArray, r3: FloatArray) -> FloatArray:
    r"""How fast the curvature vector :math:`K = \kappa N` turns and grows across the tangent,
    :math:`|dK/ds - (dK/ds \cdot T) T| = \sqrt{\kappa'^2 + (\kappa\tau)^2}` (1/m^2), from the
    first three derivatives ``(..., 3)`` in any parameter. It bounds ``|K tau|`` and, unlike it,
    is continuous where the curvature passes 0: there the osculating plane flips, and a curve
    that also bends vertically has ``K tau`` as sharp as its horizontal curvature rate over a
    stretch as short as the vertical curvature is small."""
    c = np.cross(r1, r2)
    n2 = (r1 * r1).sum(axis=-1)[..., None]
    a12 = (r1 * r2).sum(axis=-1)[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.cross(c, r1) / n2**2  # the curvature vector
        dk = (np.cross(np.cross(r1, r3), r1) + np.cross(c, r2)) / n2**2 - 4.0 * a12 / n2 * k
        t = r1 / np.sqrt(n2)
        across = dk - (dk * t).sum(axis=-1)[..., None] * t
        return np.asarray(np.linalg.norm(across, axis=-1) / np.sqrt(n2[..., 0]))


def sample_route(route: Route3D, samples: int = 2000, segments: slice | None = None
                 ) -> Samples3D:
    """The 3-D curve of ``route`` at ``samples`` parameters per horizontal segment, with its
    slope, curvature and torsion from the exact derivatives of the segments and the profile
    (chain rule through the horizontal distance); ``segments``: those only (a run of them, at
    their own distances along the route)."""
    segs = np.asarray(route.segments, dtype=float)
    at = 0.0
    if segments is not None:
        at = float(bezier.arc_length(segs[: segments.start]).sum()) if segments.start else 0.0
        segs = segs[segments]
    p, d1, d2, d3, s = _horizontal(segs, samples)
    s = s + at
    sp = np.hypot(d1[:, 0], d1[:, 1])
    dot12 = (d1 * d2).sum(axis=1)
    s1, s2 = sp, dot12 / sp
    s3 = ((d2 * d2).sum(axis=1) + (d1 * d3).sum(axis=1)) / sp - dot12**2 / sp**3
    zs = [route.profile.at(s, k) for k in (0, 1, 2, 3)]
    z1 = zs[1] * s1
    z2 = zs[2] * s1**2 + zs[1] * s2
    z3 = zs[3] * s1**3 + 3.0 * zs[2] * s1 * s2 + zs[1] * s3
    r1 = np.column_stack([d1, z1])
    r2 = np.column_stack([d2, z2])
    r3 = np.column_stack([d3, z3])
    kappa, ktau, tau = curvature_torsion(r1, r2, r3)
    rate = np.where(zs[2] != 0.0, curvature_rate(r1, r2, r3), np.abs(ktau))
    pts = np.column_stack([p, zs[0]])
    # chords of the dense samples (each segment has its own parameter speed, so a trapezoid
    # in t across a joint would mix two; a chord strays by ~ kappa^2 h^3 / 24)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return Samples3D(points=pts, s=s, s3=arc, slope=zs[1], kappa=kappa, kappa_tau=ktau,
                     tau=tau, across_rate=rate)


def speed_ceiling(profile: Profile, v_max: float, a_max: float
                  ) -> Callable[[FloatArray, FloatArray], FloatArray]:
    """The horizontal speed a climb allows (a :data:`flypath.trajectory.Ceiling`): the 3-D
    speed ``v sqrt(1 + z'^2)`` within ``v_max``, and the acceleration of the curve flown at
    ``v``, ``v^2 sqrt(kappa^2 + z''^2)``, within ``a_max``."""

    def ceiling(s: FloatArray, kappa: FloatArray) -> FloatArray:
        bend = np.hypot(kappa, profile.at(s, 2))
        with np.errstate(divide="ignore"):
            by_accel = np.sqrt(a_max / bend)
        return np.minimum(v_max / np.sqrt(1.0 + profile.at(s, 1) ** 2), by_accel)

    return ceiling


ACROSS_SHARE = 0.95
"""The share of the vehicle's jerk limit the speed profile holds the jerk across the osculating
plane to (:func:`flight_ceiling`); the rest is room for the 3-D Bézier curve's certified bounds
(:func:`flypath.bezier3d.certify_curve3d`), which hold over pieces, not at samples."""
ACROSS_SAMPLES = 2000
"""Samples per horizontal segment :func:`flight_ceiling` measures ``K tau`` on (those of
:func:`verify_route3d`)."""


def flight_ceiling(route: Route3D, limits: Any) -> Callable[[FloatArray, FloatArray],
                                                            FloatArray]:
    r"""The speed ceiling of ``route`` for a speed profile within ``limits`` (a
    :class:`~flypath.trajectory.SpeedLimits`): its climbs' (:func:`speed_ceiling`) and, with a
    jerk limit, the jerk across the osculating plane. Flown at the 3-D speed :math:`v`, the
    curve's jerk has the component :math:`v^3 K \tau` along the binormal, whatever the
    acceleration along it; that is held to :data:`ACROSS_SHARE` of ``j_max``: at each of the
    profile's samples, the horizontal speed is at most the least
    :math:`(share\, j_{max} / R)^{1/3} / \sqrt{1 + z'^2}` over the route's dense samples
    from the sample before it to the one after (between two samples the speed flown is at
    most the larger of theirs), never below ``v_min`` (a vehicle that cannot fly slower then
    breaks the limit, and its check says so). :math:`R` is
    :attr:`Samples3D.across_rate`, a bound of :math:`|K\tau|` with no peak narrower than the
    samples (where the profile bends, ``K tau`` peaks as sharply as the horizontal curvature
    rate at an S-bend's inflection, over millimetres)."""
    climbs = speed_ceiling(route.profile, limits.v_max, limits.a_lat_max)
    if limits.j_max is None:
        return climbs
    at, most = [], []
    for run in _unlevel_runs(route):  # on a level stretch the curve is flat: K tau is 0
        smp = sample_route(route, ACROSS_SAMPLES, run)
        with np.errstate(divide="ignore"):
            most.append(np.cbrt(ACROSS_SHARE * limits.j_max / smp.across_rate)
                        / np.sqrt(1.0 + smp.slope**2))
        at.append(smp.s)
    where, cut = np.concatenate([[], *at]), np.concatenate([[], *most])

    def ceiling(s: FloatArray, kappa: FloatArray) -> FloatArray:
        n = len(s)
        bins = np.clip(np.searchsorted(s, where, side="right") - 1, 0, n - 1)
        cap = np.full(n, np.inf)
        np.minimum.at(cap, bins, cut)
        np.minimum.at(cap, np.clip(bins + 1, 0, n - 1), cut)
        return np.minimum(climbs(s, kappa), np.maximum(cap, limits.v_min))

    return ceiling


def _unlevel_runs(route: Route3D) -> list[slice]:
    """The runs of the horizontal segments of ``route`` along which its profile is not level
    (a piece between two knots of the same altitude, slope 0 and second derivative 0 at both
    is level)."""
    prof = route.profile
    dz = np.zeros_like(prof.z) if prof.dz is None else prof.dz
    ddz = np.zeros_like(prof.z) if prof.ddz is None else prof.ddz
    level = (np.diff(prof.z) == 0) & (dz[:-1] == 0) & (dz[1:] == 0) & (ddz[:-1] == 0) \
        & (ddz[1:] == 0)
    lo, hi = prof.s[:-1][~level], prof.s[1:][~level]
    start = np.r_[0.0, np.cumsum(bezier.arc_length(np.asarray(route.segments, dtype=float)))]
    # a segment meets a piece that is not level where their spans overlap (by a hair more)
    a, b = start[:-1, None], start[1:, None]
    bends = ((a <= hi + 1e-6) & (b >= lo - 1e-6)).any(axis=1)
    edges = np.flatnonzero(np.diff(np.r_[0, bends.astype(int), 0]))
    return [slice(int(i), int(j)) for i, j in zip(edges[::2], edges[1::2], strict=True)]


def speed_limits(limits: dict[str, float]) -> Any:
    """The :class:`~flypath.trajectory.SpeedLimits` of the vehicle of ``limits``
    (:func:`route_limits`): its jerk included, from and to its slowest speed."""
    from flypath.trajectory import SpeedLimits

    return SpeedLimits(v_max=limits["v_max"], a_lat_max=limits["a_lat_max"],
                       a_long_max=limits["a_long_max"], v_start=limits["v_min"],
                       v_end=limits["v_min"], j_max=limits["j_max"], v_min=limits["v_min"])


def flown_profile(route: Route3D, limits: dict[str, float]) -> Any:
    """The speed profile (a :class:`~flypath.trajectory.Trajectory`: horizontal speeds and
    distances) the vehicle of ``limits`` (:func:`route_limits`) flies ``route`` with: the
    fastest within its limits and :func:`flight_ceiling`."""
    from flypath.trajectory import speed_profile

    sl = speed_limits(limits)
    return speed_profile(route.segments, sl, ceiling=flight_ceiling(route, sl))


def jerk_across(smp: Samples3D, flown: Any) -> FloatArray:
    """Per sample of ``smp``, the jerk across the osculating plane (m/s^3), ``v^3 |K tau|`` at
    the 3-D speed of the profile ``flown`` (interpolated between its samples)."""
    v = np.interp(smp.s, flown.s, flown.speed) * np.sqrt(1.0 + smp.slope**2)
    return np.asarray(v**3 * np.abs(smp.kappa_tau))


def length_3d(route: Route3D, samples: int = 400) -> float:
    """The distance flown (m): the vertical legs and the 3-D curve."""
    return abs(route.takeoff_m) + abs(route.landing_m) + float(
        sample_route(route, samples).s3[-1])


# -- roofs ------------------------------------------------------------------------------------

def footprint_geometry(o: Obstacle) -> shapely.Geometry:
    """An obstacle's footprint as shapely geometry; a circle as its centre (the distance to
    the disc is the distance to its centre less the radius)."""
    if isinstance(o, Rect):
        return shapely.box(o.min[0], o.min[1], o.max[0], o.max[1])
    if isinstance(o, Circle):
        return shapely.Point(o.center)  # distance to the disc: to its centre less the radius
    if isinstance(o, Polygon):
        return o.geometry()
    raise TypeError(f"not an obstacle: {o!r}")


NEAR_RUN = 32
"""Points per query of :meth:`Roofs.near`'s tree (a route's samples, neighbours in turn)."""
NEAR_SPAN_M = 40.0
"""A run of :data:`NEAR_RUN` points spread wider than this (m) is asked point by point."""


@dataclass(frozen=True, eq=False)
class Roofs:
    """The obstacles that have a height, their tops plus the margin (``ceilings``), and an
    index for "which are within a distance of these points" on their true footprints."""

    obstacles: tuple[Obstacle, ...]
    ceilings: FloatArray
    radius: FloatArray
    geoms: NDArray[Any]
    tree: shapely.STRtree

    @classmethod
    def of(cls, obstacles: tuple[Obstacle, ...], heights: tuple[float | None, ...],
           margin: float, below: float = math.inf) -> Roofs:
        """Those of ``obstacles`` with a height whose top plus ``margin`` is below ``below``."""
        keep = [i for i, h in enumerate(heights) if h is not None and h + margin < below]
        obs = tuple(obstacles[i] for i in keep)
        geoms = np.array([footprint_geometry(o) for o in obs], dtype=object)
        radius = np.array([o.radius if isinstance(o, Circle) else 0.0 for o in obs])
        ceilings = np.array([float(heights[i]) + margin for i in keep])  # type: ignore[arg-type]
        return cls(obs, ceilings, radius, geoms, shapely.STRtree(geoms))

    @classmethod
    def of_scene(cls, scene: Any, margin: float, below: float = math.inf,
                 without: tuple[int, ...] = ()) -> Roofs:
        """The roofs of ``scene`` below ``below``: its obstacles with a height (but those
        ``without``: flown around), and its no-fly zones with a ceiling, their top its ceiling
        (a zone's floor is not used: below its ceiling it is taken as solid down to the
        ground, the safe side)."""
        zones = tuple(z for z in scene.zones if z.ceiling is not None)
        heights = scene.heights or (None,) * len(scene.obstacles)
        drop = set(without)
        keep = [i for i in range(len(scene.obstacles)) if i not in drop]
        return cls.of((*(scene.obstacles[i] for i in keep), *(z.shape for z in zones)),
                      (*(heights[i] for i in keep), *(z.ceiling for z in zones)), margin,
                      below)

    def near(self, xy: FloatArray, dist: float) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """Pairs (point, roof) with the point closer than ``dist`` to the roof's footprint,
        sorted by point. Fastest on points in order along a route (runs of neighbours)."""
        if not len(self.obstacles) or not len(xy):
            empty = np.zeros(0, dtype=np.intp)
            return empty, empty
        xy = np.asarray(xy, dtype=float)
        pts = shapely.points(xy)
        reach = dist + float(self.radius.max(initial=0.0))
        # the tree is asked once per run of NEAR_RUN points (neighbours along a route), with
        # the run's box grown by the reach; each point then against its run's roofs only. A
        # run spread wider than NEAR_SPAN_M (points far apart) asks it point by point
        first = np.arange(0, len(xy), NEAR_RUN)
        lo, hi = np.minimum.reduceat(xy, first, axis=0), np.maximum.reduceat(xy, first, axis=0)
        size = np.diff(np.r_[first, len(xy)])
        wide = (hi - lo).max(axis=1) > NEAR_SPAN_M
        ir, io = self.tree.query(shapely.box(*(lo - reach).T, *(hi + reach).T)[~wide])
        ir = np.flatnonzero(~wide)[ir]
        n = size[ir]
        ip = np.repeat(first[ir] - np.cumsum(n) + n, n) + np.arange(n.sum())
        io = np.repeat(io, n)
        one = np.flatnonzero(np.repeat(wide, size))
        jp, jo = self.tree.query(pts[one], predicate="dwithin", distance=reach)
        ip, io = np.r_[ip, one[jp]], np.r_[io, jo]
        d = shapely.distance(pts[ip], self.geoms[io]) - self.radius[io]
        ok = d < dist
        order = np.lexsort((io[ok], ip[ok]))  # by point, then roof
        return ip[ok][order], io[ok][order]


def roof_floor(roofs: Roofs, xy: FloatArray, dist: float) -> FloatArray:
    """Per point, the lowest altitude clear of every roof within ``dist`` (0 where none is)."""
    floor = np.zeros(len(xy))
    ip, io = roofs.near(xy, dist)
    np.maximum.at(floor, ip, roofs.ceilings[io])
    return floor


# -- the profile ------------------------------------------------------------------------------

def _lowest_start(s: FloatArray, floor: FloatArray, z_from: float, z_to: float,
                  slope: float, zpp: float, zppp: float, hover: bool) -> tuple[float, float]:
    """The lowest altitude (and the run) a climb to ``z_to`` along the distances ``s`` may
    start from, at least ``z_from``, clearing ``floor`` (bisection: a higher start is a
    shorter climb and lies higher everywhere). Without ``hover`` it starts at ``z_from`` or
    there is none (``nan``)."""

    def clears(z0: float) -> bool:
        if z0 >= z_to:
            return True
        run = ramp_length(z_to - z0, slope, zpp, zppp)
        u = np.clip(s / run, 0.0, 1.0)
        q = np.polynomial.polynomial.polyval(u, _BASIS[1])  # the smoothstep
        return bool((z0 + (z_to - z0) * q >= floor).all())

    if clears(z_from):
        z0 = z_from
    elif not hover:
        return math.nan, math.nan
    else:
        lo, z0 = z_from, z_to
        while z0 - lo > 1e-3:
            mid = 0.5 * (lo + z0)
            lo, z0 = (lo, mid) if clears(mid) else (mid, z0)
    run = ramp_length(z_to - z0, slope, zpp, zppp) if z_to > z0 else 0.0
    return (z_to, 0.0) if run < MIN_RUN_M else (z0, run)


def _envelope(s: FloatArray, floor: FloatArray, slope_up: float, slope_down: float
              ) -> FloatArray:
    """The lowest altitudes a profile within the slopes may pass at ``s`` and still clear
    ``floor``: before a roof it must have climbed to within ``slope_up`` times the distance
    of its top, after one it may have come down by ``slope_down`` times it."""
    e = np.maximum(floor, np.maximum.accumulate(floor + slope_down * s) - slope_down * s)
    return np.asarray(np.maximum(e, np.maximum.accumulate((e - slope_up * s)[::-1])[::-1]
                                 + slope_up * s))


def _upper_hull(s: FloatArray, e: FloatArray) -> FloatArray:
    """The vertices ``(s, z)`` of the upper convex hull of the points ``(s, e)``, left to right
    (GEOS's hull of them and two points below both ends)."""
    low = float(e.min()) - 1.0
    pts = np.column_stack([np.r_[s[0], s, s[-1]], np.r_[low, e, low]])
    ring = shapely.get_coordinates(shapely.convex_hull(shapely.multipoints(pts)))
    return np.unique(ring[ring[:, 1] > low + 0.5], axis=0)


def _chord_slopes(v: FloatArray) -> FloatArray:
    """The slopes of the chain ``v``'s chords, those within 1e-9 of level made level."""
    m = np.diff(v[:, 1]) / np.diff(v[:, 0])
    return np.asarray(np.where(np.abs(m) < 1e-9, 0.0, m))


def _corners(m: FloatArray, zpp: float, zppp: float
             ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per inner corner of a concave chain of chord slopes ``m``: how far its rounding reaches
    before and after it, and the run from the slope before to 0 where it is the top (the
    slope changes sign; 0 elsewhere). A rounding from slope ``a`` to ``b`` over ``L`` (the
    slope going as ``3u^2 - 2u^3``) has ``|z''| <= 1.5 |b - a| / L`` and its derivative
    within ``6 |b - a| / L^2``: each run is the shortest within ``zpp`` and ``zppp``."""
    ml, mr = m[:-1], m[1:]

    def run(dm: FloatArray) -> FloatArray:
        dm = np.maximum(dm, 0.0)  # a concave chain's; rounding may leave -1e-17
        need = np.maximum(1.5 * dm / zpp, np.sqrt(6.0 * dm / zppp))
        return np.asarray(np.maximum(need * (1.0 + 1e-6), 2.0 * MIN_RUN_M))

    top = (ml > 0.0) & (mr < 0.0)
    both = run(ml - mr)
    up, down = np.where(top, run(np.abs(ml)), 0.0), np.where(top, run(np.abs(mr)), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        x = np.where(top, (ml * up + mr * down) / (2.0 * (ml - mr)), 0.0)  # the top's place
    before = np.where(top, up - x, 0.5 * both)
    after = np.where(top, x + down, 0.5 * both)
    return before, after, up


def _rounded(v: FloatArray, zpp: float, zppp: float, hover: bool) -> FloatArray | None:
    """Merge vertices of the concave chain ``v`` until each corner's rounding
    (:func:`_corners`) fits between its neighbours': two corners become the meeting point of
    the chords beyond them (above the chord between them); a corner too near an end moves
    that end up the next chord (a taller vertical leg; ``None`` without ``hover``)."""
    v = v.copy()
    while len(v) > 2:
        m = _chord_slopes(v)
        before, after, _ = _corners(m, zpp, zppp)
        gap = np.diff(v[:, 0]) - np.r_[0.0, after] - np.r_[before, 0.0]
        if (gap >= MIN_RUN_M).all():
            return v
        j = int(np.argmin(gap))  # the chord j .. j+1 is too short
        if 0 < j < len(v) - 2:
            sj = (v[j + 1, 1] - v[j, 1] + m[j - 1] * v[j, 0] - m[j + 1] * v[j + 1, 0]) \
                / (m[j - 1] - m[j + 1])
            sj = min(max(sj, v[j, 0]), v[j + 1, 0])  # where it lies, but for rounding
            v = np.vstack([v[:j], [[sj, v[j, 1] + m[j - 1] * (sj - v[j, 0])]], v[j + 2:]])
        elif not hover:
            return None
        elif j == 0:  # the start climbs the second chord's line
            v = np.vstack([[[v[0, 0], v[1, 1] - m[1] * (v[1, 0] - v[0, 0])]], v[2:]])
        else:
            v = np.vstack([v[:-2], [[v[-1, 0], v[-2, 1] + m[-2] * (v[-1, 0] - v[-2, 0])]]])
    return v


def _chain_profile(v: FloatArray, zpp: float, zppp: float) -> Profile:
    """The profile along the concave chain ``v`` with its corners rounded (:func:`_corners`):
    straight pieces on the chords (a piece with both slopes the chord's is straight), and
    across each corner a piece from one chord's slope to the next's, split at the top where
    the slope changes sign (0 there), so that every piece is monotone."""
    m = _chord_slopes(v)
    before, after, up = _corners(m, zpp, zppp)
    knots = [(v[0, 0], v[0, 1], m[0])]
    for j in range(1, len(v) - 1):
        ml, mr, a, b, u = m[j - 1], m[j], before[j - 1], after[j - 1], up[j - 1]
        knots.append((v[j, 0] - a, v[j, 1] - ml * a, ml))
        if u > 0.0:  # the top: a half rounding each side of it
            knots.append((v[j, 0] - a + u, v[j, 1] - ml * a + 0.5 * ml * u, 0.0))
        knots.append((v[j, 0] + b, v[j, 1] + mr * b, mr))
    knots.append((v[-1, 0], v[-1, 1], m[-1]))
    k = np.array(knots)
    return Profile(k[:, 0] - k[0, 0], np.maximum(k[:, 1], 0.0), k[:, 2])


def _summit(s: FloatArray, a: float, b: float, top: float, slope_up: float,
            slope_down: float) -> int:
    """The sample where a route from ``a`` to ``b`` that must reach ``top`` is shortest doing
    so (two straight lines meet there, as a ray reflects), within the slopes where they
    allow it."""
    length = float(s[-1])
    up, down = max(top - a, 0.0), max(top - b, 0.0)
    at = length * up / (up + down) if up + down > 0 else 0.5 * length
    lo, hi = up / slope_up, length - down / slope_down
    if lo <= hi:
        at = min(max(at, lo), hi)
    return int(np.clip(np.searchsorted(s, at), 0, len(s) - 1))


def _floor_target(s: FloatArray, floor: float, z0: float, z1: float, slope_up: float,
                  slope_down: float, zpp: float, zppp: float
                  ) -> tuple[FloatArray, FloatArray] | None:
    """What the taut profile from ``z0`` to ``z1`` must hold of the band's ``floor`` at the
    samples ``s``, and where its hull is led to reach it (``None``: the route is too short to
    hold it; it must then reach it somewhere). The floor is held from the run of the
    steepest ramp from ``z0`` up to the floor (no later than :func:`floor_stretch` asks, the
    route's top being no lower), likewise before the end; the hull's corner is put the reach
    of a full-slope corner's rounding (:func:`_corners`) before that, where a straight climb
    allows."""
    lo, hi = floor_stretch(z0, z1, floor, float(s[-1]), slope_up, slope_down, zpp, zppp)
    if floor <= 0.0 or lo >= hi:
        return None
    half = _corners(np.array([slope_up, 0.0, -slope_down]), zpp, zppp)[0]
    up = max((floor - z0) / slope_up, lo - float(half[0]))
    down = max((floor - z1) / slope_down, float(s[-1]) - hi - float(half[1]))
    hold = np.where((s >= lo) & (s <= hi), floor - 0.1 * FLOOR_TOL_M, 0.0)
    lead = np.where((s >= up) & (s <= s[-1] - down), floor, 0.0)
    return hold, lead


def _taut(s: FloatArray, floor: FloatArray, a_min: float, b_min: float, slope_up: float,
          slope_down: float, zpp: float, zppp: float, hover: bool, top_min: float,
          top_max: float) -> Profile | None:
    """The shortest profile of its kind clearing ``floor`` and holding the band's floor
    ``top_min`` but on its climb-out and approach (module docstring of :func:`build_profile`):
    the upper convex hull of the lowest altitudes within the slopes, its corners rounded;
    raised where a rounding dips below what it must clear. ``None`` where it cannot be had
    (then :func:`build_profile` climbs to the cruise)."""
    need = floor.copy()
    up, down = slope_up * (1 - 1e-9), slope_down * (1 - 1e-9)
    ends_z = (a_min, b_min)
    for _ in range(TAUT_ROUNDS):
        held = _floor_target(s, top_min, *ends_z, slope_up, slope_down, zpp, zppp)
        target, lead = (floor, need) if held is None else \
            (np.maximum(floor, held[0]), np.maximum(need, held[1]))
        if held is None and target.max(initial=0.0) < top_min:  # reach the floor somewhere
            target = target.copy()
            target[_summit(s, a_min, b_min, top_min, slope_up, slope_down)] = top_min
            lead = np.maximum(lead, target)
        if not hover:
            e = _envelope(s, lead, up, down)
            if e[0] > a_min or e[-1] > b_min:
                return None
        # the take-off's and the landing's tops bound what follows and precedes them too
        lead = lead.copy()
        lead[0], lead[-1] = max(a_min, lead[0]), max(b_min, lead[-1])
        e = _envelope(s, lead, up, down)
        v = _rounded(_upper_hull(s, e), zpp, zppp, hover)
        if v is not None and v[:, 1].max() <= top_max + 1e-9:  # a plateau at the cruise
            v[:, 1] = np.minimum(v[:, 1], top_max)  # (the envelope's sums round up)
        if v is None or v[:, 1].max() > top_max or (not hover and (
                v[0, 1] > a_min or v[-1, 1] > b_min)):
            return None
        try:
            prof = _chain_profile(v, zpp, zppp)
        except Route3DError:  # not expected (a piece that turns back): the ramps then
            return None
        lo, hi = prof.piece_slopes()
        if prof.piece_curvature().max() > zpp or hi.max() > slope_up or -lo.min() > slope_down:
            return None  # not expected (the chords are within the slopes): the ramps then
        short = target - prof.at(s)
        if short.max() <= 0.0 and holds_floor(prof, top_min, slope_up, slope_down, zpp,
                                                 zppp):
            return prof
        # the sag made good, and half again: the corner's rounding moves with the hull
        need = np.where(short > 0.0, np.maximum(need, lead) + 1.5 * short + 1e-3, need)
        ends_z = (float(prof.z[0]), float(prof.z[-1]))  # a taller leg holds the floor sooner
    return None


def spaced_points(segs: FloatArray, spacing: float) -> tuple[FloatArray, FloatArray]:
    """Points of the chain ``segs`` at most ``spacing`` apart along it, and their distance
    along it: each segment at equal steps of its parameter, as many as
    ``3 max |P_j+1 - P_j| / spacing`` (at least 8; ``|B'(t)|`` is at most that over the
    hodograph's hull), its distances the trapezoids of ``|B'|`` scaled to its arc length
    (:func:`~flypath.geometry.bezier.arc_length`), so that they meet at its end; a segment's
    first point (the last one's end) once."""
    legs = np.linalg.norm(np.diff(segs, axis=1), axis=2).max(axis=1)
    n = np.maximum(8, np.ceil(3.0 * legs / spacing)).astype(np.intp)
    seg = np.repeat(np.arange(segs.shape[0]), n + 1)
    first = np.cumsum(n + 1) - (n + 1)
    t = (np.arange(seg.size) - first[seg]) / n[seg]
    ctrl = segs[seg]
    pts = np.einsum("kj,kjd->kd", bezier.bernstein_matrix(t), ctrl)
    vel = np.einsum("kj,kjd->kd", bezier.bernstein_matrix(t, 1), ctrl)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    inner = seg[1:] == seg[:-1]  # steps within a segment (not from one's end to the next)
    ds = np.where(inner, 0.5 * (speed[1:] + speed[:-1]) * np.diff(t), 0.0)
    total = np.bincount(seg[1:], weights=ds, minlength=segs.shape[0])
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(total > 0, bezier.arc_length(segs) / total, 1.0)
    s = np.concatenate([[0.0], np.cumsum(ds * scale[seg[1:]])])
    keep = np.r_[True, inner]
    return pts[keep], s[keep]


def route_floor(segments: ArrayLike, roofs: Roofs, margin: float, spacing: float = 0.5
                ) -> tuple[FloatArray, FloatArray]:
    """Samples of the horizontal route ``segments`` at most ``spacing`` apart: their distance
    along it ``s`` and the lowest altitude a profile may have there to clear ``roofs`` by
    ``margin`` (0 where none is near; what :func:`build_profile` plans over). A monotone piece
    of profile no lower than it at the samples clears the roofs between them too: a point
    between two samples lies within ``spacing / 2`` of one, and each sample's floor is the
    largest of its own and its neighbours'."""
    p, s = spaced_points(np.asarray(segments, dtype=float), spacing)
    floor = roof_floor(roofs, p, margin + 0.5 * spacing)
    pad = np.pad(floor, 1, mode="edge")
    floor = np.maximum(floor, np.maximum(pad[:-2], pad[2:]))
    return s, np.where(floor > 0, floor + ROOF_SLACK_M, 0.0)


def build_profile(segments: ArrayLike, roofs: Roofs, *, margin: float, cruise: float,
                  start_z: float, goal_z: float, kappa_max: float, slope_up: float,
                  slope_down: float, hover: bool = True, spacing: float = 0.5,
                  shape: str = "ramps", top_min: float = 0.0, sigma_max: float
                  ) -> Profile | None:
    """The altitude profile of a horizontal route planned in the layer at ``cruise``
    (``roofs``: those flown over there), in one of two shapes (``shape``):

    * ``"ramps"``: climb from the lowest take-off altitude that clears the roofs along the
      way to ``cruise``, cruise, descend to the lowest altitude that does, land (module
      docstring);
    * ``"taut"``: the shortest of its kind, a string pulled taut over the roofs: the upper
      convex hull of the lowest altitudes that clear them within the slopes (and hold
      ``top_min``, the band's floor, but on the climb-out and the approach:
      :func:`holds_floor`; reach it, on a route too short), straight climbs and descents along its
      chords, their corners rounded within the vertical curvature; it climbs no higher than
      the roofs need (at most ``cruise``) and as gently as they allow. Where it cannot be had
      (a vehicle that cannot hover and a roof in its way), the ramps.

    Every climb and descent keeps :data:`VERTICAL_SHARE` of the vehicle's curvature limit
    ``kappa_max`` (its vertical curvature) and of its curvature-rate limit ``sigma_max`` (the
    rate of that), within the slopes.

    ``None`` where a vehicle that cannot ``hover`` finds no climb or descent that clears the
    roofs, or the route is too short for both."""
    if start_z > cruise or goal_z > cruise:
        raise Route3DError(f"the start ({start_z:g} m) and the goal ({goal_z:g} m) must lie no "
                           f"higher than the cruise altitude ({cruise:g} m)")
    zpp, zppp = VERTICAL_SHARE * kappa_max, VERTICAL_SHARE * sigma_max
    s, floor = route_floor(segments, roofs, margin, spacing)
    length = float(s[-1])
    lift = vertical_leg_m(hover)
    if shape not in PROFILE_SHAPES:
        raise ValueError(f"shape must be one of {PROFILE_SHAPES}, got {shape!r}")
    if shape == "taut":
        taut = _taut(s, floor, min(cruise, start_z + lift), min(cruise, goal_z + lift),
                     slope_up, slope_down, zpp, zppp, hover,
                     min(top_min, cruise), cruise)
        if taut is not None:
            return taut
    z_up, run_up = _lowest_start(s, floor, min(cruise, start_z + lift), cruise, slope_up, zpp,
                                 zppp, hover)
    back = length - s[::-1]
    z_dn, run_dn = _lowest_start(back, floor[::-1], min(cruise, goal_z + lift), cruise,
                                 slope_down, zpp, zppp, hover)
    if math.isnan(z_up) or math.isnan(z_dn):
        return None
    if run_up + run_dn > length:  # shorten both in proportion: each starts higher
        if not hover:
            return None
        k = length / (run_up + run_dn)
        run_up, run_dn = run_up * k, run_dn * k
        z_up = max(z_up, cruise - ramp_rise(run_up, slope_up, zpp, zppp))
        z_dn = max(z_dn, cruise - ramp_rise(run_dn, slope_down, zpp, zppp))
    knots, zs = [0.0], [z_up]
    if run_up > 0:
        knots.append(run_up)
        zs.append(cruise)
    if length - run_dn > knots[-1] + 1e-9:  # a level cruise between
        knots.append(length - run_dn)
        zs.append(cruise)
    if knots[-1] < length:
        knots.append(length)
        zs.append(z_dn)
    return Profile(np.array(knots), np.array(zs))


# -- verification -----------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Verification3D:
    """:func:`verify_route3d`'s verdict. ``collides``: the horizontal route meets the margin of
    what reaches its highest altitude (``layer``, the 2-D exact check), or a sample of the
    3-D curve or of a vertical leg lies within the margin of a footprint (horizontally) and
    lower than its top plus the margin. ``within_limits``: curvature, climb and descent slopes
    and the jerk across the osculating plane within ``limits``."""

    collides: bool
    layer: Any
    """The :class:`~flypath.checking.Verification` of the horizontal route in the layer at the
    route's highest altitude."""
    roof_hits: int
    """Samples below a roof's top plus the margin, within the margin of its footprint."""
    first_hit_point: tuple[float, float, float] | None
    min_roof_clearance_m: float
    """The least height above a roof's top plus the margin, over the samples within the margin
    of its footprint (``inf``: the route passes over no roof that close)."""
    kappa_max: float
    kappa_tau_max: float
    tau_turning_max: float
    """The largest torsion where the route turns (curvature >= :data:`TURNING` of the limit;
    0 where it never does)."""
    climb_slope_max: float
    descent_slope_max: float
    limits: dict[str, float]
    samples_per_segment: int
    in_band: bool = True
    """The cruise altitude lies within the scenario's band, the route never above it and never
    below its floor but on the climb-out and the approach (``floor_held``)."""
    floor_held: bool = True
    """The route holds the band's floor but on its climb-out and approach (:func:`holds_floor`:
    no further from the take-off than the steepest ramp from its top to the route's top, nor
    from the landing or from where a flight's descent began, ``approach``)."""
    jerk_across_max: float = 0.0
    """The largest jerk across the osculating plane, ``v^3 |K tau|`` (m/s^3), flown with the
    route's speed profile (:func:`jerk_across`), held to ``j_max``; 0 where ``limits`` has no
    ``j_max`` (``K tau`` is then held to ``kappa_tau_max``, as at the speed of the tightest
    turn)."""
    vertical_rate_max: float = 0.0
    """The profile's largest ``|d3z/ds3|`` (1/m^2, exact per piece:
    :meth:`Profile.piece_rate`), the rate of the vertical curvature, held to
    :data:`VERTICAL_SHARE` of the curvature-rate limit ``kappa_tau_max`` as the climbs are
    planned."""

    @property
    def within_limits(self) -> bool:
        lim, tol = self.limits, 1.0 + 1e-6
        return (self.kappa_max <= lim["kappa_max"] * tol
                and (self.kappa_tau_max <= lim["kappa_tau_max"] * tol if "j_max" not in lim
                     else self.jerk_across_max <= lim["j_max"] * tol)
                and self.vertical_rate_max <= VERTICAL_SHARE * lim["kappa_tau_max"] * tol
                and self.climb_slope_max <= lim["climb_slope"] * tol
                and self.descent_slope_max <= lim["descent_slope"] * tol)

    @property
    def ok(self) -> bool:
        return not self.collides and self.within_limits and self.in_band


def _jerk_across_max(route: Route3D, smp: Samples3D, limits: dict[str, float], flown: Any
                     ) -> float:
    """:attr:`Verification3D.jerk_across_max`: ``inf`` where the vehicle of ``limits`` has no
    speed profile along ``route`` (one that cannot fly as slowly as a corner needs)."""
    if not math.isfinite(limits.get("j_max", math.inf)):
        return 0.0  # no vehicle speeds: K tau is held as it is
    if flown is None:
        try:
            flown = flown_profile(route, limits)
        except FlypathError:
            return math.inf
    return float(jerk_across(smp, flown).max(initial=0.0))


def route_limits(vehicle: Any, kappa_max: float | None = None) -> dict[str, float]:
    """The limits a 3-D route of ``vehicle`` is held to (its curvature limit, or
    ``kappa_max``; ``kappa_tau_max`` its curvature-rate limit)."""
    v = vehicle if kappa_max is None else vehicle.with_kappa_max(kappa_max)
    return {"kappa_max": v.kappa_max, "kappa_tau_max": v.sigma_max,
            "climb_slope": v.slope_max(True), "descent_slope": v.slope_max(False),
            "j_max": v.j_max, "v_max": v.v_max, "a_lat_max": v.a_lat_max,
            "a_long_max": v.a_long_max, "v_min": v.v_min}


def _legs(route: Route3D, xy0: ArrayLike, xy1: ArrayLike, step: float) -> FloatArray:
    """Samples ``(k, 3)`` of the vertical take-off and landing, at most ``step`` apart."""
    out = []
    for xy, za, zb in ((xy0, route.start_z, route.profile.z[0]),
                       (xy1, route.profile.z[-1], route.goal_z)):
        k = max(2, int(math.ceil(abs(zb - za) / step)) + 1)
        z = np.linspace(za, zb, k)
        out.append(np.column_stack([np.broadcast_to(np.asarray(xy, float), (k, 2)), z]))
    return np.vstack(out)


def top_layer(scene: Any, top: float) -> Any:
    """The layer of ``scene`` at a route's highest altitude ``top``, wherever that is (the band
    widened to hold it: a route out of the band is still checked)."""
    from flypath.world.scenario import DEFAULT_ALTITUDE_BAND

    hi = (scene.altitude_band or DEFAULT_ALTITUDE_BAND)[1]
    return replace(scene, altitude_band=(0.0, max(hi, top))).at_altitude(max(top, 1e-9))


def verify_route3d(scene: Any, route: Route3D, limits: dict[str, float],
                   samples: int = 2000, approach: float = math.inf,
                   flown: Any = None) -> Verification3D:
    """Check ``route`` on ``scene`` (its margin settled: the one the route was planned with)
    on exact geometry: the horizontal route in the layer at its highest altitude
    (:func:`~flypath.checking.verify_path`), then every sample of the 3-D curve and of the
    vertical legs against the true footprints of the roofs lower than that, at its own
    altitude (module docstring); the curvature, torsion and slopes against ``limits``
    (:func:`route_limits`); and the band (its floor held but on the climb-out and the
    approach, from ``approach`` m on where that is sooner: :func:`holds_floor`). With ``j_max``
    in ``limits``, the jerk across the osculating plane along ``flown``, the route's speed
    profile (:func:`flown_profile`, computed where not given)."""
    from flypath.checking import verify_path
    from flypath.world.scenario import DEFAULT_ALTITUDE_BAND

    segs = np.asarray(route.segments, dtype=float)
    margin = float(scene.safety_margin)
    lo, hi = scene.altitude_band or DEFAULT_ALTITUDE_BAND
    top = route.top_m
    ver2 = verify_path(top_layer(scene, top).world(), segs, samples)
    smp = sample_route(route, samples)
    pts = np.vstack([smp.points, _legs(route, segs[0, 0], segs[-1, 3], 0.1)])
    roofs = Roofs.of_scene(scene, margin, below=top)
    ip, io = roofs.near(pts[:, :2], margin)
    above = pts[ip, 2] - roofs.ceilings[io]
    hit = above < 0.0
    first = None
    if hit.any():
        x, y, z = pts[ip[np.argmax(hit)]]
        first = (float(x), float(y), float(z))
    turning = smp.kappa >= TURNING * limits["kappa_max"]
    held = holds_floor(route.profile, lo, limits["climb_slope"], limits["descent_slope"],
                       VERTICAL_SHARE * limits["kappa_max"],
                       VERTICAL_SHARE * limits["kappa_tau_max"], approach)
    return Verification3D(
        collides=bool(ver2.collides or hit.any()), layer=ver2, roof_hits=int(hit.sum()),
        first_hit_point=first, min_roof_clearance_m=float(above.min(initial=math.inf)),
        kappa_max=float(smp.kappa.max()), kappa_tau_max=float(np.abs(smp.kappa_tau).max()),
        tau_turning_max=float(np.abs(smp.tau[turning]).max(initial=0.0)),
        climb_slope_max=float(max(0.0, smp.slope.max())),
        descent_slope_max=float(max(0.0, -smp.slope.min())),
        vertical_rate_max=float(route.profile.piece_rate().max(initial=0.0)),
        jerk_across_max=_jerk_across_max(route, smp, limits, flown),
        limits=dict(limits), samples_per_segment=samples,
        in_band=bool(lo <= route.cruise_m <= hi and top <= hi and held), floor_held=held)
