r"""The flight check of an aircraft that cannot hover: a coordinated-turn model.

RotorPy flies multirotors only. A fixed-wing is flown here in a **point-mass model of
coordinated turns**, the model fixed-wing guidance laws are designed on (and what PX4's and
ArduPilot's fixed-wing position controllers command: a bank angle and an airspeed). It is not a
six-degree-of-freedom aircraft: no pitch, altitude, sideslip or engine dynamics.

The aircraft
    Position ``p``, heading ``psi`` of its air velocity, airspeed ``V`` and bank ``phi``:
    ``p' = V (cos psi, sin psi) + w(t)`` (the horizontal wind), ``psi' = g tan(phi) / V``
    (a coordinated turn; it arrives at the route's start on it, crabbed into the wind), ``phi``
    follows its command as a first-order lag of
    :data:`BANK_TAU_S` at most :data:`ROLL_RATE_DEG_S` fast, and ``V' `` is the commanded
    acceleration within ``a_long_max``, ``V`` within ``[v_min, v_max]`` (it never stalls: the
    airspeed loop holds it above ``v_min``). The bank command is clipped to the vehicle's
    ``tilt_max_deg``: a command beyond it is the **bank saturation** the check fails.

The guidance (path following, not a clock)
    A fixed-wing cannot wait for a reference that runs ahead (in a head wind its ground speed
    falls below the profile's): it follows the *path*. Each step the aircraft's position is
    projected on the route (sampled every :data:`TRACK_STEP_M`; ``s``, the cross-track error
    ``e`` signed to the left, the path's tangent and curvature there). The lateral acceleration
    asked for is the path's ``v_g^2 kappa(s + v_g tau)``, the curvature previewed by the bank's
    lag ``tau`` (:data:`BANK_TAU_S`: without it the bank comes a lag late at every spiral and
    its error costs about 5° of correction), plus ``-kp e - kd e' - ki integral(e)``
    (:data:`GAINS`), and along the path ``ka`` times the difference between the jerk-limited
    profile's ``v(s)`` and the ground speed. That ground acceleration is made of what the
    aircraft has: along the air velocity the airspeed's change (within ``a_long_max`` and the
    airspeed's bounds), across it the bank (``atan(a / g)``), which is sized so that the
    path-normal part is what the cross-track loop asked for (crabbed, the air velocity's axes
    are not the path's normal and tangent: cross-track first, the speed takes what is left).

The flight is measured as a multirotor's (:class:`~flypath.sim.SimResult`): cross-track error to
the route (the distance to the aircraft's projection on it), clearance to the obstacles, bank
as the tilt (``tilt_deg``), the bank command over its limit as ``rotor_cmd`` /
``cmd_max_ratio``, the share of steps with the command beyond it as ``saturation_share``
(status ``bank_saturation``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath.checking.checks import clearance
from flypath.errors import OptionError
from flypath.sim.reference import ArcLengthCurve
from flypath.sim.rotorpy_check import RATE_RANGE_HZ, SimResult, Wind
from flypath.trajectory import SpeedLimits, speed_profile
from flypath.vehicle import Vehicle
from flypath.world.obstacles import World

__all__ = ["BANK_TAU_S", "ROLL_RATE_DEG_S", "GAINS", "FIXED_WING_GOAL_TOLERANCE_M",
           "FIXED_WING_CROSS_TRACK_TOLERANCE_M", "cross_track_tolerance",
           "simulate_fixed_wing"]

Float = NDArray[np.float64]
G = 9.81
BANK_TAU_S = 0.3
"""Time constant (s) of the bank's response to its command (the attitude loop)."""
ROLL_RATE_DEG_S = 60.0
"""Largest roll rate (deg/s): the preset's jerk limit of 10 m/s^3 is ``g`` times about 1 rad/s."""
GAINS = {"kp": 0.5, "kd": 1.2, "ki": 0.02, "ka": 1.0}
"""Cross-track PD and integral (1/s^2, 1/s, 1/s^3) and the speed loop (1/s): a cross-track loop
of about 0.7 rad/s damped 0.85, well below the bank's 3.3 rad/s."""
INTEGRAL_CAP_MPS2 = 1.0
"""The integral's largest lateral acceleration (m/s^2): anti-windup."""
TRACK_STEP_M = 0.05
"""Spacing (m) of the samples of the route the guidance projects on."""
FIXED_WING_GOAL_TOLERANCE_M = 5.0
"""How near the goal a fixed-wing's simulated flight must end to count as arrived (m): it
cannot stop, and arrives at its minimum airspeed, crabbed into any wind."""
FIXED_WING_CROSS_TRACK_TOLERANCE_M = 1.0
"""The cross-track tolerance of a fixed-wing's flight check (m) when the vehicle keeps no
clearance of its own: its turns are tens of metres wide and its tracking is in metres, not
centimetres. A vehicle with a ``clearance_m`` is checked against that instead
(:func:`cross_track_tolerance`)."""


