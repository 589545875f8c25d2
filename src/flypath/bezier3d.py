r"""A 3-D route as 3-D Bézier curves, and their certified check.

A :class:`~flypath.route3d.Route3D` is a horizontal route of cubics lifted by an altitude
profile :math:`z(s)` of the horizontal distance; :func:`to_curve3d` writes it as
:class:`Curve3D`, one polynomial curve in 3-D per piece: Bézier curves of degree 7
``(k, 8, 3)``. A piece is a part of one horizontal cubic between two of its parameters (the
cubics are cut where the profile has a knot, and halved where the fit needs it); its
horizontal control points are those of that part, raised to degree 7 (the same curve), and its
altitude is the polynomial of degree 7 in the piece's own parameter with the profile's
altitude and first three derivatives at both ends (by the chain rule through the horizontal
distance; the third, which sets ``K tau``, from the profile's piece on the piece's own side of
a knot). Two pieces that meet share the first two, so the curve is curvature-continuous
wherever the horizontal route is;
between its ends a piece follows the profile to within :data:`FIT_TOL_M` in altitude and
:data:`FIT_SLOPE_TOL` in slope (measured on :data:`FIT_SAMPLES` points a piece; a piece that
misses is halved).

:func:`certify_curve3d` proves the curve itself, not the profile it was fitted to:

* **Obstacles.** Each piece lies in the convex hull of its control points: horizontally in the
  hull of their ``(x, y)``, and no lower than their least altitude. What reaches the curve's
  highest control point (walls, the taller buildings, no-fly zones, the keep-in boundary)
  gets the certified 2-D check of the horizontal parts (:mod:`flypath.checking.certified`);
  a lower roof is cleared by a piece whose horizontal hull keeps the margin from its footprint
  or whose least control altitude is at least its top plus the margin (the prism of the
  footprint up to its top, grown by the margin); a piece not cleared is halved (de Casteljau),
  and an end of a piece, a point of the curve, found within it is a real collision. The
  vertical take-off and landing are checked exactly at their points.
* **Curvature** :math:`K = |r' \times r''| / |r'|^3`: the cross product is a polynomial whose
  Bernstein coefficients bound it (:func:`flypath.geometry.bernstein.cross`), and
  :math:`|r'|` is at least the least projection of the hodograph's control points on their
  mean direction.
* **What the vehicle feels of torsion** :math:`K\tau = (r' \times r'') \cdot r''' /
  (|r' \times r''|\,|r'|^3)`: the numerator over :math:`|r' \times r''|` is the component of
  :math:`r'''` across the osculating plane, at most its component across the tangent
  (:math:`|r' \times r'''| / |r'|`) and at most the numerator's bound over the cross product's
  least projection on its mean direction; over :math:`|r'|^3` as above. What is held is the
  jerk it makes across the plane, :math:`v^3 K\tau` at the most 3-D speed of the route's speed
  profile over each piece (:func:`~flypath.route3d.flight_ceiling`), within ``j_max``
  (without a jerk limit, :math:`K\tau` itself within ``kappa_tau_max``), wherever the
  curvature is at least :data:`KTAU_FLAT` (on a piece whose curvature bound is below it the
  osculating plane is not defined to the vehicle).
* **Climb and descent** :math:`z'/|(x', y')|`: the altitude's derivative is a polynomial of
  its own, the horizontal speed bounded below as :math:`|r'|` is.

Each bound holds over its whole piece; a piece whose bounds are not all within the limits is
halved, up to :data:`LIMIT_LEVELS` times, and one whose exact values at its ends or middle break
a limit is a real violation. The bounds reported are the largest over the pieces the proof
ended with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flypath.certified3d import MAX_LEVELS, _hits, _layer_check, _legs_hit
from flypath.errors import FlypathError
from flypath.geometry import bernstein, bezier
from flypath.route3d import Roofs, Route3D, Route3DError, curvature_torsion, flown_profile

__all__ = ["Curve3D", "CurveCertificate3D", "to_curve3d", "certify_curve3d",
           "sample_curve3d", "DEGREE", "FIT_TOL_M", "FIT_SLOPE_TOL", "LIMIT_LEVELS",
           "LIMIT_RTOL", "KTAU_FLAT"]

FloatArray = NDArray[np.float64]

DEGREE = 7
"""The degree of the pieces: 7, so that the altitude matches the profile's first three derivatives
at both ends (the third sets what the vehicle feels of torsion, ``K tau``)."""
FIT_TOL_M = 1e-4
"""A piece's altitude stays this close (m) to the profile's (on its fit samples)."""
FIT_SLOPE_TOL = 1e-7
"""... and its slope this close to the profile's."""
CUT_MIN_M = 1e-3
"""A cubic is cut at a profile's knot only where the knot is at least this far (m) from its
ends (the profile's shortest piece, :data:`flypath.route3d.MIN_RUN_M`)."""
FIT_SAMPLES = 17
"""Points a piece, ends included, the fit is measured on."""
FIT_ROUNDS = 20
"""Halvings at most of a piece whose fit misses."""
LIMIT_LEVELS = 24
"""Halvings at most of a piece in the proof of the limits."""
LIMIT_PIECES = 100_000
"""Pieces at most pending in the proof of the limits (more are left undecided)."""
KTAU_FLAT = 1e-4
"""``K tau`` is held on the pieces whose curvature bound is above this (1/m; a radius of 10 km):
where the curvature passes 0 (a straight into a spiral, an S-bend's inflection) the osculating
plane is not defined, and no bound of its turning holds across that point but the rate of the
curvature vector, there the horizontal route's curvature rate (held by the speed profile's
jerk limit); ``K tau`` is taken as 0 on such a piece."""
LIMIT_RTOL = 1e-6
"""A bound within this share over a limit still holds it (the sampled 3-D check's rounding)."""


