r"""Path metrics (``docs/formats.md``), one definition for every planner and table.

A path is a chain of cubic segments ``(m, 4, 2)``; polyline planners write straight cubics.

* ``length_m``: :math:`\sum_i \int_0^1 |B_i'(t)|\,dt` (Gauss-Legendre, :func:`bezier.arc_length`).
* ``kappa_max``: the larger of (a) the curvature at dense samples inside every segment and
  (b) the **corner estimate** at every joint where the heading jumps. A corner of turning angle
  :math:`\theta` is given the Menger curvature of the three points at the joint and
  :data:`CORNER_LEG_M` (0.5 m) back and ahead along the two legs,
  :math:`\kappa_c = 2\sin(\theta/2) / h`; a 90° corner reads 2.83 1/m, a reversal 4 1/m.
  Joints that keep the heading read 0 here, so curve planners are not penalised.
* ``smoothness_rad``: total turning :math:`\int |\kappa|\,ds` (trapezoid on the dense samples)
  plus the turning angle :math:`\theta` of every corner.
* ``c1_jump``, ``c2_jump``: the largest :math:`|B_i'(1) - B_{i+1}'(0)|` and
  :math:`|B_i''(1) - B_{i+1}''(0)|` over the joints (parametric, m and m per unit t²).
* ``kappa_jump``: the largest jump of signed curvature at a joint (1/m); a corner counts as the
  jump to its corner estimate.
* ``heading_jump_rad``: the largest turning angle at a joint (0 for G1 paths).
* ``sharpness_max``: the largest rate of change of curvature along the arc,
  :math:`|d\kappa/ds|` (1/m², dense samples, :func:`bezier.sharpness`); ``inf`` where the
  curvature jumps at a joint (:func:`g2_excess` above 0), since a vehicle flying it at speed
  ``v`` needs a lateral jerk of :math:`v^3 |d\kappa/ds|`.

Double precision bounds how continuous stored control points can be: the curvature at a
segment's end is computed from legs of a few millimetres at coordinates of hundreds of metres
(or millions, in projected map coordinates), so it carries a rounding error of order
:math:`\varepsilon |P| / |P_1 - P_0|^2`. :func:`joint_resolution` gives that bound per joint
and :func:`g2_excess` the largest jump beyond ``max(tol, resolution)``: the measure of a G2
break used by the tests and benchmarks.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike

from flypath.geometry import bezier

__all__ = ["PathMetrics", "path_metrics", "joint_resolution", "g2_excess", "CORNER_LEG_M",
           "HEADING_TOL_RAD"]

CORNER_LEG_M = 0.5
"""Leg length (m) of the discrete corner-curvature estimate."""
HEADING_TOL_RAD = 1e-9
"""Joints turning by less than this are treated as tangent-continuous."""


@dataclass(frozen=True)
class PathMetrics:
    length_m: float
    kappa_max: float
    smoothness_rad: float
    c1_jump: float
    c2_jump: float
    kappa_jump: float
    heading_jump_rad: float
    sharpness_max: float = 0.0

    def to_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


def _angle_between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    cross = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    dot = (u * v).sum(axis=-1)
    return np.abs(np.arctan2(cross, dot))


def _end_tangent(segs: np.ndarray) -> np.ndarray:
    """Direction of travel at ``t = 0``: the first non-zero leg ``P1-P0``, ``P2-P0``, ``P3-P0``
    (the limit of ``B'(t)/|B'(t)|`` as ``t -> 0`` when the leading legs vanish)."""
    out = segs[:, 3] - segs[:, 0]
    for k in (2, 1):
        leg = segs[:, k] - segs[:, 0]
        nonzero = np.hypot(leg[:, 0], leg[:, 1]) > 0
        out = np.where(nonzero[:, None], leg, out)
    return out


def _joints(segs: np.ndarray, ka: np.ndarray, kb: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per joint: the turning angle, the corner estimate (0 where the heading holds) and the
    curvature jump, from the signed curvatures ``ka`` ending and ``kb`` starting there."""
    theta = _angle_between(_end_tangent(segs[:-1, ::-1]) * -1.0, _end_tangent(segs[1:]))
    corner = theta > HEADING_TOL_RAD
    k_corner = np.where(corner, 2.0 * np.sin(theta / 2.0) / CORNER_LEG_M, 0.0)
    jump = np.where(corner, np.maximum(k_corner, np.abs(ka - kb)), np.abs(ka - kb))
    return theta, k_corner, np.where(np.isfinite(jump), jump, np.inf)


