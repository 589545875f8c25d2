r"""Curvature-continuous corners made of cubic Béziers, and polylines smoothed with them.

Two corner primitives, both with **zero curvature at their ends**, so any chain of corners and
straight pieces along a polyline is G2 (position, heading and curvature continuous) exactly:

* :func:`single_corner` — one cubic ``(A, W, W, B)`` with both inner control points at the
  corner ``W``. Zero curvature at both ends because ``P1 = P2``. Cheap, one segment, but its
  peak curvature is high: ``kappa = f(gamma) / L`` with ``f(90°) = 3.77`` for equal legs ``L``.
* :func:`spiral_corner` — the pair of cubic Bézier spirals of Yang & Sukkarieh ("An analytical
  continuous-curvature path-smoothing algorithm", IEEE T-RO 26(3), 2010). With deflection
  ``gamma`` and half-angle ``beta = gamma / 2``, legs of length ``d`` from ``W``:

  .. math::
     c_2 = \tfrac25(\sqrt6 - 1),\ c_1 = (1 + c_2)(c_2 + 4) \approx 7.2351,\
     c_3 = \frac{c_2 + 4}{c_1 + 6},\ c_4 = \frac{(c_2 + 4)^2}{54 c_3},

     h = c_3 d,\ g = c_2 c_3 d,\ k = \frac{6 c_3 \cos\beta}{c_2 + 4} d,

  ``B0 = W - d t_in``, ``B1 = B0 + g t_in``, ``B2 = B1 + h t_in``, ``B3 = B2 + k u_d`` and
  mirrored ``E0 = W + d t_out``, ``E1 = E0 - g t_out``, ``E2 = E1 - h t_out``, ``E3 = B3``,
  with ``u_d`` the unit vector from ``B2`` to ``E2``. The published ``c1 = 7.2364`` is rounded;
  with the exact ``c1 = (1 + c2)(c2 + 4)``, ``B3`` is exactly the midpoint of ``B2 E2``, which is
  how we place it, so the two halves mirror each other about the bisector.
  The curvature rises from 0 at ``B0`` to its maximum
  :math:`\kappa = c_4 \sin\beta / (d \cos^2\beta)` at ``B3``,
  where the two halves meet with equal heading and curvature, and falls back to 0 at ``E0``.
  The curve lies inside the triangle ``B0, W, E0``. For a limit ``kappa_max`` the shortest legs
  are :func:`spiral_min_leg` ``= c_4 sin(beta) / (kappa_max cos^2 beta)`` (3.18 m for a 90°
  corner at 0.5 1/m, against 7.5 m for the single cubic).

Shapes: points ``(2,)``, polylines ``(n, 2)``; corners return ``(k, 4, 2)`` segments.
"""

from __future__ import annotations

import collections
import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath.geometry.bezier import bernstein_matrix, sharpness_on, straight

__all__ = [
    "C1", "C2", "C3", "C4",
    "deflection",
    "deflections",
    "spiral_min_leg",
    "prime_unit_sharpness",
    "forget_unit_sharpness",
    "unit_sharpness_table",
    "TABLE_TOP",
    "TABLE_STEP",
    "spiral_max_curvature",
    "spiral_max_sharpness",
    "TurnJerk",
    "SHARPNESS_MARGIN",
    "spiral_corner",
    "spiral_corners",
    "single_corner",
    "curved_start_fraction",
    "COLLINEAR_RAD",
    "LEG_MARGIN",
    "LEG_FLOOR_M",
    "MIN_PIECE_M",
]

C2 = 0.4 * (math.sqrt(6.0) - 1.0)
C1 = (1.0 + C2) * (C2 + 4.0)
"""7.23514...: the value that makes ``|E2 - B2| = 2k`` hold exactly (the apex legs of both
halves meet at the bisector), derived from ``k = (d - g - h) cos(beta)``; the paper prints the
rounded 7.2364, which leaves a curvature jump of about 4e-4 at every apex."""
C3 = (C2 + 4.0) / (C1 + 6.0)
C4 = (C2 + 4.0) ** 2 / (54.0 * C3)
COLLINEAR_RAD = 1e-9
"""Deflections below this are treated as straight (no corner)."""
LEG_MARGIN = 1.002
"""Spiral legs are made this much longer than :func:`spiral_min_leg`, for rounding."""
LEG_FLOOR_M = 0.5
"""Spiral legs are made at least this long where the legs have room: a tiny corner's control
points are so close together that floating-point rounding of the absolute coordinates shows as
curvature at its ends (1e-14 m / g^2), which would spoil the curvature continuity."""
MIN_PIECE_M = 0.05
"""Straight pieces left between corners are either absent or at least this long, for the same
reason."""