@dataclass(frozen=True, eq=False)
class Curve3D:
    """A 3-D route's curve (module docstring): ``ctrl`` ``(k, 8, 3)``, and per piece the
    horizontal segment it is a part of and that part's parameters ``[t0, t1]``."""

    ctrl: FloatArray
    segment: NDArray[np.intp]
    t0: FloatArray
    t1: FloatArray
    fit_error_m: float
    """The largest altitude difference to the profile on the fit's samples (m)."""
    fit_slope_error: float
    """The largest slope difference to the profile there."""

    def horizontal(self, segments: FloatArray) -> FloatArray:
        """The pieces' horizontal parts as cubics ``(k, 4, 2)`` of the route's ``segments``."""
        return bernstein.split_at(np.asarray(segments, dtype=float)[self.segment], self.t0,
                                  self.t1)

    def to_dict(self) -> dict[str, Any]:
        """The ``route3d.curve`` entry of a route file."""
        return {"degree": DEGREE, "control_points": self.ctrl.tolist(),
                "fit_error_m": self.fit_error_m, "fit_slope_error": self.fit_slope_error}


def _derivative_at(segs: FloatArray, t: FloatArray, order: int) -> FloatArray:
    """The ``order``-th derivative ``(k, 2)`` of each cubic ``segs[i]`` at its own ``t[i]``."""
    d = segs
    for _ in range(order):
        d = bernstein.hodograph(d)
    return bernstein.evaluate_each(d, t[:, None])[:, 0]


def _arc_to(segs: FloatArray, t: FloatArray) -> FloatArray:
    """The horizontal distance from each cubic's start to its parameter ``t[i]``: the arc
    length of its part up to there."""
    return np.asarray(bezier.arc_length(bernstein.split_at(segs, np.zeros(len(segs)), t)))


def _param_at(segs: FloatArray, lengths: FloatArray, s: FloatArray) -> FloatArray:
    """The parameter of each cubic at the horizontal distance ``s[i]`` from its start
    (Newton's method on :func:`_arc_to`)."""
    t = np.clip(s / lengths, 0.0, 1.0)
    for _ in range(30):
        speed = np.linalg.norm(_derivative_at(segs, t, 1), axis=1)
        step = (_arc_to(segs, t) - s) / np.maximum(speed, 1e-300)
        t = np.clip(t - step, 0.0, 1.0)
        if np.abs(step).max(initial=0.0) < 1e-14:
            break
    return t