def cross_track_tolerance(vehicle: Vehicle) -> float:
    """The default cross-track tolerance of ``vehicle``'s flight in this model (m): its
    ``clearance_m``, the room its routes keep for its tracking (so a flight within it touches
    nothing the route cleared), else :data:`FIXED_WING_CROSS_TRACK_TOLERANCE_M`."""
    return vehicle.clearance_m if vehicle.clearance_m > 0 else \
        FIXED_WING_CROSS_TRACK_TOLERANCE_M
LOST_M = 50.0
"""A flight this far off the route has lost it (status ``lost_control``)."""


class _Track:
    """The route sampled every :data:`TRACK_STEP_M` of arc length (points, unit tangents and
    signed curvature, computed once), and the projection of a position on it near the last
    one: the nearest sample in a window around it, refined on the chords to its neighbours."""

    def __init__(self, curve: ArcLengthCurve) -> None:
        n = max(2, int(math.ceil(curve.length / TRACK_STEP_M)) + 1)
        self.s = np.linspace(0.0, curve.length, n)
        one, zero = np.ones(n), np.zeros(n)
        x, d1, d2, _, _ = curve.derivatives(self.s, (one, zero, zero, zero))
        self.x = x
        self.t = d1 / np.maximum(np.hypot(d1[:, 0], d1[:, 1]), 1e-12)[:, None]
        self.kappa = self.t[:, 0] * d2[:, 1] - self.t[:, 1] * d2[:, 0]
        self.i = 0

    def project(self, p: Float) -> tuple[float, Float, Float, float]:
        """Arc length, point, unit tangent and signed curvature of the route nearest ``p``."""
        n = self.s.shape[0]
        lo, hi = max(self.i - 40, 0), min(self.i + 400, n)
        d = self.x[lo:hi] - p
        i = lo + int(np.argmin(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]))
        self.i = i
        best = (math.inf, i, 0.0)
        for j in (i - 1, i):  # the chords on either side of the nearest sample
            if 0 <= j < n - 1:
                chord = self.x[j + 1] - self.x[j]
                f = min(max(float((p - self.x[j]) @ chord) / max(float(chord @ chord), 1e-24),
                            0.0), 1.0)
                gap = float(np.hypot(*(self.x[j] + f * chord - p)))
                if gap < best[0]:
                    best = (gap, j, f)
        _, j, f = best
        if j >= n - 1:
            j, f = n - 2, 1.0
        x = self.x[j] + f * (self.x[j + 1] - self.x[j])
        t = self.t[j] + f * (self.t[j + 1] - self.t[j])
        k = float(self.kappa[j] + f * (self.kappa[j + 1] - self.kappa[j]))
        s = float(self.s[j] + f * (self.s[j + 1] - self.s[j]))
        return s, x, t / max(float(np.hypot(*t)), 1e-12), k

    def kappa_at(self, s: float) -> float:
        """Signed curvature at arc length ``s`` (clamped to the route)."""
        return float(np.interp(s, self.s, self.kappa))


def _crab(tangent: Float, v_air: float, w: Float) -> float:
    """The air heading (rad) whose ground velocity with the wind ``w`` runs along ``tangent``:
    the aircraft arrives at the route's start established on it, crabbed into the wind."""
    nrm = np.array([-tangent[1], tangent[0]])
    across = -float(w @ nrm) / v_air  # the air velocity's share across the path
    if abs(across) >= 1.0:
        raise OptionError("wind", float(np.hypot(*w)), f"blows across the route faster than the "
                                                       f"airspeed {v_air:g} m/s")
    h = math.atan2(tangent[1], tangent[0])
    return h + math.asin(across)


