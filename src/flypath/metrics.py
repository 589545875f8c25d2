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
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike

from flypath.geometry import bezier

__all__ = ["PathMetrics", "path_metrics", "CORNER_LEG_M", "HEADING_TOL_RAD"]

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
        ta = _end_tangent(a[:, ::-1]) * -1.0
        tb = _end_tangent(b)
        theta = _angle_between(ta, tb)
        hj = float(theta.max())
        corner = theta > HEADING_TOL_RAD
        k_corner = np.where(corner, 2.0 * np.sin(theta / 2.0) / CORNER_LEG_M, 0.0)
        kappa_corner = float(k_corner.max())
        turning += float(theta[corner].sum())
        ka = k_signed[:-1, -1]
        kb = k_signed[1:, 0]
        jump = np.where(corner, np.maximum(k_corner, np.abs(ka - kb)), np.abs(ka - kb))
        jump = np.where(np.isfinite(jump), jump, np.inf)
        kj = float(jump.max())
    return PathMetrics(
        length_m=length,
        kappa_max=max(kappa_inside, kappa_corner),
        smoothness_rad=turning,
        c1_jump=c1,
        c2_jump=c2,
        kappa_jump=kj,
        heading_jump_rad=hj,
    )