def _hermite(route: Route3D, segs: FloatArray, start: FloatArray, seg: NDArray[np.intp],
             t: FloatArray, span: FloatArray, inward: FloatArray) -> FloatArray:
    """The altitude and its first three derivatives in a piece's own parameter (of ``span``
    of the cubic's), ``(k, 4)``, at the parameters ``t`` of the cubics ``seg``; the third
    from the profile's piece ``inward`` m along the route from there (the profile's third
    derivative may jump at a knot: each piece takes its own side)."""
    c = segs[seg]
    s = start[seg] + _arc_to(c, t)
    d1, d2, d3 = (_derivative_at(c, t, k) for k in (1, 2, 3))
    v = np.hypot(d1[:, 0], d1[:, 1])
    # dv/dt and d2v/dt2; where the cubic stops (a cusp, never in a planned route) its
    # one-sided |B''| and 0
    dot12 = (d1 * d2).sum(1)
    vdot = np.divide(dot12, v, out=np.hypot(d2[:, 0], d2[:, 1]), where=v > 0)
    vddot = np.divide((d2 * d2).sum(1) + (d1 * d3).sum(1) - vdot**2, v, out=np.zeros_like(v),
                      where=v > 0)
    z, zs, zss = (route.profile.at(s, k) for k in (0, 1, 2))
    zsss = route.profile.at(s + inward, 3)
    return np.column_stack([z, zs * v * span, (zss * v * v + zs * vdot) * span**2,
                            (zsss * v**3 + 3.0 * zss * v * vdot + zs * vddot) * span**3])


def _pieces(route: Route3D, segs: FloatArray, start: FloatArray, seg: NDArray[np.intp],
            t0: FloatArray, t1: FloatArray) -> FloatArray:
    """Pieces ``(k, DEGREE + 1, 3)`` over the cubics ``seg`` between ``t0`` and ``t1``: the
    altitude the degree-7 polynomial with the profile's altitude and first three derivatives
    at both ends."""
    xy = bernstein.elevate(bernstein.split_at(segs[seg], t0, t1), DEGREE)
    nudge = np.minimum(1e-9, 0.25 * (_arc_to(segs[seg], t1) - _arc_to(segs[seg], t0)))
    a = _hermite(route, segs, start, seg, t0, t1 - t0, nudge)
    b = _hermite(route, segs, start, seg, t1, t1 - t0, -nudge)
    n = DEGREE
    f1, f2, f3 = n, n * (n - 1), n * (n - 1) * (n - 2)
    lo = [a[:, 0], a[:, 0] + a[:, 1] / f1, a[:, 0] + 2 * a[:, 1] / f1 + a[:, 2] / f2,
          a[:, 0] + 3 * a[:, 1] / f1 + 3 * a[:, 2] / f2 + a[:, 3] / f3]
    hi = [b[:, 0] - 3 * b[:, 1] / f1 + 3 * b[:, 2] / f2 - b[:, 3] / f3,
          b[:, 0] - 2 * b[:, 1] / f1 + b[:, 2] / f2, b[:, 0] - b[:, 1] / f1, b[:, 0]]
    z = np.column_stack(lo + hi)
    return np.concatenate([xy, z[..., None]], axis=-1)


def _fit_misses(route: Route3D, segs: FloatArray, start: FloatArray, seg: NDArray[np.intp],
                t0: FloatArray, t1: FloatArray, ctrl: FloatArray) -> tuple[FloatArray, ...]:
    """Per piece, its largest altitude and slope difference to the profile's on the fit's
    samples."""
    u = np.linspace(0.0, 1.0, FIT_SAMPLES)
    t = t0[:, None] + (t1 - t0)[:, None] * u
    k = len(seg)
    rep = np.repeat(seg, FIT_SAMPLES)
    s = start[rep] + _arc_to(segs[rep], t.ravel())
    pts = bernstein.evaluate(ctrl, u)
    vel = bernstein.evaluate(bernstein.hodograph(ctrl), u)
    dz = np.abs(pts[..., 2] - route.profile.at(s).reshape(k, -1)).max(axis=1)
    flat = np.hypot(vel[..., 0], vel[..., 1])
    slope = np.divide(vel[..., 2], flat, out=np.zeros_like(flat), where=flat > 0)
    # (where the curve stops, a cusp, its slope is not defined: not measured there)
    off = np.where(flat > 0, np.abs(slope - route.profile.at(s, 1).reshape(k, -1)), 0.0)
    ds = off.max(axis=1)
    return dz, ds


