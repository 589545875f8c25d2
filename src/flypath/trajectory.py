r"""From route to trajectory: a speed profile along a route and time-stamped samples.

Along the route the speed is limited by the cruise ceiling and by the lateral acceleration the
aircraft may pull in a turn (the paper's §4.6 check, :math:`a_{lat} = v^2 \kappa`):

.. math:: v(s) \le v_{lim}(s) = \min\left(v_{max}, \sqrt{a_{lat,max} / \kappa(s)}\right),

then a **forward pass** :math:`v_{i+1} \le \sqrt{v_i^2 + 2 a_{long,max} \Delta s}` (it cannot
speed up faster than the longitudinal limit) and a **backward pass**
:math:`v_i \le \sqrt{v_{i+1}^2 + 2 a_{long,max} \Delta s}` (it must be able to brake for what comes)
give the fastest profile within all three limits, starting and ending at the given speeds
(default: from and to a hover). Time follows from :math:`\Delta t = 2 \Delta s / (v_i + v_{i+1})`.
The samples carry position, velocity :math:`v \mathbf{t}`, acceleration
:math:`a_{long} \mathbf{t} + v^2 \kappa \mathbf{n}`, heading and signed curvature. A polyline
corner (a heading jump at a joint) can only be flown exactly by stopping there: the profile
comes to rest at every corner.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath._files import atomic_open
from flypath.errors import OptionError
from flypath.geometry import bezier

__all__ = ["SpeedLimits", "Trajectory", "speed_profile", "lateral_acceleration_at",
           "CSV_COLUMNS"]

Float = NDArray[np.float64]
CSV_COLUMNS = ("t", "s", "x", "y", "vx", "vy", "ax", "ay", "speed", "heading", "curvature",
               "a_lat", "a_long")


@dataclass(frozen=True)
class SpeedLimits:
    """Limits of the aircraft (SI units).

    Attributes
    ----------
    v_max : float
        Cruise ceiling (m/s).
    a_lat_max : float
        Largest lateral acceleration in turns (m/s²).
    a_long_max : float
        Largest longitudinal acceleration and deceleration (m/s²).
    v_start, v_end : float
        Speed at the start and at the goal (m/s); 0 = from and to a hover.
    """

    v_max: float = 10.0
    a_lat_max: float = 5.0
    a_long_max: float = 2.0
    v_start: float = 0.0
    v_end: float = 0.0

    def __post_init__(self) -> None:
        for name in ("v_max", "a_lat_max", "a_long_max"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise OptionError(name, v, "must be a finite number > 0")
        for name in ("v_start", "v_end"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and 0 <= v <= self.v_max):
                raise OptionError(name, v, f"must lie in [0, v_max = {self.v_max}]")


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Time-stamped samples ``(n,)`` / ``(n, 2)`` along a route."""

    t: Float
    s: Float
    position: Float
    velocity: Float
    acceleration: Float
    speed: Float
    heading: Float
    curvature: Float
    a_lat: Float
    a_long: Float
    limits: SpeedLimits

    @property
    def duration_s(self) -> float:
        return float(self.t[-1])

    def write_csv(self, path: str | os.PathLike[str]) -> None:
        """One row per sample, columns :data:`CSV_COLUMNS` (SI units, heading in rad)."""
        cols = np.column_stack([self.t, self.s, self.position, self.velocity, self.acceleration,
                                self.speed, self.heading, self.curvature, self.a_lat,
                                self.a_long])
        with atomic_open(path, newline="") as fh:
            w = csv.writer(fh)
            w.writerow(CSV_COLUMNS)
            w.writerows([[f"{v:.9g}" for v in row] for row in cols])


def _dense(segments: Float, per_segment: int) -> tuple[Float, Float, Float, Float]:
    """Arc length, points, unit tangents and signed curvature on a dense parameter grid."""
    t = np.linspace(0.0, 1.0, per_segment + 1)
    pts = bezier.evaluate(segments, t)
    d1 = bezier.derivative(segments, t, 1)
    kap = bezier.curvature(segments, t, signed=True)
    speed = np.hypot(d1[..., 0], d1[..., 1])
    ds = 0.5 * (speed[:, 1:] + speed[:, :-1]) * np.diff(t)
    # one grid for the whole chain: drop each segment's first point after the first segment
    s_seg = np.concatenate([np.zeros((segments.shape[0], 1)), np.cumsum(ds, axis=1)], axis=1)
    offsets = np.concatenate([[0.0], np.cumsum(s_seg[:, -1])[:-1]])
    s = (s_seg + offsets[:, None])
    keep = np.ones_like(s, dtype=bool)
    keep[1:, 0] = False
    with np.errstate(invalid="ignore", divide="ignore"):
        tan = d1 / speed[..., None]
    tan = np.where(np.isfinite(tan), tan, np.nan)
    s, pts, tan, kap = s[keep], pts[keep], tan[keep], kap[keep]
    # vanishing speed (a straight cubic with a double end point): borrow the neighbour's tangent
    bad = ~np.isfinite(tan).all(axis=1)
    if bad.any():
        idx = np.arange(len(s))
        good = idx[~bad]
        nearest = good[np.clip(np.searchsorted(good, idx[bad]), 0, len(good) - 1)]
        tan[bad] = tan[nearest]
        kap[bad] = 0.0
    kap = np.where(np.isfinite(kap), kap, 0.0)
    return s, pts, tan, kap