Float = NDArray[np.float64]


def _unit(v: Float) -> Float:
    n = float(np.hypot(v[0], v[1]))
    if n == 0.0:
        raise ValueError("zero-length leg")
    return v / n


def deflection(prev: ArrayLike, corner: ArrayLike, nxt: ArrayLike) -> float:
    """Turning angle ``gamma`` in ``[0, pi]`` at ``corner`` (0 = straight on)."""
    a = np.asarray(corner, float) - np.asarray(prev, float)
    b = np.asarray(nxt, float) - np.asarray(corner, float)
    return abs(math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1]))


def deflections(pts: ArrayLike) -> np.ndarray:
    """:func:`deflection` at every interior vertex of the polyline ``pts`` ``(n, 2)`` at once
    (``(n - 2,)``, equal up to rounding)."""
    p = np.asarray(pts, dtype=float)
    a, b = p[1:-1] - p[:-2], p[2:] - p[1:-1]
    # the same products as deflection's, so even a zero leg's signed zeros agree
    return np.abs(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
                             a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))


@dataclass(frozen=True)
class TurnJerk:
    r"""A vehicle's lateral-jerk limit, for sizing spiral corners.

    A curvature changing at :math:`\sigma = d\kappa/ds` flown at speed ``v`` is a lateral jerk
    :math:`v^3 \sigma`. A corner whose peak curvature is :math:`\kappa_p` is flown at most at
    :math:`v_p = \min(v_{max}, \sqrt{a_{lat} / \kappa_p})`; its spirals are made gentle enough
    for that speed, :math:`\sigma \le j_{max} / v_p^3` (:meth:`sigma_at`), where there is room.
    Where there is not, a corner may be sharper and flown slower (the speed profile slows down
    for the jerk), but never slower than ``v_min``: a vehicle that cannot hover needs
    :math:`\sigma \le j_{max} / v_{min}^3` everywhere (:meth:`sigma_floor`).
    """

    j_max: float
    a_lat_max: float
    v_max: float
    v_min: float = 0.0

    def sigma_at(self, kappa: float) -> float:
        """Curvature-rate limit (1/m²) of a corner peaking at ``kappa`` (1/m), flown as fast
        as that curvature allows (and never slower than ``v_min``)."""
        v = self.v_max if kappa <= 0 else min(self.v_max, math.sqrt(self.a_lat_max / kappa))
        return self.j_max / max(v, self.v_min) ** 3

    def sigma_floor(self) -> float:
        """The curvature rate no corner may exceed: ``j_max / v_min**3`` (``inf`` for a
        vehicle that can hover, which may slow down as much as a corner needs)."""
        cube = self.v_min**3
        return math.inf if cube <= 0 else self.j_max / cube


def spiral_min_leg(gamma: float, kappa_max: float, turn: TurnJerk | None = None, *,
                   speed: str = "full") -> float:
    """Shortest leg ``d`` (m) for which the spiral pair of a ``gamma`` corner stays within
    ``kappa_max`` and, with ``turn``, within its curvature rate (:func:`spiral_max_sharpness`:
    ``F(gamma) / d^2``) for the ``speed`` it is to be flown at:

    * ``"full"``: as fast as its own peak curvature ``G / d`` allows,
      ``F / d^2 <= turn.sigma_at(G / d)`` (solved in closed form);
    * ``"turn"``: at the speed of the tightest turn, ``turn.sigma_at(kappa_max)``;
    * ``"slowest"``: as slowly as the vehicle may fly, ``turn.sigma_floor()`` (no bound for a
      vehicle that can hover: the curvature limit alone).

    ``inf`` for a reversal (``gamma >= pi``)."""
    beta = 0.5 * gamma
    c = math.cos(beta)
    if c <= 1e-12:
        return math.inf
    g = C4 * math.sin(beta) / (c * c)  # peak curvature times d
    d = g / kappa_max
    if turn is None or gamma < COLLINEAR_RAD:
        return d
    f = _unit_sharpness(gamma)
    if speed == "slowest":
        return d if turn.v_min <= 0 else max(d, math.sqrt(f / turn.sigma_floor()))
    if speed == "turn":
        return max(d, math.sqrt(f / turn.sigma_at(kappa_max)))
    if speed != "full":
        raise ValueError(f"speed must be 'full', 'turn' or 'slowest', got {speed!r}")
    d_fast = g * turn.v_max**2 / turn.a_lat_max  # beyond it the corner is flown at v_max
    d_slow = (f * (turn.a_lat_max / g) ** 1.5 / turn.j_max) ** 2
    d = max(d, d_slow if d_slow <= d_fast else math.sqrt(f * turn.v_max**3 / turn.j_max))
    return max(d, math.sqrt(f * turn.v_min**3 / turn.j_max))  # never flown below v_min