def to_curve3d(route: Route3D, tolerance: float = FIT_TOL_M,
               slope_tolerance: float = FIT_SLOPE_TOL) -> Curve3D:
    """The curve of ``route`` as 3-D Bézier pieces of degree 7 (module docstring), each within
    ``tolerance`` (m) of the profile's altitude and ``slope_tolerance`` of its slope."""
    if not (tolerance > 0 and slope_tolerance > 0):
        raise ValueError(f"the fit's tolerances must be > 0, got {tolerance!r} and "
                         f"{slope_tolerance!r}")
    segs = np.asarray(route.segments, dtype=float)
    lengths = bezier.arc_length(segs)
    start = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    knots = route.profile.s[1:-1]
    where = np.clip(np.searchsorted(start, knots, side="right") - 1, 0, len(segs) - 1)
    inner = knots - start[where]
    # a knot within CUT_MIN_M of a joint cuts nothing: a piece that short keeps no digits of its
    # third derivative (its control points at city coordinates), and the fit spans the knot
    cut = (inner > CUT_MIN_M) & (inner < lengths[where] - CUT_MIN_M)
    tk = _param_at(segs[where[cut]], lengths[where[cut]], inner[cut])
    seg = np.concatenate([np.arange(len(segs)), where[cut]])
    tt = np.concatenate([np.zeros(len(segs)), tk])
    order = np.lexsort((tt, seg))
    seg, tt = seg[order], tt[order]
    last = np.r_[seg[1:] != seg[:-1], True]
    t0, t1 = tt, np.where(last, 1.0, np.r_[tt[1:], 1.0])
    done: list[tuple[Any, ...]] = []
    worst = [0.0, 0.0]
    for _ in range(FIT_ROUNDS):
        ctrl = _pieces(route, segs, start, seg, t0, t1)
        dz, ds = _fit_misses(route, segs, start, seg, t0, t1, ctrl)
        miss = (dz > tolerance) | (ds > slope_tolerance)
        keep = ~miss
        done.append((seg[keep], t0[keep], t1[keep], ctrl[keep]))
        worst = [max(worst[0], float(dz[keep].max(initial=0.0))),
                 max(worst[1], float(ds[keep].max(initial=0.0)))]
        if not miss.any():
            break
        mid = 0.5 * (t0[miss] + t1[miss])
        seg = np.repeat(seg[miss], 2)
        t0 = np.column_stack([t0[miss], mid]).ravel()
        t1 = np.column_stack([mid, t1[miss]]).ravel()
    else:
        raise Route3DError(f"the 3-D curve could not be fitted to its profile within "
                           f"{tolerance:g} m in {FIT_ROUNDS} halvings")
    seg, t0, t1, ctrl = (np.concatenate([d[i] for d in done]) for i in range(4))
    order = np.lexsort((t0, seg))
    return Curve3D(ctrl=ctrl[order], segment=seg[order], t0=t0[order], t1=t1[order],
                   fit_error_m=worst[0], fit_slope_error=worst[1])