def speed_profile(segments: ArrayLike, limits: SpeedLimits | None = None, *,
                  ds: float = 0.05) -> Trajectory:
    """The fastest speed profile along a route within ``limits`` (see the module docstring),
    sampled every ``ds`` metres of arc length (and at the end)."""
    limits = limits or SpeedLimits()
    segs = np.asarray(segments, dtype=float)
    if segs.ndim != 3 or segs.shape[1:] != (4, 2) or segs.shape[0] == 0:
        raise ValueError(f"a route needs segments (m >= 1, 4, 2), got {segs.shape}")
    if not (math.isfinite(ds) and ds > 0):
        raise OptionError("ds", ds, "must be a finite number > 0 (m)")
    s_d, p_d, t_d, k_d = _dense(segs, 400)
    length = float(s_d[-1])
    n = max(2, int(math.ceil(length / ds)) + 1)
    s = np.linspace(0.0, length, n)
    pos = np.column_stack([np.interp(s, s_d, p_d[:, 0]), np.interp(s, s_d, p_d[:, 1])])
    ang = np.unwrap(np.arctan2(t_d[:, 1], t_d[:, 0]))
    heading = np.interp(s, s_d, ang)
    # the curvature limit over each interval: the largest |kappa| of the dense samples in it,
    # so that a narrow peak between two profile samples still caps the speed
    kap = np.interp(s, s_d, k_d)
    k_abs = np.abs(k_d)
    bins = np.clip(np.searchsorted(s, s_d, side="right") - 1, 0, n - 1)
    k_cap = np.zeros(n)
    np.maximum.at(k_cap, bins, k_abs)
    np.maximum.at(k_cap, np.clip(bins + 1, 0, n - 1), k_abs)
    with np.errstate(divide="ignore"):
        v_lim = np.minimum(limits.v_max, np.sqrt(limits.a_lat_max / k_cap))
    # a corner (heading jump at a joint) can only be flown exactly from a standstill
    for s_corner in _corner_positions(segs):
        v_lim[int(np.argmin(np.abs(s - s_corner)))] = 0.0
    v = v_lim.copy()
    v[0] = min(v[0], limits.v_start)
    v[-1] = min(v[-1], limits.v_end)
    step = np.diff(s)
    a2 = 2.0 * limits.a_long_max
    for i in range(n - 1):  # forward: accelerate no faster than a_long_max
        v[i + 1] = min(v[i + 1], math.sqrt(v[i] * v[i] + a2 * step[i]))
    for i in range(n - 2, -1, -1):  # backward: be able to brake for what comes
        v[i] = min(v[i], math.sqrt(v[i + 1] * v[i + 1] + a2 * step[i]))
    vs = v[:-1] + v[1:]
    if (vs <= 0).any():
        raise OptionError("v_start", limits.v_start, "the profile never moves")
    dt = 2.0 * step / vs
    t = np.concatenate([[0.0], np.cumsum(dt)])
    tangent = np.column_stack([np.cos(heading), np.sin(heading)])
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    # longitudinal acceleration from v dv/ds (central differences in s)
    a_long = np.gradient(0.5 * v * v, s)
    a_lat = v * v * kap
    vel = v[:, None] * tangent
    acc = a_long[:, None] * tangent + a_lat[:, None] * normal
    return Trajectory(t=t, s=s, position=pos, velocity=vel, acceleration=acc, speed=v,
                      heading=np.arctan2(np.sin(heading), np.cos(heading)), curvature=kap,
                      a_lat=a_lat, a_long=a_long, limits=limits)


def _corner_positions(segs: Float) -> list[float]:
    """Arc lengths of the joints where the heading jumps (polyline corners)."""
    if segs.shape[0] < 2:
        return []
    a = segs[:-1, 3] - segs[:-1, 2]
    b = segs[1:, 1] - segs[1:, 0]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    ang = np.abs(np.arctan2(cross, (a * b).sum(axis=1)))
    ends = np.cumsum(bezier.arc_length(segs))[:-1]
    return [float(e) for e, g in zip(ends, ang, strict=True) if g > 1e-9]


def lateral_acceleration_at(segments: ArrayLike, speed: float, samples: int = 1000) -> float:
    r"""The paper's flyability check (§4.6): the largest :math:`a_{lat} = v^2 \kappa` (m/s²)
    along the route flown at constant ``speed`` (curvature on ``samples`` points per segment;
    polyline corners, where the curvature is unbounded, give ``inf``)."""
    segs = np.asarray(segments, dtype=float)
    if _corner_positions(segs):
        return math.inf
    k = bezier.curvature(segs, np.linspace(0.0, 1.0, samples + 1))
    worst = float(np.max(k)) if k.size else 0.0
    return speed * speed * worst