def spiral_max_sharpness(gamma: float, d: float) -> float:
    r"""Largest rate of change of curvature :math:`|d\kappa/ds|` (1/m²) along the spiral pair
    of a ``gamma`` corner with legs ``d``: the pair scales with ``d``, so this is
    :math:`F(\gamma) / d^2`, :math:`F` the unit pair's. :math:`F` is measured on the unit pair
    (the largest of 257 samples of the first half, refined on 257 more around the largest, up
    to 3 rad, and of 4 097 and 2 049 more beyond, :data:`SAMPLES`; raised by 1 % —
    :data:`SHARPNESS_MARGIN` — for what lies between samples; checked against 200 000-sample
    brute force in the tests, up to 3.1 rad). Up to :data:`TABLE_TOP` it is read from a table
    of those measurements made once (:func:`unit_sharpness_table`, shipped with the package):
    the larger of the two grid angles about ``gamma``, which bounds it there
    (:func:`_from_table`); beyond, measured for each angle met."""
    return _unit_sharpness(gamma) / (d * d)


SHARPNESS_MARGIN = 1.01
"""Factor on the sampled peak curvature rate of the unit spiral pair (see above)."""


SAMPLES = ((3.0, 257, 257), (math.pi, 4097, 2049))
"""Per range of corner angles (up to, rad): the parameters of the first half of the unit spiral
pair :func:`_unit_sharpness_many` samples first, then how many more it samples between the
neighbours of the largest. Up to 3 rad the peak is broad (checked against 200 001 samples:
within 4e-7); towards a reversal it narrows to a fraction of a thousandth of the curve, and
is sampled as densely as before."""
TABLE_TOP = 3.0
"""Corner angles (rad) up to which ``F`` comes from the table (172 degrees; a sharper corner is
rare and its ``F`` climbs steeply towards a reversal: it is measured)."""
TABLE_STEP = TABLE_TOP / 12_000
"""The table's grid step (rad). The table holds ``G = F(gamma) / tan(gamma / 2)``, smooth and
near 12.6 at small angles (``F`` itself goes to 0 there), whose logarithm changes by at most
~21 per radian (near 3 rad): between two grid angles ``G`` is at most ~0.55 % below the
larger of the two, so the larger bounds it (up to the curvature of a smooth maximum between them,
~1e-8 relative, covered by :data:`TABLE_MARGIN`) and costs at most that much in leg length."""
TABLE_MARGIN = 1.0 + 1e-6
"""Factor on a table reading (see :data:`TABLE_STEP`)."""
TABLE_FILE = "unit_sharpness.npy"
"""The table, in ``flypath/data`` (:func:`unit_sharpness_table`, written by
``python benchmarks/unit_sharpness_table.py``; a test measures rows of it again)."""
_SHARPNESS_CACHE: collections.OrderedDict[float, float] = collections.OrderedDict()
_SHARPNESS_CACHE_SIZE = 1 << 12
"""The corner angles beyond :data:`TABLE_TOP` whose unit sharpness is kept (the last used)."""
_CHUNK = 256


def unit_sharpness_table(index: ArrayLike | None = None) -> Float:
    """The table of ``G = F / tan(gamma / 2)`` at the grid angles ``k TABLE_STEP``, ``k = 0 ..
    TABLE_TOP / TABLE_STEP`` (row 0: the limit at 0, measured at 1e-6 rad), measured now (as
    :func:`_unit_sharpness_many` measures ``F``; ~2.5 s for the whole table); with ``index``,
    those rows only."""
    n = round(TABLE_TOP / TABLE_STEP)
    k = np.arange(n + 1) if index is None else np.asarray(index, dtype=np.int64)
    g = np.where(k == 0, 1e-6, k * TABLE_STEP)
    return np.asarray(_unit_sharpness_many(g) / np.tan(0.5 * g))