def simulate_fixed_wing(segments: ArrayLike, world: World | None = None, *, vehicle: Vehicle,
                        limits: SpeedLimits | None = None, altitude: float = 30.0,
                        rate_hz: float = 100.0, wind: Wind | None = None,
                        goal_tolerance_m: float = FIXED_WING_GOAL_TOLERANCE_M,
                        cross_track_tolerance_m: float | None = None) -> SimResult:
    """Fly ``segments`` ``(m, 4, 2)`` with the fixed-wing ``vehicle`` in the coordinated-turn
    model (module docstring) and measure it; ``limits``: the speed profile's (default the
    vehicle's, ``SpeedLimits.for_vehicle``). The flight ends where the aircraft passes the end
    of the route; ``goal_tolerance_m`` (default 5 m) is how near the goal that must be;
    ``cross_track_tolerance_m`` defaults to :func:`cross_track_tolerance`."""
    if vehicle.can_hover:
        raise OptionError("vehicle", vehicle.name, "flies in RotorPy (simulate_route): this "
                                                   "model is for aircraft that cannot hover")
    if not (math.isfinite(rate_hz) and RATE_RANGE_HZ[0] <= rate_hz <= RATE_RANGE_HZ[1]):
        raise OptionError("rate_hz", rate_hz, f"must lie in [{RATE_RANGE_HZ[0]:g}, "
                                              f"{RATE_RANGE_HZ[1]:g}] Hz")
    limits = limits or SpeedLimits.for_vehicle(vehicle)
    if cross_track_tolerance_m is None:
        cross_track_tolerance_m = cross_track_tolerance(vehicle)
    curve = ArcLengthCurve(segments)
    prof = speed_profile(curve.segments, limits)
    s_prof = prof.s * (curve.length / float(prof.s[-1]))
    dt = 1.0 / rate_hz
    steps = int(math.ceil((float(prof.t[-1]) * 3.0 + 30.0) / dt))
    phi_max = math.radians(vehicle.tilt_max_deg)
    track = _Track(curve)
    x0, t0 = track.x[0], track.t[0]
    v_air, phi, s, integral = float(prof.speed[0]), 0.0, 0.0, 0.0
    p, psi = x0.copy(), _crab(t0, v_air, np.zeros(2) if wind is None else wind.update(0.0)[:2])
    rows: list[tuple[float, ...]] = []
    status = "TIMEOUT"
    for k in range(steps):
        t = k * dt
        w = np.zeros(2) if wind is None else wind.update(t)[:2]
        vg = v_air * np.array([math.cos(psi), math.sin(psi)]) + w
        s, x, tan, kappa = track.project(p)
        nrm = np.array([-tan[1], tan[0]])
        e, e_dot, along = float((p - x) @ nrm), float(vg @ nrm), float(vg @ tan)
        integral = min(max(integral + e * dt, -INTEGRAL_CAP_MPS2 / GAINS["ki"]),
                       INTEGRAL_CAP_MPS2 / GAINS["ki"])
        # the feed-forward previews the curvature by the bank's lag, as a look-ahead does
        kappa_ff = track.kappa_at(s + max(along, 0.0) * BANK_TAU_S)
        a_lat = along * along * kappa_ff - GAINS["kp"] * e - GAINS["kd"] * e_dot \
            - GAINS["ki"] * integral
        a_long = GAINS["ka"] * (float(np.interp(s, s_prof, prof.speed)) - along)
        # the ground acceleration wanted, made of what the aircraft has: the bank turns its
        # air velocity (across it), the airspeed changes along it (crabbed, these are not the
        # path's normal and tangent)
        u_air = np.array([math.cos(psi), math.sin(psi)])
        n_air = np.array([-u_air[1], u_air[0]])
        want_acc = a_lat * nrm + a_long * tan
        # along the air velocity the airspeed can change only so fast and within its bounds;
        # the bank makes up the rest of the path-normal acceleration (cross-track first)
        lo = max(-limits.a_long_max, (vehicle.v_min - v_air) / dt)
        hi = min(limits.a_long_max, (vehicle.v_max - v_air) / dt)
        accel = min(max(float(want_acc @ u_air), lo), hi)
        facing = float(n_air @ nrm)  # the cosine of the crab: > 0 unless flying off the path
        across = (a_lat - accel * float(u_air @ nrm)) / math.copysign(max(abs(facing), 0.2),
                                                                       facing)
        want = math.atan2(across, G)
        if s >= curve.length - 1e-6 and rows:  # past the end of the route: arrived
            break
        gap = float(np.hypot(*(p - x)))
        rows.append((t, p[0], p[1], vg[0], vg[1], x[0], x[1], phi, abs(want) / phi_max, gap))
        if abs(e) > LOST_M:
            status = "LOST_ROUTE"
            break
        phi_cmd = min(max(want, -phi_max), phi_max)
        rate = math.radians(ROLL_RATE_DEG_S)
        phi += min(max((phi_cmd - phi) / BANK_TAU_S, -rate), rate) * dt
        v_air = min(max(v_air + accel * dt, vehicle.v_min), vehicle.v_max)
        psi += G * math.tan(phi) / v_air * dt
        p = p + vg * dt
    return _measure(np.array(rows), curve, world, vehicle, status, limits, altitude,
                    {"rate_hz": rate_hz, "wind": None if wind is None else wind.to_dict(),
                     "goal_tolerance_m": goal_tolerance_m,
                     "cross_track_tolerance_m": cross_track_tolerance_m,
                     "flight_time_s": float(prof.t[-1])})