def _end_resolution(segs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rounding bounds of the heading (rad) and curvature (1/m) at ``t = 0`` of each segment.

    With every control point off by up to ``d = eps * |P|`` per coordinate, each leg is off by
    ``2 sqrt(2) d``; curvature ``(2/3) |d1 x d2| / |d1|^3`` then moves by at most
    ``(2/3) e (|d1| + |d2|) / |d1|^3 + 3 kappa e / |d1|`` with ``e = 2 sqrt(2) d`` (first
    order), and the heading by ``e / |d1|``. A vanishing first leg gives no bound (0)."""
    d1 = segs[:, 1] - segs[:, 0]
    d2 = segs[:, 2] - segs[:, 1]
    n1, n2 = np.hypot(*d1.T), np.hypot(*d2.T)
    e = 2.0 * math.sqrt(2.0) * np.finfo(float).eps * np.abs(segs[:, :3]).max(axis=(1, 2))
    safe = np.where(n1 > 0, n1, 1.0)
    kappa = (2.0 / 3.0) * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / safe**3
    k_res = (2.0 / 3.0) * e * (n1 + n2) / safe**3 + 3.0 * kappa * e / safe
    return np.where(n1 > 0, e / safe, 0.0), np.where(n1 > 0, k_res, 0.0)


def joint_resolution(segments: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Per joint of a chain ``(m, 4, 2)``, how finely double precision resolves the heading
    (rad) and curvature (1/m) jump there: the sum of both ends' rounding bounds (see the module
    docstring). Two arrays of ``m - 1``; a millimetre leg at 200 m reads about 1e-9 1/m.

    >>> seg = bezier.straight([[0.0, 0.0]], [[3.0, 0.0]])
    >>> [float(r[0]) < 1e-12 for r in joint_resolution(np.concatenate([seg, seg + 3.0]))]
    [True, True]
    """
    segs = np.asarray(segments, dtype=float)
    h0, k0 = _end_resolution(segs[1:])
    h1, k1 = _end_resolution(segs[:-1, ::-1])
    return h0 + h1, k0 + k1


def g2_excess(segments: ArrayLike, tol: float = 1e-9) -> float:
    """The largest heading (rad) or curvature (1/m) jump at a joint beyond ``max(tol, the
    joint's rounding bound)``: 0 for a chain that is G2 as far as its stored control points can
    say, positive at a real break."""
    segs = np.asarray(segments, dtype=float)
    if segs.shape[0] < 2:
        return 0.0
    ends = np.array([0.0, 1.0])
    k = bezier.curvature(segs, ends, signed=True)
    theta, _, jump = _joints(segs, k[:-1, 1], k[1:, 0])
    h_res, k_res = joint_resolution(segs)
    excess = np.maximum(theta - np.maximum(tol, h_res), jump - np.maximum(tol, k_res))
    return float(max(0.0, excess.max()))


def path_metrics(segments: ArrayLike, samples: int = 1000) -> PathMetrics:
    """Metrics of a chain of cubic segments ``(m, 4, 2)``; see the module docstring.

    Examples
    --------
    >>> m = path_metrics(bezier.straight([[0, 0], [3, 0]], [[3, 0], [3, 4]]))
    >>> round(m.length_m, 9), round(m.heading_jump_rad, 6)
    (7.0, 1.570796)
    """
    segs = np.asarray(segments, dtype=float)
    if segs.ndim != 3 or segs.shape[1:] != (4, 2) or segs.shape[0] == 0:
        raise ValueError(f"expected a non-empty chain of segments (m, 4, 2), got {segs.shape}")
    t = np.linspace(0.0, 1.0, samples + 1)
    length = float(bezier.arc_length(segs).sum())

    d1 = bezier.derivative(segs, t, 1)
    speed = np.hypot(d1[..., 0], d1[..., 1])
    k_signed = bezier.curvature(segs, t, signed=True)
    k_abs = np.abs(k_signed)
    # cusps (zero speed) have infinite curvature but contribute nothing to the arc integral
    finite = np.isfinite(k_abs)
    integrand = np.where(finite, k_abs * speed, 0.0)
    turning = float(np.trapezoid(integrand, t, axis=-1).sum())
    kappa_inside = float(k_abs.max())
    sharp = float(bezier.sharpness(segs, t).max())

    c1 = c2 = kj = hj = 0.0
    kappa_corner = 0.0
    if segs.shape[0] > 1:
        a, b = segs[:-1], segs[1:]
        da = 3.0 * (a[:, 3] - a[:, 2])
        db = 3.0 * (b[:, 1] - b[:, 0])
        dda = 6.0 * (a[:, 3] - 2.0 * a[:, 2] + a[:, 1])
        ddb = 6.0 * (b[:, 2] - 2.0 * b[:, 1] + b[:, 0])
        c1 = float(np.max(np.hypot(*(da - db).T)))
        c2 = float(np.max(np.hypot(*(dda - ddb).T)))
        theta, k_corner, jump = _joints(segs, k_signed[:-1, -1], k_signed[1:, 0])
        hj = float(theta.max())
        kappa_corner = float(k_corner.max())
        turning += float(theta[theta > HEADING_TOL_RAD].sum())
        kj = float(jump.max())
    return PathMetrics(
        length_m=length,
        kappa_max=max(kappa_inside, kappa_corner),
        smoothness_rad=turning,
        c1_jump=c1,
        c2_jump=c2,
        kappa_jump=kj,
        heading_jump_rad=hj,
        sharpness_max=math.inf if g2_excess(segs) > 0 else sharp,
    )