@functools.cache
def _table() -> Float:
    """The shipped table (:data:`TABLE_FILE`), read once; measured here (~2.5 s) if it is
    missing or not of this grid (a table written for another step would read wrong rows)."""
    from importlib import resources

    res = resources.files("flypath") / "data" / TABLE_FILE
    rows = round(TABLE_TOP / TABLE_STEP) + 1
    try:
        with res.open("rb") as fh:
            table = np.load(fh)
    except FileNotFoundError:
        table = None
    if table is None or table.shape != (rows,) or not np.isfinite(table).all():
        table = unit_sharpness_table()
    table.setflags(write=False)
    return table


def _from_table(gamma: float) -> float:
    """``F(gamma)`` for ``COLLINEAR_RAD <= gamma <= TABLE_TOP``: ``tan(gamma / 2)`` times the
    larger ``G`` of the grid angles about ``gamma``, times :data:`TABLE_MARGIN`."""
    table = _table()
    k = min(int(gamma / TABLE_STEP), table.shape[0] - 2)
    return math.tan(0.5 * gamma) * max(float(table[k]), float(table[k + 1])) * TABLE_MARGIN


def _unit_sharpness(gamma: float) -> float:
    """``F(gamma)``: the largest curvature rate of the unit spiral pair (see
    :func:`spiral_max_sharpness`): 0 straight on, from the table up to :data:`TABLE_TOP`,
    measured beyond (kept for the angles met last)."""
    if gamma < COLLINEAR_RAD:
        return 0.0
    if gamma <= TABLE_TOP:
        return _from_table(gamma)
    f = _SHARPNESS_CACHE.get(gamma)
    if f is None:
        prime_unit_sharpness([gamma])
        f = _SHARPNESS_CACHE[gamma]
    else:
        _SHARPNESS_CACHE.move_to_end(gamma)
    return f


def forget_unit_sharpness() -> None:
    """Forget every angle measured beyond :data:`TABLE_TOP` (so that a timed query measures its
    own, as the first query of a process does)."""
    _SHARPNESS_CACHE.clear()


def prime_unit_sharpness(gammas: ArrayLike) -> None:
    """Measure ``F`` for every angle of ``gammas`` beyond :data:`TABLE_TOP` not measured yet,
    all at once (what a route's corners need before their legs are sized one by one); the
    others come from the table."""
    g = np.unique(np.asarray(gammas, dtype=float).reshape(-1))
    new = np.array([x for x in g[g > TABLE_TOP].tolist() if x not in _SHARPNESS_CACHE],
                   dtype=float)
    if not new.shape[0]:
        return
    for k in range(0, new.shape[0], _CHUNK):
        part = new[k: k + _CHUNK]
        for x, f in zip(part.tolist(), _unit_sharpness_many(part).tolist(), strict=True):
            _SHARPNESS_CACHE[x] = f
    while len(_SHARPNESS_CACHE) > _SHARPNESS_CACHE_SIZE:
        _SHARPNESS_CACHE.popitem(last=False)


def _unit_sharpness_many(gammas: Float) -> Float:
    """``F`` of each angle: the largest of the samples of the first half of the unit pair (the
    halves mirror each other; :data:`SAMPLES`), refined around the largest, times
    :data:`SHARPNESS_MARGIN`; 0 for a straight-on corner."""
    g = np.asarray(gammas, dtype=float)
    out = np.zeros(g.shape[0])
    low = COLLINEAR_RAD
    for high, coarse, fine in SAMPLES:
        on = np.flatnonzero((g >= low) & ((g <= high) if high < math.pi else (g >= low)))
        low = np.nextafter(high, math.inf)
        if on.shape[0]:
            out[on] = SHARPNESS_MARGIN * _sampled_max(g[on], coarse, fine)
    return out


def _sampled_max(g: Float, coarse: int, fine: int) -> Float:
    """The largest sampled curvature rate of the first half of the unit pair of each angle."""
    m = g.shape[0]
    nxt = np.column_stack([np.cos(g), np.sin(g)])
    half = spiral_corners(np.tile([-1.0, 0.0], (m, 1)), np.zeros((m, 2)), nxt, np.ones(m))[:, 0]
    t = np.linspace(0.0, 1.0, coarse)
    k = sharpness_on(half, tuple(bernstein_matrix(t, r) for r in (1, 2, 3)))  # (m, coarse)
    i = np.argmax(k, axis=1)
    near = np.linspace(t[np.maximum(i - 1, 0)], t[np.minimum(i + 1, t.shape[0] - 1)], fine,
                       axis=1)  # (m, fine): each angle's own parameters
    mats = tuple(bernstein_matrix(near.reshape(-1), r).reshape(m, fine, 4) for r in (1, 2, 3))
    return np.asarray(np.maximum(k[np.arange(m), i], sharpness_on(half, mats).max(axis=1)))


