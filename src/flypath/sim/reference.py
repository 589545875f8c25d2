r"""A flight reference from a route and a speed profile: position and its first four time
derivatives at any time (what a differential-flatness controller such as RotorPy's SE3
controller consumes).

The reference is :math:`\mathbf{x}(t) = \mathbf{B}(u(s(t)))` at a fixed altitude, built in two
independent parts:

**Time law** :math:`s(t)` (:class:`TimeLaw`). The speed profile of :mod:`flypath.trajectory`
moves with constant acceleration :math:`a_i = (v_{i+1} - v_i) / \Delta t_i` between its samples
(its :math:`\Delta t = 2 \Delta s / (v_i + v_{i+1})` is exactly that), so :math:`\ddot s` is
piecewise constant and :math:`s(t)` only :math:`C^1`. It is smoothed by convolving the motion with
a compact polynomial kernel :math:`K(x) = c\,(1 - x^2/h^2)^4` on :math:`|x| \le h` (unit mass,
symmetric, :math:`C^3`):

.. math:: s^{(k)}(t) = \sum_i a_i \left[C_{3-k}(t - t_i) - C_{3-k}(t - t_{i+1})\right],

where :math:`C_1, C_2, C_3` are the first three antiderivatives of :math:`K` (zero left of
:math:`-h`) and :math:`C_0 = K`, :math:`C_{-1} = K'`; all of them are polynomials, so
:math:`s, \dot s, \ddot s, s^{(3)}, s^{(4)}` are exact and consistent. The smoothed acceleration
is a moving average of the profile's, so it keeps :math:`|\ddot s| \le a_{long,max}`, and the
speed stays :math:`\le v_{max}`. The motion is split into **legs** between the profile's stops
(the start, every polyline corner, the goal) and each leg is smoothed on its own; a leg then
starts :math:`h` earlier and ends :math:`h` later than in the profile, so the reference rests
exactly at each corner (every derivative zero there) and the flight is :math:`2h` longer per
leg. Each leg is stretched to end exactly at the corner's arc length (the profile stops at the
nearest of its samples, less than ``ds / 2`` away).

**Geometry** (:class:`ArcLengthCurve`). The arc length :math:`\varphi(u)` of a cubic segment has
:math:`\varphi' = g = |\mathbf{B}'|`; :math:`s = \varphi(u)` is inverted by Newton's method on a
Gauss-Legendre arc-length table. With :math:`q = \mathbf{B}' \cdot \mathbf{B}'`,
:math:`g' = q'/2g`, :math:`g'' = (q''/2 - g'^2)/g`, :math:`g''' = (q'''/2 - 3 g' g'')/g`, the
time derivatives of :math:`u` follow from differentiating :math:`s(t) = \varphi(u(t))`:

.. math::
    \dot s &= g \dot u, \qquad \ddot s = g \ddot u + g' \dot u^2, \qquad
    s^{(3)} = g u^{(3)} + 3 g' \dot u \ddot u + g'' \dot u^3, \\
    s^{(4)} &= g u^{(4)} + g' (4 \dot u u^{(3)} + 3 \ddot u^2) + 6 g'' \dot u^2 \ddot u
               + g''' \dot u^4,

and the position derivatives from Faà di Bruno's formula with the Bézier derivatives up to the
third (a cubic's fourth vanishes):

.. math::
    \dot{\mathbf{x}} &= \mathbf{B}' \dot u, \qquad
    \ddot{\mathbf{x}} = \mathbf{B}'' \dot u^2 + \mathbf{B}' \ddot u, \qquad
    \mathbf{x}^{(3)} = \mathbf{B}''' \dot u^3 + 3 \mathbf{B}'' \dot u \ddot u
                       + \mathbf{B}' u^{(3)}, \\
    \mathbf{x}^{(4)} &= 6 \mathbf{B}''' \dot u^2 \ddot u
                        + \mathbf{B}'' (3 \ddot u^2 + 4 \dot u u^{(3)}) + \mathbf{B}' u^{(4)}.

Jerk and snap are exact inside a segment; at a G2 joint the curvature's slope may jump, and with
it the jerk (the snap is then an impulse there, reported as the one-sided value). Yaw is held at
0 (a symmetric multirotor need not face its direction of travel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.polynomial import Polynomial
from numpy.polynomial import polynomial as P
from numpy.typing import ArrayLike, NDArray

from flypath.errors import OptionError
from flypath.trajectory import SpeedLimits, speed_profile

__all__ = ["ArcLengthCurve", "TimeLaw", "FlightReference", "flight_reference", "Profile"]

Float = NDArray[np.float64]
Profile = Literal["limits", "constant"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_CORNER_RAD = 1e-9  # heading jump that makes a joint a corner (as flypath.trajectory)


class ArcLengthCurve:
    """A chain of cubic Bézier segments ``(m, 4, 2)`` parametrised by arc length.

    Segments shorter than 1e-12 m are dropped. ``table`` is the number of arc-length table
    intervals per segment (Newton's method starts from it).
    """

    def __init__(self, segments: ArrayLike, *, table: int = 32) -> None:
        segs = np.asarray(segments, dtype=float)
        if segs.ndim != 3 or segs.shape[1:] != (4, 2) or segs.shape[0] == 0:
            raise ValueError(f"a route needs segments (m >= 1, 4, 2), got {segs.shape}")
        p0, p1, p2, p3 = (segs[:, k] for k in range(4))
        # power basis B(u) = c0 + c1 u + c2 u^2 + c3 u^3
        coef = np.stack([p0, 3 * (p1 - p0), 3 * (p2 - 2 * p1 + p0), p3 - 3 * p2 + 3 * p1 - p0],
                        axis=1)
        u = np.linspace(0.0, 1.0, table + 1)
        seg_idx = np.arange(segs.shape[0])[:, None]
        pieces = self._integral(coef, seg_idx, u[None, :-1], u[None, 1:])
        cum = np.concatenate([np.zeros((segs.shape[0], 1)), np.cumsum(pieces, axis=1)], axis=1)
        keep = cum[:, -1] > 1e-12
        if not keep.any():
            raise OptionError("route", "zero length", "the route has zero length: nothing to fly")
        self.segments = segs[keep]
        self._coef = coef[keep]
        self._u = u
        self._cum = cum[keep]
        lengths = self._cum[:, -1]
        self.segment_lengths: Float = lengths
        self.joints_s: Float = np.concatenate([[0.0], np.cumsum(lengths)])
        self.length = float(self.joints_s[-1])

    # -- polynomial pieces --------------------------------------------------------------------
    @staticmethod
    def _derivs(coef: Float, j: Any, u: Any) -> tuple[Float, Float, Float, Float]:
        c = coef[j]  # (..., 4, 2)
        uu = np.asarray(u, dtype=float)[..., None]
        b = c[..., 0, :] + uu * (c[..., 1, :] + uu * (c[..., 2, :] + uu * c[..., 3, :]))
        b1 = c[..., 1, :] + uu * (2 * c[..., 2, :] + 3 * uu * c[..., 3, :])
        b2 = 2 * c[..., 2, :] + 6 * uu * c[..., 3, :]
        b3 = 6 * c[..., 3, :] + 0 * uu
        return b, b1, b2, b3

    @classmethod
    def _integral(cls, coef: Float, j: Any, ua: Any, ub: Any) -> Float:
        """Arc length of segment ``j`` from ``ua`` to ``ub`` (8-point Gauss-Legendre)."""
        ua = np.asarray(ua, dtype=float)
        ub = np.asarray(ub, dtype=float)
        half = 0.5 * (ub - ua)
        mid = 0.5 * (ub + ua)
        nodes = mid[..., None] + half[..., None] * _GL_X  # (..., 8)
        jj = np.broadcast_to(np.asarray(j), np.broadcast(ua, ub, j).shape)[..., None]
        _, b1, _, _ = cls._derivs(coef, jj, nodes)
        return (np.hypot(b1[..., 0], b1[..., 1]) @ _GL_W) * half

    def locate(self, s: ArrayLike) -> tuple[NDArray[np.intp], Float]:
        """Segment index and Bézier parameter ``u`` at arc lengths ``s`` (clipped to the route)."""
        sv = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        j = np.clip(np.searchsorted(self.joints_s, sv, side="right") - 1, 0,
                    self._cum.shape[0] - 1)
        loc = sv - self.joints_s[j]
        rows = self._cum[j]  # (..., table + 1)
        k = np.clip((rows <= loc[..., None]).sum(axis=-1) - 1, 0, self._u.size - 2)
        s_k = np.take_along_axis(rows, k[..., None], axis=-1)[..., 0]
        s_k1 = np.take_along_axis(rows, k[..., None] + 1, axis=-1)[..., 0]
        u_k = self._u[k]
        du = self._u[1] - self._u[0]
        u = u_k + du * np.clip((loc - s_k) / np.maximum(s_k1 - s_k, 1e-300), 0.0, 1.0)
        for _ in range(6):  # Newton on phi(u) = loc; phi' = |B'(u)|
            f = s_k + self._integral(self._coef, j, u_k, u) - loc
            _, b1, _, _ = self._derivs(self._coef, j, u)
            g = np.hypot(b1[..., 0], b1[..., 1])
            step = np.where(g > 1e-12, f / np.maximum(g, 1e-12), 0.0)
            u = np.clip(u - step, 0.0, 1.0)
            if np.all(np.abs(step) < 1e-15):
                break
        return j, u

    def point(self, s: ArrayLike) -> Float:
        """Points ``(..., 2)`` at arc lengths ``s``."""
        j, u = self.locate(s)
        return self._derivs(self._coef, j, u)[0]

    def sample(self, spacing: float) -> Float:
        """Points every ``spacing`` metres of arc length, both ends included, ``(n, 2)``."""
        n = max(2, int(math.ceil(self.length / spacing)) + 1)
        return self.point(np.linspace(0.0, self.length, n))

    def corners(self) -> tuple[Float, Float]:
        """Polyline corners (joints where the heading jumps): their arc lengths and the signed
        turn there (rad, counter-clockwise positive)."""
        if self.segments.shape[0] < 2:
            return np.zeros(0), np.zeros(0)
        _, end_d, _, _ = self._derivs(self._coef, np.arange(self.segments.shape[0] - 1), 1.0)
        _, start_d, _, _ = self._derivs(self._coef, np.arange(1, self.segments.shape[0]), 0.0)
        cross = end_d[:, 0] * start_d[:, 1] - end_d[:, 1] * start_d[:, 0]
        turn = np.arctan2(cross, (end_d * start_d).sum(axis=1))
        keep = np.abs(turn) > _CORNER_RAD
        return self.joints_s[1:-1][keep], turn[keep]

    def corners_s(self) -> Float:
        """Arc lengths of the polyline corners."""
        return self.corners()[0]

    def derivatives(self, s: ArrayLike, s_dots: tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike]
                    ) -> tuple[Float, Float, Float, Float, Float]:
        """Position and its first four time derivatives ``(..., 2)`` for the time law
        ``s(t)`` given as its values ``s`` and derivatives ``(s', s'', s''', s'''')``."""
        j, u = self.locate(s)
        b, b1, b2, b3 = self._derivs(self._coef, j, u)
        s1, s2, s3, s4 = (np.asarray(v, dtype=float) for v in s_dots)
        q = (b1 * b1).sum(-1)
        q1 = 2 * (b1 * b2).sum(-1)
        q2 = 2 * ((b2 * b2).sum(-1) + (b1 * b3).sum(-1))
        q3 = 6 * (b2 * b3).sum(-1)
        g = np.sqrt(q)
        gi = np.where(g > 1e-12, 1.0 / np.maximum(g, 1e-12), 0.0)
        g1 = 0.5 * q1 * gi
        g2 = (0.5 * q2 - g1 * g1) * gi
        g3 = (0.5 * q3 - 3 * g1 * g2) * gi
        u1 = s1 * gi
        u2 = (s2 - g1 * u1**2) * gi
        u3 = (s3 - 3 * g1 * u1 * u2 - g2 * u1**3) * gi
        u4 = (s4 - g1 * (4 * u1 * u3 + 3 * u2**2) - 6 * g2 * u1**2 * u2 - g3 * u1**4) * gi
        u1, u2, u3, u4 = (a[..., None] for a in (u1, u2, u3, u4))
        x1 = b1 * u1
        x2 = b2 * u1**2 + b1 * u2
        x3 = b3 * u1**3 + 3 * b2 * u1 * u2 + b1 * u3
        x4 = 6 * b3 * u1**2 * u2 + b2 * (3 * u2**2 + 4 * u1 * u3) + b1 * u4
        return b, x1, x2, x3, x4


class _Kernel:
    """``K(x) = c (1 - x^2/h^2)^4`` on ``|x| <= h`` (unit mass) and its antiderivatives."""

    def __init__(self, h: float) -> None:
        self.h = h
        base = Polynomial([1.0, 0.0, -1.0 / (h * h)]) ** 4
        base = base / base.integ(lbnd=-h)(h)
        self.k = base
        self.dk = base.deriv()
        self.c1 = base.integ(lbnd=-h)
        self.c2 = self.c1.integ(lbnd=-h)
        self.c3 = self.c2.integ(lbnd=-h)
        self.c3_h = float(self.c3(h))
        self._coef = {3: self.c3.coef, 2: self.c2.coef, 1: self.c1.coef, 0: self.k.coef,
                      -1: self.dk.coef}

    def __call__(self, x: Float, order: int) -> Float:
        """``order`` 3, 2, 1: the antiderivatives; 0: ``K``; -1: ``K'``."""
        h = self.h
        inside = np.clip(x, -h, h)
        val = np.where(np.abs(x) <= h, P.polyval(inside, self._coef[order]), 0.0)
        right = x > h
        if order == 1:
            val = np.where(right, 1.0, val)
        elif order == 2:
            val = np.where(right, x, val)
        elif order == 3:
            d = x - h
            val = np.where(right, self.c3_h + h * d + 0.5 * d * d, val)
        return val


@dataclass(frozen=True, eq=False)
class _Leg:
    start: float  # reference time at which the leg's smoothed motion begins
    t_nodes: Float  # profile times relative to the leg's first sample
    accel: Float  # constant acceleration of each interval
    s0: float
    s1: float
    dv_cum: Float  # prefix sums of a_i dt_i (speed gained by the first i intervals)
    dvt_cum: Float  # prefix sums of a_i dt_i t_mid_i


class TimeLaw:
    """Smoothed time law ``s(t)`` of a speed profile (see the module docstring).

    Parameters
    ----------
    t, s, v : array_like
        Profile samples (time, arc length, speed), with constant acceleration between samples;
        the speed must be 0 at the first and the last sample (from and to a hover).
    stops : array_like, optional
        Exact arc lengths of the interior stops (where ``v == 0``), in order; each leg is
        stretched to begin and end exactly there. Default: the profile's own.
    smoothing_s : float
        Kernel half-width ``h`` (s). Every leg becomes ``2 h`` longer.
    """

    def __init__(self, t: ArrayLike, s: ArrayLike, v: ArrayLike, *,
                 stops: ArrayLike | None = None, smoothing_s: float = 0.5) -> None:
        tt, ss, vv = (np.asarray(a, dtype=float) for a in (t, s, v))
        if not (tt.ndim == 1 and tt.shape == ss.shape == vv.shape and tt.size >= 2):
            raise ValueError("t, s, v must be 1-D arrays of the same length >= 2")
        if not (math.isfinite(smoothing_s) and smoothing_s > 0):
            raise OptionError("smoothing_s", smoothing_s, "must be a finite number > 0 (s)")
        if vv[0] != 0.0 or vv[-1] != 0.0:
            raise OptionError("v_start/v_end", (float(vv[0]), float(vv[-1])),
                              "the simulated flight starts and ends in a hover (speed 0)")
        self.kernel = _Kernel(smoothing_s)
        h = smoothing_s
        cut = [0, *np.nonzero(vv[1:-1] == 0.0)[0] + 1, tt.size - 1]
        ends = ss[cut]
        if stops is not None:
            exact = np.asarray(stops, dtype=float)
            if exact.size == len(cut) - 2:
                ends = np.concatenate([[ss[0]], exact, [ss[-1]]])
        legs: list[_Leg] = []
        clock = 0.0
        for k in range(len(cut) - 1):
            a, b = cut[k], cut[k + 1]
            tk, sk, vk = tt[a:b + 1], ss[a:b + 1], vv[a:b + 1]
            span = sk[-1] - sk[0]
            f = (ends[k + 1] - ends[k]) / span if span > 0 else 1.0
            dt = np.diff(tk)
            acc = np.where(dt > 0, f * np.diff(vk) / np.where(dt > 0, dt, 1.0), 0.0)
            rel = tk - tk[0]
            dv = acc * np.diff(rel)
            legs.append(_Leg(start=clock, t_nodes=rel, accel=acc, s0=float(ends[k]),
                             s1=float(ends[k + 1]),
                             dv_cum=np.concatenate([[0.0], np.cumsum(dv)]),
                             dvt_cum=np.concatenate([[0.0], np.cumsum(dv * 0.5 * (rel[1:]
                                                                                  + rel[:-1]))])))
            clock += float(tk[-1] - tk[0]) + 2 * h
        self.legs = legs
        self.duration = clock
        self.length = float(ends[-1])
        self.smoothing_s = h

    def __call__(self, t: ArrayLike) -> tuple[Float, Float, Float, Float, Float]:
        """``s`` and its first four time derivatives at times ``t`` (any shape)."""
        tv = np.asarray(t, dtype=float)
        flat = tv.reshape(-1)
        out = np.zeros((5, flat.size))
        starts = np.array([leg.start for leg in self.legs])
        # before the first leg: leg 0 at rest; after the last: the last leg at rest
        which = np.clip(np.searchsorted(starts, flat, side="right") - 1, 0, len(self.legs) - 1)
        h = self.kernel.h
        for n, (tq, k) in enumerate(zip(flat, which, strict=True)):
            leg = self.legs[k]
            tau = tq - leg.start - h
            # intervals wholly behind the kernel window contribute in closed form (the motion
            # they carry is over), those ahead of it not at all; only the window is convolved
            lo = int(np.searchsorted(leg.t_nodes[1:], tau - h, side="right"))
            hi = max(lo, int(np.searchsorted(leg.t_nodes[:-1], tau + h, side="left")))
            out[0, n] = leg.s0 + tau * leg.dv_cum[lo] - leg.dvt_cum[lo]
            out[1, n] = leg.dv_cum[lo]
            if hi > lo:
                acc = leg.accel[lo:hi]
                x = tau - leg.t_nodes[lo:hi + 1]  # x[:-1]: interval starts, x[1:]: ends
                for r, order in enumerate((3, 2, 1, 0, -1)):
                    c = self.kernel(x, order)
                    out[r, n] += acc @ (c[:-1] - c[1:])
        shape = tv.shape
        s_val = np.clip(out[0], self.legs[0].s0, self.length)
        return (s_val.reshape(shape), out[1].reshape(shape), out[2].reshape(shape),
                out[3].reshape(shape), out[4].reshape(shape))


def _constant_profile(length: float, limits: SpeedLimits, ds: float = 0.05
                      ) -> tuple[Float, Float, Float]:
    """Cruise at ``v_max`` through everything (corners and curves included), accelerating from
    and braking to a hover at ``a_long_max``."""
    n = max(3, int(math.ceil(length / ds)) + 1)
    s = np.linspace(0.0, length, n)
    a2 = 2.0 * limits.a_long_max
    v = np.minimum(limits.v_max, np.sqrt(np.minimum(a2 * s, a2 * (length - s))))
    v[0] = v[-1] = 0.0
    t = np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s) / (v[:-1] + v[1:]))])
    return t, s, v


class FlightReference:
    """Route + time law at a fixed altitude: a RotorPy trajectory object (``update(t)``).

    Attributes: ``curve`` (:class:`ArcLengthCurve`), ``law`` (:class:`TimeLaw`), ``altitude``,
    ``duration`` (s), ``profile`` (``"limits"`` or ``"constant"``), ``limits``.
    """

    def __init__(self, curve: ArcLengthCurve, law: TimeLaw, *, altitude: float,
                 profile: Profile, limits: SpeedLimits, climb: Any = None) -> None:
        self.curve = curve
        self.law = law
        self.altitude = float(altitude)
        self.climb = climb
        """A 3-D route's altitude profile (:class:`flypath.route3d.Profile`: ``z(s)``, the
        altitude then follows it), or ``None`` (level at ``altitude``)."""
        self.profile = profile
        self.limits = limits
        self.duration = law.duration

    def derivatives(self, t: ArrayLike) -> tuple[Float, Float, Float, Float, Float]:
        """Position and its first four derivatives ``(..., 3)`` at times ``t``."""
        s, s1, s2, s3, s4 = self.law(t)
        xs = self.curve.derivatives(s, (s1, s2, s3, s4))
        if self.climb is None:
            zs = [np.full(s.shape, self.altitude)] + [np.zeros(s.shape)] * 4
        else:  # z(s(t)) and its time derivatives by the chain rule (Faa di Bruno)
            z0, z1, z2, z3, z4 = (self.climb.at(s, k) for k in range(5))
            zs = [z0, z1 * s1, z2 * s1**2 + z1 * s2,
                  z3 * s1**3 + 3 * z2 * s1 * s2 + z1 * s3,
                  z4 * s1**4 + 6 * z3 * s1**2 * s2 + z2 * (3 * s2**2 + 4 * s1 * s3) + z1 * s4]
        out = [np.concatenate([x, z.reshape(x.shape[:-1] + (1,))], axis=-1)
               for x, z in zip(xs, zs, strict=True)]
        return out[0], out[1], out[2], out[3], out[4]

    def update(self, t: float) -> dict[str, Any]:
        """RotorPy's flat outputs at time ``t`` (keys x, x_dot, x_ddot, x_dddot, x_ddddot, yaw,
        yaw_dot, yaw_ddot)."""
        tt = min(float(t), self.duration + 1.0) if math.isfinite(float(t)) else self.duration + 1
        x, x1, x2, x3, x4 = self.derivatives(np.array([tt]))
        return {"x": x[0], "x_dot": x1[0], "x_ddot": x2[0], "x_dddot": x3[0],
                "x_ddddot": x4[0], "yaw": 0.0, "yaw_dot": 0.0, "yaw_ddot": 0.0}


def flight_reference(segments: ArrayLike, limits: SpeedLimits | None = None, *,
                     altitude: float = 30.0, profile: Profile = "limits",
                     smoothing_s: float = 0.5, route3d: Any = None) -> FlightReference:
    """The flight reference of a route.

    ``profile="limits"``: :func:`flypath.trajectory.speed_profile` within ``limits`` (slows in
    turns, stops at polyline corners). ``profile="constant"``: ``v_max`` throughout, through
    corners and turns alike (only the take-off acceleration and the final braking at
    ``a_long_max``), to show what a polyline's corners do to a real aircraft.

    ``route3d`` (a :class:`flypath.route3d.Route3D` over ``segments``): the altitude follows
    its profile (``altitude`` is then its cruise altitude) and the speed profile keeps its
    climbs' ceiling and the jerk across its plane (:func:`flypath.route3d.flight_ceiling`);
    from and to a hover at the profile's ends (its vertical take-off and landing are not
    flown).
    """
    limits = limits or SpeedLimits()
    if not math.isfinite(altitude):
        raise OptionError("altitude", altitude, "must be a finite number (m)")
    curve = ArcLengthCurve(segments)
    if profile == "limits":
        if limits.v_start != 0.0 or limits.v_end != 0.0:
            raise OptionError("v_start/v_end", (limits.v_start, limits.v_end),
                              "the simulated flight starts and ends in a hover (speed 0)")
        ceiling = None
        if route3d is not None:
            from flypath.route3d import flight_ceiling

            ceiling = flight_ceiling(route3d, limits)
        tr = speed_profile(curve.segments, limits, ceiling=ceiling)
        scale = curve.length / float(tr.s[-1])
        law = TimeLaw(tr.t, tr.s * scale, tr.speed * scale, stops=curve.corners_s(),
                      smoothing_s=smoothing_s)
    elif profile == "constant":
        t, s, v = _constant_profile(curve.length, limits)
        law = TimeLaw(t, s, v, smoothing_s=smoothing_s)
    else:
        raise OptionError("profile", profile, "must be 'limits' or 'constant'")
    if route3d is not None:
        return FlightReference(curve, law, altitude=route3d.cruise_m, profile=profile,
                               limits=limits, climb=route3d.profile)
    return FlightReference(curve, law, altitude=altitude, profile=profile, limits=limits)