def _derivatives(ctrl: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    d1 = bernstein.hodograph(ctrl)
    d2 = bernstein.hodograph(d1)
    return d1, d2, bernstein.hodograph(d2)


def _least_along_mean(v: FloatArray) -> FloatArray:
    """Per polynomial curve ``(k, n, d)``: a lower bound of its length over ``[0, 1]``, its
    control points' least projection on their mean direction (0 where that is not > 0)."""
    mean = v.sum(axis=1)
    norm = np.linalg.norm(mean, axis=1)
    u = mean / np.where(norm > 0, norm, 1.0)[:, None]
    least = np.einsum("knd,kd->kn", v, u).min(axis=1)
    return np.where(norm > 0, np.maximum(least, 0.0), 0.0)


def _slope_proven(d1: FloatArray, cap: float) -> NDArray[np.bool_]:
    """Per piece, ``|z'| <= cap |(x', y')|`` proven over it: the polynomial
    ``cap^2 (x'^2 + y'^2) - z'^2`` has no negative Bernstein coefficient."""
    flat2 = bernstein.dot(d1[..., :2], d1[..., :2])
    return np.asarray((cap * cap * flat2 - bernstein.product(d1[..., 2], d1[..., 2]))
                      .min(axis=1) >= 0.0)


def _bounds(ctrl: FloatArray, cap: FloatArray) -> FloatArray:
    """Per piece, upper bounds ``(k, 4)`` of the curvature, ``|K tau|``, the climb slope and
    the descent slope over the whole piece (module docstring; ``inf`` where the speed may
    vanish). A slope whose ratio bound is over its ``cap`` but which the polynomial test
    (:func:`_slope_proven`) holds within it is bounded by the cap."""
    d1, d2, d3 = _derivatives(ctrl)
    speed = _least_along_mean(d1)
    flat = _least_along_mean(d1[..., :2])
    c = bernstein.cross(d1, d2)
    cmax = np.linalg.norm(c, axis=-1).max(axis=1)
    across = np.abs(bernstein.dot(c, d3)).max(axis=1)
    cmin = _least_along_mean(c)
    # r''' across the tangent, |r' x r'''| / |r'|: what of it may lie across the plane
    normal = np.linalg.norm(bernstein.cross(d1, d3), axis=-1).max(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.where(cmin > 0, np.minimum(normal / speed, across / cmin), normal / speed)
        cube = speed**3
        kappa = np.where(cmax > 0, cmax / cube, 0.0)
        ktau = np.where((rate > 0) & ~(kappa <= KTAU_FLAT), rate / cube, 0.0)
        lo, hi = bernstein.bounds(d1[..., 2])
        climb = np.where(hi > 0, hi / flat, 0.0)
        descent = np.where(lo < 0, -lo / flat, 0.0)
    for k, col in ((2, climb), (3, descent)):
        over = ~(col <= cap[k])
        if over.any():
            col[np.flatnonzero(over)[_slope_proven(d1[over], float(cap[k]))]] = cap[k]
    return np.nan_to_num(np.column_stack([kappa, ktau, climb, descent]), nan=np.inf, posinf=np.inf)


def _exact(ctrl: FloatArray, t: FloatArray) -> FloatArray:
    """Curvature, ``|K tau|``, climb and descent slope ``(k, m, 4)`` at the parameters ``t``,
    ``(m,)`` for every piece or ``(k, m)``, each piece its own."""
    at = bernstein.evaluate if np.ndim(t) == 1 else bernstein.evaluate_each
    d1, d2, d3 = (at(d, t) for d in _derivatives(ctrl))
    kappa, ktau, _ = curvature_torsion(d1, d2, d3)
    ktau = np.where(kappa > KTAU_FLAT, np.abs(ktau), 0.0)
    flat = np.hypot(d1[..., 0], d1[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = d1[..., 2] / flat
    return np.nan_to_num(np.stack([kappa, ktau, np.maximum(slope, 0), np.maximum(-slope, 0)],
                                  axis=-1), nan=np.inf, posinf=np.inf)


def _limits_proof(ctrl: FloatArray, limit: FloatArray, flown: _Flown | None
                  ) -> tuple[FloatArray, int, bool]:
    """(the bounds of the curvature, ``|K tau|``, the slopes and the jerk across the plane
    over the curve, pieces left undecided, a limit found broken at a point) within the five
    ``limit``: the jerk is ``v^3 |K tau|`` at the most 3-D speed ``flown`` has over each
    sub-piece (0 without ``flown``); with it, ``K tau``'s own limit is ``inf``."""
    base = ctrl - ctrl[:, :1]
    q, worst, cap = base, np.zeros(5), limit * (1.0 + LIMIT_RTOL)
    # each sub-piece: the piece it is part of and its parameters there
    owner, lo, hi = np.arange(len(ctrl)), np.zeros(len(ctrl)), np.ones(len(ctrl))
    for _ in range(LIMIT_LEVELS):
        q = q - q[:, :1]  # from its own first point: the derivatives of small pieces keep
        b = _bounds(q, cap)  # their digits
        b = _with_jerk(b, flown, owner, lo, hi)
        bad = (b > cap).any(axis=1)
        worst = np.maximum(worst, b[~bad].max(axis=0, initial=0.0))
        if not bad.any():
            return worst, 0, False
        q, owner, lo, hi = q[bad], owner[bad], lo[bad], hi[bad]
        # a breach is looked for on the piece itself, at the sub-piece's ends and middle (a
        # sub-piece many halvings down has lost digits: its own values are not evidence)
        t = lo[:, None] + (hi - lo)[:, None] * np.array([0.0, 0.5, 1.0])
        at = _with_jerk(_exact(base[owner], t), flown, owner, t)
        if (at.max(axis=1) > cap).any():
            return np.maximum(worst, b[bad].max(axis=0)), int(bad.sum()), True
        if len(q) > LIMIT_PIECES:
            break
        left, right = bernstein.split(q)
        mid = 0.5 * (lo + hi)
        q, owner = np.concatenate([left, right]), np.concatenate([owner, owner])
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
    b = _with_jerk(_bounds(q - q[:, :1], cap), flown, owner, lo, hi)
    return np.maximum(worst, b.max(axis=0, initial=0.0)), len(q), False


def _with_jerk(values: FloatArray, flown: _Flown | None, owner: NDArray[np.intp],
               lo: FloatArray, hi: FloatArray | None = None) -> FloatArray:
    """``values`` (``(k, ..., 4)``: curvature, ``|K tau|``, slopes, per sub-piece of the
    pieces ``owner``) with the jerk across the plane after them: ``|K tau|`` times the cube
    of the speed, the most over each sub-piece's ``[lo, hi]`` or, without ``hi``, at its
    points' parameters ``lo`` ``(k, m)`` (0 without ``flown``, and where ``K tau`` is 0;
    ``inf`` where ``K tau`` has no bound)."""
    ktau = values[..., 1]
    jerk = np.zeros(ktau.shape)
    rows = np.flatnonzero((ktau != 0).reshape(len(ktau), -1).any(axis=1))
    if flown is not None and rows.size:
        cubed = flown.cubed_at(owner[rows], lo[rows]) if hi is None else \
            flown.cubed_over(owner[rows], lo[rows], hi[rows])
        with np.errstate(invalid="ignore"):
            jerk[rows] = np.nan_to_num(ktau[rows] * cubed, nan=np.inf)
    return np.concatenate([values, jerk[..., None]], axis=-1)


@dataclass(frozen=True)
class _Flown:
    """The 3-D speeds a curve is flown at: the route's speed profile at its samples (``s``,
    horizontal distances; ``v3``, 3-D speeds), and where each piece lies along the route."""

    segs: FloatArray
    curve: Curve3D
    start: FloatArray
    """The horizontal distance at each segment's start."""
    s: FloatArray
    v3: FloatArray

    @classmethod
    def of(cls, route: Route3D, curve: Curve3D, flown: Any) -> _Flown:
        segs = np.asarray(route.segments, dtype=float)
        start = np.r_[0.0, np.cumsum(bezier.arc_length(segs))[:-1]]
        s = np.asarray(flown.s, dtype=float)
        v3 = np.asarray(flown.speed, dtype=float) * np.sqrt(1.0 + route.profile.at(s, 1) ** 2)
        return cls(segs, curve, start, s, v3)

    def distance(self, owner: NDArray[np.intp], u: FloatArray) -> FloatArray:
        """The horizontal distance at parameter ``u`` of each sub-piece's piece ``owner``."""
        c, k = self.curve, self.curve.segment[owner]
        t = c.t0[owner] + u * (c.t1[owner] - c.t0[owner])
        return self.start[k] + _arc_to(self.segs[k], t)

    def cubed_over(self, owner: NDArray[np.intp], lo: FloatArray, hi: FloatArray
                   ) -> FloatArray:
        """The cube of the most 3-D speed of the profile's samples from the one before
        ``[lo, hi]`` of each sub-piece to the one after (the speed flown between two samples
        is at most the larger of theirs)."""
        n = len(self.s)
        a = np.clip(np.searchsorted(self.s, self.distance(owner, lo), side="right") - 1, 0,
                    n - 1)
        b = np.maximum(a, np.clip(np.searchsorted(self.s, self.distance(owner, hi)), 0, n - 1))
        top = np.maximum.reduceat(np.r_[self.v3, 0.0], np.column_stack([a, b + 1]).ravel())
        return np.asarray(top[::2] ** 3)

    def cubed_at(self, owner: NDArray[np.intp], t: FloatArray) -> FloatArray:
        """The cube of the profile's 3-D speed at the parameters ``t`` ``(k, m)`` of each
        sub-piece's piece ``owner``."""
        s = self.distance(np.repeat(owner, t.shape[1]), t.ravel())
        return np.asarray(np.interp(s, self.s, self.v3).reshape(t.shape) ** 3)


def _join_gaps(ctrl: FloatArray) -> tuple[float, float, float]:
    """The largest gap in position (m), unit tangent and curvature vector (1/m) where one
    piece meets the next."""
    if len(ctrl) < 2:
        return 0.0, 0.0, 0.0
    ends = []
    for piece, t in ((ctrl[:-1], 1.0), (ctrl[1:], 0.0)):
        p, d1, d2 = (bernstein.evaluate(d, [t])[:, 0] for d in
                     (piece, *_derivatives(piece)[:2]))
        n = np.linalg.norm(d1, axis=1)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):  # a cusp: inf, so a gap
            ends.append((p, d1 / n, np.cross(np.cross(d1, d2), d1) / n**4))
    (p0, t0, k0), (p1, t1, k1) = ends
    return (float(np.linalg.norm(p1 - p0, axis=1).max()),
            float(np.linalg.norm(t1 - t0, axis=1).max()),
            float(np.linalg.norm(k1 - k0, axis=1).max()))


@dataclass(frozen=True)
class CurveCertificate3D:
    """:func:`certify_curve3d`'s verdict on a :class:`Curve3D`. ``clear``: proven free of
    everything, with the margin; ``collides``: a point of the curve found within a roof's
    margin and below its top plus the margin. The bounds hold over the whole curve (``K tau``'s
    where the curvature is above :data:`KTAU_FLAT`), computed in floating point as the 2-D
    certified check's are."""

    clear: bool
    collides: bool
    layer_failing: int
    layer_reasons: tuple[str, ...]
    roof_undecided: int
    first_hit_point: tuple[float, float, float] | None
    kappa_bound: float
    kappa_tau_bound: float
    climb_slope_bound: float
    descent_slope_bound: float
    jerk_across_bound: float
    """The bound of the jerk across the osculating plane (m/s^3), ``v^3 |K tau|`` with the most
    3-D speed of the route's speed profile over each piece (0 without ``j_max``)."""
    limits_undecided: int
    """Pieces whose bounds were still over a limit after :data:`LIMIT_LEVELS` halvings."""
    limit_broken: bool
    """A point of the curve breaks a limit (curvature, ``K tau`` or a slope)."""
    join_position_gap_m: float
    join_tangent_gap: float
    join_curvature_gap: float
    """The largest jump of the curvature vector (1/m) where two pieces meet: 0 (to rounding)
    wherever the horizontal route is curvature-continuous."""
    pieces: int
    limits: dict[str, float]
    tolerance_m: float

    @property
    def within_limits(self) -> bool:
        lim, tol = self.limits, 1.0 + LIMIT_RTOL
        return (not self.limit_broken and self.limits_undecided == 0
                and self.kappa_bound <= lim["kappa_max"] * tol
                and (self.kappa_tau_bound <= lim["kappa_tau_max"] * tol if "j_max" not in lim
                     else self.jerk_across_bound <= lim["j_max"] * tol)
                and self.climb_slope_bound <= lim["climb_slope"] * tol
                and self.descent_slope_bound <= lim["descent_slope"] * tol)

    @property
    def ok(self) -> bool:
        return self.clear and self.within_limits and self.join_position_gap_m <= 1e-9

    def to_dict(self) -> dict[str, Any]:
        """The ``route3d.curve.certificate`` entry (a bound that is not finite: ``None``)."""
        out: dict[str, Any] = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for k, x in out.items():
            if isinstance(x, float) and not math.isfinite(x):
                out[k] = None
        out["layer_reasons"] = list(self.layer_reasons)
        out["first_hit_point"] = None if self.first_hit_point is None \
            else list(self.first_hit_point)
        out["limits"] = dict(self.limits)
        return {"ok": self.ok, **out}


def _roof_proof(ctrl: FloatArray, roofs: Roofs, margin: float, tolerance: float
                ) -> tuple[bool, int, tuple[float, float, float] | None]:
    """(a collision found, pieces undecided, the first colliding point) against the lower
    roofs: the pieces' hulls, halved where they do not clear a roof."""
    import shapely

    q, undecided = ctrl, 0
    for _ in range(MAX_LEVELS):
        hulls = shapely.convex_hull(shapely.multipoints(q[..., :2]))
        bad = _hits(roofs, hulls, q[..., 2].min(axis=1), margin)
        if not bad.any():
            return False, undecided, None
        q = q[bad]
        ends = np.concatenate([q[:, 0], q[:, -1]])
        hit = _hits(roofs, shapely.points(ends[:, :2]), ends[:, 2], margin)
        if hit.any():
            x, y, z = ends[np.argmax(hit)]
            return True, undecided, (float(x), float(y), float(z))
        size = np.linalg.norm(q[:, :, None, :2] - q[:, None, :, :2], axis=-1).max(axis=(1, 2))
        small = size < tolerance
        undecided += int(small.sum())
        left, right = bernstein.split(q[~small])
        q = np.concatenate([left, right])
    return False, undecided + len(q), None


def certify_curve3d(scene: Any, curve: Curve3D, route: Route3D, limits: dict[str, float],
                    tolerance: float = 1e-3, flown: Any = None) -> CurveCertificate3D:
    """Prove ``curve`` (of ``route``, whose vertical legs it joins) on ``scene`` (its margin
    settled) free of every obstacle, roof and zone, and within ``limits``
    (:func:`~flypath.route3d.route_limits`: curvature, climb and descent, and with ``j_max``
    the jerk across the osculating plane flown with ``flown``, the route's speed profile,
    :func:`~flypath.route3d.flown_profile`, computed where not given; without ``j_max``,
    ``K tau`` within ``kappa_tau_max``), or say where the proof fails (module docstring).
    ``tolerance`` (m): pieces whose control points span less than that horizontally are not
    split further against a roof."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be a finite number > 0 (m), got {tolerance!r}")
    ctrl = np.asarray(curve.ctrl, dtype=float)
    margin = float(scene.safety_margin)
    top = float(ctrl[..., 2].max())
    reasons = _layer_check(scene, curve.horizontal(route.segments), top, math.inf, tolerance)
    roofs = Roofs.of_scene(scene, margin, below=top)
    first = _legs_hit(route, roofs, margin)
    collides, undecided = first is not None, 0
    if first is None:
        collides, undecided, first = _roof_proof(ctrl, roofs, margin, tolerance)
    j_max = limits.get("j_max")
    lim = np.array([limits["kappa_max"], limits["kappa_tau_max"] if j_max is None else math.inf,
                    limits["climb_slope"], limits["descent_slope"],
                    math.inf if j_max is None else j_max], dtype=float)
    speeds = None
    if j_max is not None and math.isfinite(j_max):
        if flown is None:
            try:
                flown = flown_profile(route, limits)
            except FlypathError:
                lim[4] = -1.0  # no speed profile for it: the limit cannot hold
        if flown is not None:
            speeds = _Flown.of(route, curve, flown)
    bounds, open_, broken = _limits_proof(ctrl, lim, speeds)
    gaps = _join_gaps(ctrl)
    return CurveCertificate3D(
        clear=not reasons and not collides and undecided == 0, collides=collides,
        layer_failing=len(reasons), layer_reasons=reasons, roof_undecided=undecided,
        first_hit_point=first, kappa_bound=float(bounds[0]), kappa_tau_bound=float(bounds[1]),
        climb_slope_bound=float(bounds[2]), descent_slope_bound=float(bounds[3]),
        jerk_across_bound=math.inf if lim[4] < 0 else float(bounds[4]),
        limits_undecided=open_, limit_broken=broken, join_position_gap_m=gaps[0],
        join_tangent_gap=gaps[1], join_curvature_gap=gaps[2], pieces=len(ctrl),
        limits=dict(limits), tolerance_m=tolerance)


def sample_curve3d(curve: Curve3D, samples: int = 64, route: Route3D | None = None,
                   flown: Any = None) -> tuple[FloatArray, FloatArray]:
    """Points ``(k * samples, 3)`` of the curve and, per point, its curvature, ``|K tau|``,
    climb and descent slope ``(k * samples, 4)``, from the pieces' exact derivatives; with
    ``route`` (the curve's) and ``flown`` (its speed profile), a fifth column: the jerk across
    the osculating plane, ``v^3 |K tau|`` (m/s^3)."""
    t = np.linspace(0.0, 1.0, samples)
    ctrl = np.asarray(curve.ctrl, dtype=float)
    pts = bernstein.evaluate(ctrl, t).reshape(-1, 3)
    values = _exact(ctrl, t)
    if route is not None and flown is not None:
        values = _with_jerk(values, _Flown.of(route, curve, flown), np.arange(len(ctrl)),
                            np.tile(t, (len(ctrl), 1)))
    return pts, values.reshape(-1, values.shape[-1])