def _measure(rows: Float, curve: ArcLengthCurve, world: World | None, vehicle: Vehicle,
             status: str, limits: SpeedLimits, altitude: float, run: dict[str, Any]
             ) -> SimResult:
    """The flight against the route, as :class:`~flypath.sim.SimResult` measures one."""
    n = rows.shape[0]
    z = np.full((n, 1), float(altitude))
    pos = np.hstack([rows[:, 1:3], z])
    pts = curve.sample(0.05)
    xte = rows[:, 9]  # to the route where the aircraft is (its projection, not a far part)
    clr = clearance(world, pos[:, :2]) if world is not None and world.obstacles else \
        np.full(n, np.inf)
    route_clr = float(clearance(world, pts).min()) if world is not None and world.obstacles \
        else math.inf
    ratio = rows[:, 8]
    worst = int(np.argmax(xte))
    return SimResult(
        time=rows[:, 0], position=pos, velocity=np.hstack([rows[:, 3:5], np.zeros((n, 1))]),
        reference=np.hstack([rows[:, 5:7], z]), cross_track=xte, clearance=clr,
        tilt_deg=np.degrees(np.abs(rows[:, 7])), rotor_cmd=ratio[:, None],
        cross_track_max_m=float(xte.max()), cross_track_mean_m=float(xte.mean()),
        min_clearance_m=float(clr.min()), route_clearance_m=route_clr,
        tilt_max_deg=float(np.degrees(np.abs(rows[:, 7])).max()),
        saturation_share=float((ratio > 1.0 + 1e-9).mean()), cmd_max_ratio=float(ratio.max()),
        flight_time_s=run["flight_time_s"], altitude_error_max_m=0.0,
        goal_error_m=float(np.hypot(*(pos[-1, :2] - pts[-1]))), simulator_status=status,
        worst_index=worst, goal_tolerance_m=run["goal_tolerance_m"],
        cross_track_tolerance_m=run["cross_track_tolerance_m"],
        tilt_limit_deg=vehicle.tilt_max_deg, saturation_failure="bank_saturation",
        params={"vehicle": vehicle.name, "model": "flypath coordinated-turn point mass",
                "controller": "path following: cross-track PD + integral, curvature "
                              "feed-forward, bank and airspeed commands",
                "gains": dict(GAINS), "bank_tau_s": BANK_TAU_S,
                "roll_rate_deg_s": ROLL_RATE_DEG_S, "profile": "limits",
                "v_min": vehicle.v_min, "v_max": limits.v_max, "a_lat_max": limits.a_lat_max,
                "a_long_max": limits.a_long_max, "altitude_m": float(altitude),
                "rate_hz": run["rate_hz"], "wind": run["wind"],
                "route_length_m": curve.length},
    )