def spiral_max_curvature(gamma: float, d: float) -> float:
    """Peak curvature (1/m) of the spiral pair of a ``gamma`` corner with legs ``d``."""
    beta = 0.5 * gamma
    c = math.cos(beta)
    return math.inf if c <= 1e-12 else C4 * math.sin(beta) / (d * c * c)


def spiral_corner(prev: ArrayLike, corner: ArrayLike, nxt: ArrayLike, d: float) -> Float:
    """The Yang–Sukkarieh spiral pair ``(2, 4, 2)`` smoothing ``corner`` with legs ``d``.

    The first segment runs from ``corner - d t_in`` to the apex, the second from the apex to
    ``corner + d t_out``. A straight-on corner (deflection below :data:`COLLINEAR_RAD`) gives two
    straight cubics through ``corner``.
    """
    return spiral_corners(np.reshape(np.asarray(prev, float), (1, 2)),
                          np.reshape(np.asarray(corner, float), (1, 2)),
                          np.reshape(np.asarray(nxt, float), (1, 2)), np.array([float(d)]))[0]


def spiral_corners(prev: Float, corner: Float, nxt: Float, d: Float) -> Float:
    """:func:`spiral_corner` of many corners at once: ``prev``, ``corner``, ``nxt`` ``(m, 2)``,
    legs ``d`` ``(m,)``; returns ``(m, 2, 4, 2)``."""
    w = np.asarray(corner, float)
    v_in = w - np.asarray(prev, float)
    v_out = np.asarray(nxt, float) - w
    n_in = np.hypot(v_in[:, 0], v_in[:, 1])
    n_out = np.hypot(v_out[:, 0], v_out[:, 1])
    if not (np.all(n_in != 0.0) and np.all(n_out != 0.0)):
        raise ValueError("zero-length leg")
    t_in = v_in / n_in[:, None]
    t_out = v_out / n_out[:, None]
    dd = np.asarray(d, float)[:, None]
    b0 = w - dd * t_in
    e0 = w + dd * t_out
    gamma = np.abs(np.arctan2(t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0],
                              t_in[:, 0] * t_out[:, 0] + t_in[:, 1] * t_out[:, 1]))
    h = C3 * dd
    g = C2 * C3 * dd  # the published apex leg 6 C3 cos(gamma / 2) / (C2 + 4) d: see below
    b1 = b0 + g * t_in
    b2 = b1 + h * t_in
    e1 = e0 - g * t_out
    e2 = e1 - h * t_out
    # with the exact c1, B2 + k u_d is the midpoint of B2 E2; computing it as the midpoint
    # makes the halves mirror images to rounding (equal heading and curvature at the apex)
    b3 = 0.5 * (b2 + e2)
    out = np.stack([np.stack([b0, b1, b2, b3], axis=1), np.stack([b3, e2, e1, e0], axis=1)],
                   axis=1)
    on = gamma < COLLINEAR_RAD
    if on.any():
        out[on, 0] = straight(b0[on], w[on])
        out[on, 1] = straight(w[on], e0[on])
    return out


def single_corner(corner: ArrayLike, start: ArrayLike, end: ArrayLike) -> Float:
    """The one-cubic corner ``(start, corner, corner, end)`` ``(4, 2)``: zero curvature at both
    ends, heading ``corner - start`` at the start and ``end - corner`` at the end."""
    w = np.asarray(corner, float)
    return np.stack([np.asarray(start, float), w, w, np.asarray(end, float)])


def curved_start_fraction(leg: float, offset: float, kappa0: float) -> float:
    """Where ``P2`` goes on ``P1 P3`` for the cubic ``(P0, P1, P2, P3)`` to start with curvature
    ``kappa0`` (signed, 1/m): ``P2 = P1 + lam (P3 - P1)`` with ``lam`` returned.

    ``leg = |P1 - P0|`` and ``offset`` is the signed distance of ``P3`` from the line
    ``P0 P1`` (positive to the left). The curvature at ``t = 0`` is
    ``(2/3) (P1 - P0) x (P2 - P1) / leg^3 = (2/3) lam offset / leg^2``, so
    ``lam = 1.5 kappa0 leg^2 / offset``; with ``P1, P2, P3`` collinear the curvature at ``t = 1``
    is 0. NaN when ``offset`` is 0 (no such cubic); the curve needs ``0 < lam < 1``.

    >>> curved_start_fraction(2.0, 6.0, 0.5)
    0.5
    """
    if offset == 0.0:
        return math.nan
    return 1.5 * kappa0 * leg * leg / offset
