"""Fly a route in RotorPy: rigid-body multirotor dynamics with its geometric (SE3) controller.

This is **not** PX4 SITL: no autopilot firmware, estimator or mixer runs. RotorPy integrates the
rigid-body dynamics of a quadrotor (rotor thrust and drag moments, first-order motor lag, rotor
speed limits, parasitic drag) and its ``SE3Control`` (Lee, Leok & McClamroch 2010) computes rotor
speed commands from the true state and the reference of :mod:`flypath.sim.reference`. The
vehicle is RotorPy's ``px4_sihsim_quadx`` parameter set (it copies PX4's SIH quadrotor: 1 kg,
arm 0.17 m, 5 N per rotor at 1000 rad/s, motor time constant 0.05 s). Sensors are not simulated
(the controller sees the true state), there is no wind. Optionally (``tilt_max_deg``) the
controller's desired force is clipped to a tilt and thrust limit, as a PX4-style position
controller would; by default RotorPy's SE3 controller runs as it is.
"""

from __future__ import annotations

import importlib
import math
import pkgutil
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath.checking.checks import clearance
from flypath.errors import FlypathError, OptionError
from flypath.sim.reference import FlightReference, Profile, flight_reference
from flypath.trajectory import SpeedLimits
from flypath.vehicle import Vehicle
from flypath.world.obstacles import World

__all__ = ["VEHICLE", "VEHICLE_POSITION_INTEGRAL", "INTEGRAL_CAP_MPS2", "DEFAULT_GOAL_TOLERANCE_M",
           "DEFAULT_CROSS_TRACK_TOLERANCE_M", "FAILURES", "Wind", "RATE_RANGE_HZ", "SimResult",
           "SimulatorMissing", "cross_track", "require_rotorpy", "simulate_route", "roof_clearance",
           "vehicle_params"]

Float = NDArray[np.float64]
VEHICLE = "px4_sihsim_quadx"
"""Default vehicle: ``rotorpy.vehicles.px4_sihsim_quadx_params`` (PX4 SIH quadrotor)."""
INSTALL_HINT = "pip install 'flypath[sim]'"


class SimulatorMissing(FlypathError, ImportError):
    """RotorPy (the optional ``sim`` extra) is not installed."""


def require_rotorpy() -> None:
    """Raise :class:`SimulatorMissing` (one line, with the install command) without RotorPy."""
    try:
        importlib.import_module("rotorpy.simulate")
    except ImportError:
        raise SimulatorMissing(f"the flight check needs RotorPy, which is not installed: "
                               f"{INSTALL_HINT}") from None


HEAVY_LIFT = "heavy_lift_quad"
"""flypath's own RotorPy parameter set for the ``heavy-lift`` preset (:func:`vehicle_params`)."""


def vehicle_params(name: str | Vehicle = VEHICLE) -> dict[str, Any]:
    """RotorPy's ``quad_params`` of the vehicle ``name``: a ``rotorpy.vehicles.<name>_params``
    module (``px4_sihsim_quadx``, ``hummingbird``, ``crazyflie``, ...), :data:`HEAVY_LIFT`, or
    a :class:`~flypath.vehicle.Vehicle`'s ``rotorpy`` set.

    :data:`HEAVY_LIFT` is the PX4 SIH quadrotor scaled to a 10 kg heavy-lift airframe: arms
    0.5 m (a 1.4 m motor-to-motor span, close to the M600's 1.13 m), inertia scaled with mass
    times span squared, rotor thrust for a thrust-to-weight ratio of 1.8, motor time constant
    0.1 s (larger propellers spin up slower), the same drag coefficients."""
    if isinstance(name, Vehicle):
        if not name.rotorpy:
            raise OptionError("vehicle", name.name, "has no RotorPy model (the flight check "
                                                    "flies multirotors)")
        name = name.rotorpy
    require_rotorpy()
    if name == HEAVY_LIFT:
        return _heavy_lift()
    import rotorpy.vehicles as vehicles

    have = sorted(m.name[:-7] for m in pkgutil.iter_modules(vehicles.__path__)
                  if m.name.endswith("_params"))
    if name not in have:
        raise OptionError("vehicle", name, f"no RotorPy parameter set of that name (have: "
                                           f"{have + [HEAVY_LIFT]})")
    return dict(importlib.import_module(f"rotorpy.vehicles.{name}_params").quad_params)


def _heavy_lift() -> dict[str, Any]:
    base = vehicle_params(VEHICLE)
    mass, arm = 10.0, 0.5
    scale = mass / base["mass"] * (arm / 0.17) ** 2
    rotor_thrust = 1.8 * mass * 9.81 / 4.0
    w_max = float(base["rotor_speed_max"])
    params = {**base, "mass": mass, "Ixx": base["Ixx"] * scale, "Iyy": base["Iyy"] * scale,
              "Izz": base["Izz"] * scale, "k_eta": rotor_thrust / w_max**2,
              "k_m": base["k_m"] * rotor_thrust / (base["k_eta"] * w_max**2) * arm / 0.17,
              "tau_m": 0.1,
              "rotor_pos": {k: np.asarray(v, dtype=float) * (arm / 0.17)
                            for k, v in base["rotor_pos"].items()}}
    return params


def cross_track(polyline: ArrayLike, points: ArrayLike, *, chunk: int = 512) -> Float:
    """Distance (m) from each point ``(k, 2)`` to the polyline ``(n, 2)`` (nearest piece)."""
    line = np.asarray(polyline, dtype=float)
    pts = np.asarray(points, dtype=float)
    a, b = line[:-1], line[1:]
    ab = b - a
    ab2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    out = np.empty(pts.shape[0])
    for lo in range(0, pts.shape[0], chunk):
        p = pts[lo:lo + chunk, None, :]
        w = np.clip(((p - a) * ab).sum(axis=-1) / ab2, 0.0, 1.0)
        d = p - (a + w[..., None] * ab)
        out[lo:lo + chunk] = np.sqrt((d * d).sum(axis=-1).min(axis=1))
    return out


DEFAULT_GOAL_TOLERANCE_M = 1.0
"""How near the goal a simulated flight must end to count as arrived (m)."""
DEFAULT_CROSS_TRACK_TOLERANCE_M = 0.10
"""The largest cross-track error a flight may show and pass (m)."""
FAILURES = ("lost_control", "off_goal", "enters_obstacle", "rotor_saturation", "bank_saturation",
            "over_tilt", "off_track")
"""What a simulated flight can fail, in the order :attr:`SimResult.status` reports them."""
RATE_RANGE_HZ = (20.0, 2000.0)
"""Simulator and controller rates accepted (Hz)."""
VEHICLE_POSITION_INTEGRAL = 6.0
"""Integral gain (1/s^3) on the horizontal position error with which a
:class:`~flypath.vehicle.Vehicle` is flown (:func:`simulate_route`): an autopilot's position
loop removes a steady error (wind, drag at cruise) with an integral term, as PX4's velocity
controller does (``MPC_XY_VEL_I_ACC``). SE3Control's position loop (kp 6.5, kd 4) stays stable
for any gain below kp kd = 26; at 6 its slowest poles are damped 0.52 (at 3: 0.81, at 10: 0.29).
Measured on the 1 km city in 5 m/s wind with 1 m/s gusts: cross-track 0.110 m at 3, 0.095 m at
6, 0.084 m at 10; in still air on the bundled scenes 6 costs about 1 cm against 3."""
INTEGRAL_CAP_MPS2 = 3.0
"""The integral term's largest acceleration (m/s^2): anti-windup."""


@dataclass(frozen=True, eq=False)
class SimResult:
    """One simulated flight. Arrays are per simulator step ``(n,)`` / ``(n, 3)`` / ``(n, r)``.

    Scalars: ``cross_track_max_m`` / ``cross_track_mean_m`` (horizontal distance of the flown
    position to the route, over the whole flight), ``min_clearance_m`` (flown position to the
    obstacles, ``inf`` without any), ``route_clearance_m`` (the route's own, for comparison),
    ``tilt_max_deg`` (body z axis from vertical), ``saturation_share`` (share of steps with any
    rotor command at or beyond a rotor speed limit), ``cmd_max_ratio`` (largest rotor speed
    command / the maximum rotor speed), ``flight_time_s`` (duration of the reference),
    ``altitude_error_max_m`` (from the reference's altitude), ``goal_error_m`` (horizontal distance
    to the goal at the end),
    ``simulator_status`` (RotorPy's exit status; ``TIMEOUT`` is the normal end of a flight run
    for a fixed time, ``OVER_SPEED`` / ``OVER_SPIN`` a loss of control), ``goal_tolerance_m``
    (how near the goal the flight must end to count as arrived), ``worst_index`` (the step of
    the largest cross-track error), ``corners`` (per polyline corner: ``s_m``, ``turn_deg`` and
    ``overshoot_m``, the largest cross-track error while the reference is nearer that corner
    than any other).
    """

    time: Float
    position: Float
    velocity: Float
    reference: Float
    cross_track: Float
    clearance: Float
    tilt_deg: Float
    rotor_cmd: Float
    cross_track_max_m: float
    cross_track_mean_m: float
    min_clearance_m: float
    route_clearance_m: float
    tilt_max_deg: float
    saturation_share: float
    cmd_max_ratio: float
    flight_time_s: float
    altitude_error_max_m: float
    goal_error_m: float
    simulator_status: str
    worst_index: int
    corners: list[dict[str, float]] = field(default_factory=list)
    params: dict[str, Any] = field(default_factory=dict)
    goal_tolerance_m: float = DEFAULT_GOAL_TOLERANCE_M
    cross_track_tolerance_m: float = DEFAULT_CROSS_TRACK_TOLERANCE_M
    tilt_limit_deg: float | None = None
    """The vehicle's tilt limit the flight must keep (``None``: not judged)."""
    saturation_failure: str = "rotor_saturation"
    """What a command at its limit is called: ``rotor_saturation`` (a multirotor's rotor
    speed), ``bank_saturation`` (a fixed-wing's bank, :mod:`flypath.sim.fixed_wing`)."""
    roof_clearance_m: float = math.inf
    """A 3-D route's flight: the least height of the flown track above the roofs it passes
    over (their true footprints and tops; ``inf``: none, or a level flight). Below 0 it
    entered a building (:attr:`collides`)."""

    @property
    def fixed_wing(self) -> bool:
        """Flown in the fixed-wing model (its commands at a limit are bank commands)."""
        return self.saturation_failure == "bank_saturation"

    @property
    def completed(self) -> bool:
        """The simulator ran to the end (no loss of control)."""
        return self.simulator_status == "TIMEOUT"

    @property
    def reached_goal(self) -> bool:
        """Ran to the end and ended within ``goal_tolerance_m`` of the goal."""
        return self.completed and self.goal_error_m <= self.goal_tolerance_m

    @property
    def failures(self) -> list[str]:
        """What the flight failed, in :data:`FAILURES` order (empty: it passed): a loss of
        control, ending off the goal, entering an obstacle, any rotor command at a rotor speed
        limit, a tilt beyond the vehicle's, a cross-track error beyond the tolerance."""
        out = []
        if not self.completed:
            out.append("lost_control")
        elif not self.reached_goal:
            out.append("off_goal")
        if self.collides:
            out.append("enters_obstacle")
        if self.saturation_share > 0.0:
            out.append(self.saturation_failure)
        if self.tilt_limit_deg is not None and self.tilt_max_deg > self.tilt_limit_deg:
            out.append("over_tilt")
        if self.cross_track_max_m > self.cross_track_tolerance_m:
            out.append("off_track")
        return out

    @property
    def passed(self) -> bool:
        """The flight check's verdict: reached the goal with none of :attr:`failures`."""
        return not self.failures

    @property
    def status(self) -> str:
        """``reached_goal`` when the flight passed, else its first failure (:data:`FAILURES`):
        ``lost_control``, ``off_goal``, ``enters_obstacle``, ``rotor_saturation``,
        ``over_tilt`` or ``off_track``."""
        return self.failures[0] if self.failures else "reached_goal"

    @property
    def collides(self) -> bool:
        return bool(self.min_clearance_m < 0.0 or self.roof_clearance_m < 0.0)

    def summary(self) -> dict[str, Any]:
        """The scalar results (JSON-ready; ``inf`` clearance written as ``None``)."""
        keys = ("cross_track_max_m", "cross_track_mean_m", "min_clearance_m",
                "route_clearance_m", "tilt_max_deg", "saturation_share", "cmd_max_ratio",
                "flight_time_s", "altitude_error_max_m", "goal_error_m", "roof_clearance_m")
        out: dict[str, Any] = {k: (float(getattr(self, k)) if math.isfinite(getattr(self, k))
                                   else None) for k in keys}
        out["status"] = self.status
        out["failures"] = self.failures
        out["cross_track_tolerance_m"] = self.cross_track_tolerance_m
        out["tilt_limit_deg"] = self.tilt_limit_deg
        out["simulator_status"] = self.simulator_status
        out["completed"] = self.completed
        out["reached_goal"] = self.reached_goal
        out["goal_tolerance_m"] = self.goal_tolerance_m
        out["collides"] = self.collides
        out["worst_point"] = self.position[self.worst_index, :2].tolist()
        out["worst_time_s"] = float(self.time[self.worst_index])
        out["end_time_s"] = float(self.time[-1])
        out["corners"] = [{k: (v if math.isfinite(v) else None) for k, v in c.items()}
                          for c in self.corners]
        return out

    def to_dict(self, track_hz: float = 10.0) -> dict[str, Any]:
        """Summary, parameters and the flown track (``t, x, y, z, cross_track``) at ``track_hz``."""
        dt = float(self.time[1] - self.time[0]) if self.time.size > 1 else 1.0
        step = max(1, int(round(1.0 / (track_hz * dt))))
        idx = np.unique(np.r_[np.arange(0, self.time.size, step), self.worst_index,
                              self.time.size - 1])
        track = np.column_stack([self.time[idx], self.position[idx], self.cross_track[idx]])
        return {"result": self.summary(), "params": dict(self.params),
                "track_columns": ["t", "x", "y", "z", "cross_track"],
                "track": np.round(track, 5).tolist()}


@dataclass(frozen=True)
class Wind:
    """Wind for the flight check: a steady ``speed`` (m/s) blowing towards ``direction_deg``
    (counter-clockwise from +x, east), plus gusts: on each horizontal axis a sum of three
    sinusoids of periods 20, 7 and 3 s with random phases (``seed``), of ``gust`` m/s standard
    deviation in all. RotorPy's ``update(t, position)`` interface; the same for a seed."""

    speed: float = 0.0
    direction_deg: float = 0.0
    gust: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("speed", "gust"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 50.0):
                raise OptionError(f"wind.{name}", v, "must lie in [0, 50] m/s")
        if not math.isfinite(self.direction_deg):
            raise OptionError("wind.direction_deg", self.direction_deg, "must be finite")
        phases = np.random.default_rng(self.seed).uniform(0.0, 2.0 * math.pi, (2, 3))
        object.__setattr__(self, "_phases", phases)

    def update(self, t: float, position: Any = None) -> Float:
        a = math.radians(self.direction_deg)
        mean = self.speed * np.array([math.cos(a), math.sin(a)])
        omega = 2.0 * math.pi / np.array([20.0, 7.0, 3.0])
        amp = self.gust * math.sqrt(2.0 / 3.0)  # three sinusoids of this amplitude: std gust
        g = amp * np.sin(omega * t + self._phases).sum(axis=1)  # type: ignore[attr-defined]
        return np.array([mean[0] + g[0], mean[1] + g[1], 0.0])

    def to_dict(self) -> dict[str, float]:
        return {"speed": self.speed, "direction_deg": self.direction_deg, "gust": self.gust,
                "seed": self.seed}


class _NoSensor:
    """Stands in for RotorPy's IMU, motion capture and estimator: the controller gets the true
    state, so nothing needs measuring."""

    with_artifacts = False

    def measurement(self, *args: Any, **kwargs: Any) -> dict[str, Any]:
        return {}

    def step(self, *args: Any, **kwargs: Any) -> dict[str, Any]:
        return {}


class _TiltLimited:
    """RotorPy's SE3 controller with the desired force clipped as a position controller such as
    PX4's does (``MPC_TILTMAX_AIR``): at most ``tilt_max_deg`` from vertical and at most
    ``headroom`` of the vehicle's maximum thrust (the rest is left for the attitude moments).

    SE3Control itself is unchanged: the reference acceleration it is handed is shifted so that
    its desired force ``m (-kp e - kd e' + a_ref + g)`` comes out as the clipped force.
    """

    def __init__(self, inner: Any, params: dict[str, Any], tilt_max_deg: float,
                 headroom: float = 0.9) -> None:
        self.inner = inner
        self.tan = math.tan(math.radians(tilt_max_deg))
        self.thrust_max = headroom * params["num_rotors"] * params["k_eta"] \
            * params["rotor_speed_max"] ** 2

    def update(self, t: float, state: dict[str, Any], flat: dict[str, Any]) -> dict[str, Any]:
        c = self.inner
        force = c.mass * (-c.kp_pos * (state["x"] - flat["x"])
                          - c.kd_pos * (state["v"] - flat["x_dot"])
                          + flat["x_ddot"] + np.array([0.0, 0.0, c.g]))
        fz = min(max(float(force[2]), 0.1 * c.mass * c.g), self.thrust_max)
        room = min(fz * self.tan, math.sqrt(max(self.thrust_max**2 - fz * fz, 0.0)))
        fxy = math.hypot(float(force[0]), float(force[1]))
        scale = min(1.0, room / fxy) if fxy > 0 else 1.0
        clipped = np.array([force[0] * scale, force[1] * scale, fz])
        shifted = dict(flat)
        shifted["x_ddot"] = np.asarray(flat["x_ddot"]) + (clipped - force) / c.mass
        return dict(c.update(t, state, shifted))


class _Integral:
    """A controller with an integral term on the horizontal position error: the acceleration
    handed to the inner controller is shifted by ``-ki * integral(x - x_ref) dt``, its size
    capped at :data:`INTEGRAL_CAP_MPS2` (anti-windup), integrated once per control step."""

    def __init__(self, inner: Any, ki: float) -> None:
        self.inner, self.ki = inner, ki
        self.acc = np.zeros(3)
        self.t: float | None = None

    def update(self, t: float, state: dict[str, Any], flat: dict[str, Any]) -> dict[str, Any]:
        if self.t is not None and t > self.t:
            err = np.asarray(state["x"], dtype=float) - np.asarray(flat["x"], dtype=float)
            self.acc[:2] -= self.ki * err[:2] * (t - self.t)
            size = float(np.hypot(*self.acc[:2]))
            if size > INTEGRAL_CAP_MPS2:
                self.acc[:2] *= INTEGRAL_CAP_MPS2 / size
        self.t = t
        shifted = dict(flat)
        shifted["x_ddot"] = np.asarray(flat["x_ddot"], dtype=float) + self.acc
        return dict(self.inner.update(t, state, shifted))


def _corner_overshoot(ref: FlightReference, time: Float, xte: Float) -> list[dict[str, float]]:
    """For each polyline corner: its arc length, turn (deg) and the largest cross-track error
    while the reference is between the midpoints of the legs before and after it."""
    s_c, turn = ref.curve.corners()
    if s_c.size == 0:
        return []
    s_ref = ref.law(time)[0]
    edges = np.concatenate([[-np.inf], 0.5 * (s_c[1:] + s_c[:-1]), [np.inf]])
    out = []
    for k in range(s_c.size):
        inside = (s_ref >= edges[k]) & (s_ref < edges[k + 1])
        worst = float(xte[inside].max()) if inside.any() else math.nan
        out.append({"s_m": float(s_c[k]), "turn_deg": float(np.degrees(turn[k])),
                    "overshoot_m": worst})
    return out


def simulate_route(segments: ArrayLike, world: World | None = None, *,
                   limits: SpeedLimits | None = None, altitude: float = 30.0,
                   profile: Profile = "limits", vehicle: str | Vehicle = VEHICLE,
                   rate_hz: float = 100.0, settle_s: float = 2.0, smoothing_s: float = 0.5,
                   aero: bool = True, tilt_max_deg: float | None = None,
                   reference: FlightReference | None = None,
                   goal_tolerance_m: float = DEFAULT_GOAL_TOLERANCE_M,
                   cross_track_tolerance_m: float = DEFAULT_CROSS_TRACK_TOLERANCE_M,
                   tilt_limit_deg: float | None = None, wind: Wind | None = None,
                   position_integral: float | None = None, route3d: Any = None, roofs: Any = None
                   ) -> SimResult:
    """Fly the route ``segments`` ``(m, 4, 2)`` at ``altitude`` in RotorPy and measure it.

    Parameters
    ----------
    world
        Obstacles for the clearance (not inflated: the real obstacles); ``None``: none.
    limits
        Speed profile limits (default :class:`~flypath.trajectory.SpeedLimits`).
    profile
        ``"limits"`` (the speed profile; stops at polyline corners) or ``"constant"``
        (``v_max`` through corners and turns); see :func:`flypath.sim.flight_reference`.
    vehicle
        A :class:`~flypath.vehicle.Vehicle` (its RotorPy set) or a RotorPy parameter set name
        (default ``px4_sihsim_quadx``, :func:`vehicle_params`).
    rate_hz
        Simulator and controller rate (default 100 Hz).
    settle_s
        Simulated time after the reference has come to rest at the goal.
    smoothing_s
        Half-width of the time-law smoothing kernel (s).
    aero
        RotorPy's parasitic drag on (the PX4 SIH parameters carry a drag coefficient).
    tilt_max_deg
        ``None`` (default): RotorPy's SE3 controller as it is. A number: the desired force is
        first clipped to this tilt and to 90 % of the maximum thrust, as a PX4-style position
        controller does (PX4's ``MPC_TILTMAX_AIR`` defaults to 45).
    reference
        A ready :class:`~flypath.sim.FlightReference` (then ``limits``, ``altitude``,
        ``profile`` and ``smoothing_s`` are taken from it).
    goal_tolerance_m
        The flight has arrived when it ends within this horizontal distance of the goal
        (default 1 m; PX4's acceptance radius ``NAV_ACC_RAD`` is 2 m).
    cross_track_tolerance_m, tilt_limit_deg
        What the flight must keep to pass (:attr:`SimResult.failures`); the tilt limit is
        the vehicle's when ``vehicle`` is a :class:`~flypath.vehicle.Vehicle` and none is given.
    wind
        A :class:`Wind` (mean and gusts); ``None``: still air.
    route3d, roofs
        A :class:`flypath.route3d.Route3D` over ``segments`` to fly along its altitude profile
        instead, and :class:`flypath.route3d.Roofs` (margin 0) for ``roof_clearance_m``.
    position_integral
        Integral gain (1/s^3) on the horizontal position error, added around the controller
        (its acceleration capped at :data:`INTEGRAL_CAP_MPS2`); 0: SE3Control as it is;
        ``None`` (default): :data:`VEHICLE_POSITION_INTEGRAL` for a
        :class:`~flypath.vehicle.Vehicle` (as its autopilot flies), 0 for a RotorPy set.
    """
    require_rotorpy()
    _check_options(rate_hz=rate_hz, goal_tolerance_m=goal_tolerance_m,
                   cross_track_tolerance_m=cross_track_tolerance_m, settle_s=settle_s,
                   tilt_max_deg=tilt_max_deg)
    if tilt_limit_deg is None and isinstance(vehicle, Vehicle):
        tilt_limit_deg = vehicle.tilt_max_deg
    position_integral = _integral_gain(position_integral, vehicle)
    ref = reference or flight_reference(segments, limits, altitude=altitude, profile=profile,
                                        smoothing_s=smoothing_s, route3d=route3d)
    params = vehicle_params(vehicle)
    pts = ref.curve.sample(0.05)
    time, state, control, flat, exit_status = _fly(ref, params, pts, rate_hz=rate_hz,
                                                   settle_s=settle_s, aero=aero,
                                                   tilt_max_deg=tilt_max_deg, wind=wind,
                                                   position_integral=position_integral)
    run = {"vehicle": vehicle.name if isinstance(vehicle, Vehicle) else vehicle,
           "rate_hz": rate_hz, "settle_s": settle_s, "aero": aero, "tilt_max_deg": tilt_max_deg,
           "goal_tolerance_m": goal_tolerance_m, "tilt_limit_deg": tilt_limit_deg,
           "cross_track_tolerance_m": cross_track_tolerance_m,
           "wind": None if wind is None else wind.to_dict(), "position_integral": position_integral}
    res = _measure(ref, params, pts, world, time, state, control, flat, exit_status, run)
    return res if roofs is None else replace(res, roof_clearance_m=roof_clearance(
        roofs, res.position))


def roof_clearance(roofs: Any, position: ArrayLike) -> float:
    """The least height of the points ``(n, 3)`` above the tops of the roofs whose footprints
    they are over (``roofs``: :class:`flypath.route3d.Roofs`; ``inf``: over none)."""
    pos = np.asarray(position, dtype=float)
    ip, io = roofs.near(pos[:, :2], 1e-9)
    return float((pos[ip, 2] - roofs.ceilings[io]).min(initial=math.inf))


def _check_options(*, rate_hz: float, goal_tolerance_m: float, cross_track_tolerance_m: float,
                   settle_s: float, tilt_max_deg: float | None) -> None:
    """:func:`simulate_route`'s numeric options, each with a one-line error."""
    if not (math.isfinite(rate_hz) and RATE_RANGE_HZ[0] <= rate_hz <= RATE_RANGE_HZ[1]):
        raise OptionError("rate_hz", rate_hz, f"must lie in [{RATE_RANGE_HZ[0]:g}, "
                                              f"{RATE_RANGE_HZ[1]:g}] Hz (a controller below "
                                              f"that cannot hold a multirotor; above it the "
                                              f"run only costs memory)")
    for name, value in (("goal_tolerance_m", goal_tolerance_m),
                        ("cross_track_tolerance_m", cross_track_tolerance_m)):
        if not (math.isfinite(value) and value > 0):
            raise OptionError(name, value, "must be a finite number > 0 (m)")
    if not (math.isfinite(settle_s) and settle_s >= 0):
        raise OptionError("settle_s", settle_s, "must be a finite number >= 0 (s)")
    if tilt_max_deg is not None and not (math.isfinite(tilt_max_deg)
                                         and 0 < tilt_max_deg < 90):
        raise OptionError("tilt_max_deg", tilt_max_deg, "must lie in (0, 90) degrees")


def _integral_gain(gain: float | None, vehicle: str | Vehicle) -> float:
    """The integral gain flown: ``gain``, or by default the vehicle's (see
    :func:`simulate_route`)."""
    if gain is None:
        return VEHICLE_POSITION_INTEGRAL if isinstance(vehicle, Vehicle) else 0.0
    if not (math.isfinite(gain) and 0 <= gain <= 20):
        raise OptionError("position_integral", gain,
                          "must lie in [0, 20] 1/s^3 (SE3Control's position loop, kp 6.5 and "
                          "kd 4, stays stable with an integral below kp kd = 26)")
    return gain


def _fly(ref: FlightReference, params: dict[str, Any], pts: Float, *, rate_hz: float,
         settle_s: float, aero: bool, tilt_max_deg: float | None,
         wind: Wind | None = None, position_integral: float = 0.0) -> tuple[Any, ...]:
    """Fly the reference in RotorPy from a hover at its start: (time, state, control, flat
    outputs, exit status)."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.simulate import simulate
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.wind.default_winds import NoWind
    from rotorpy.world import World as RotorpyWorld

    x0 = ref.update(0.0)["x"]
    hover = math.sqrt(params["mass"] * 9.81 / (params["num_rotors"] * params["k_eta"]))
    state0 = {"x": np.array(x0, dtype=float), "v": np.zeros(3), "q": np.array([0, 0, 0, 1.0]),
              "w": np.zeros(3), "wind": np.zeros(3),
              "rotor_speeds": np.full(params["num_rotors"], hover)}
    quad = Multirotor(params, initial_state=state0, control_abstraction="cmd_motor_speeds",
                      aero=aero)
    controller: Any = SE3Control(params)
    if tilt_max_deg is not None:
        controller = _TiltLimited(controller, params, tilt_max_deg)
    if position_integral > 0:
        controller = _Integral(controller, position_integral)
    lo, hi = pts.min(axis=0) - 1000.0, pts.max(axis=0) + 1000.0
    # empty world (flypath measures the clearance itself): bounds only, no blocks
    rworld = RotorpyWorld.empty((lo[0], hi[0], lo[1], hi[1], ref.altitude - 1000.0,
                                 ref.altitude + 1000.0))
    none = _NoSensor()
    t_final = ref.duration + settle_s
    time, state, control, flat, *_rest, exit_status, _camera = simulate(
        rworld, state0, quad, controller, ref, NoWind() if wind is None else wind, none, none,
        none, t_final,
        1.0 / rate_hz, 0.25, False, terminate=False)

    return time, state, control, flat, exit_status


def _measure(ref: FlightReference, params: dict[str, Any], pts: Float, world: World | None,
             time: Any, state: Any, control: Any, flat: Any, exit_status: Any,
             run: dict[str, Any]) -> SimResult:
    """The flight against the route: cross-track error, clearance, tilt, rotor saturation."""
    pos = np.asarray(state["x"], dtype=float)
    q = np.asarray(state["q"], dtype=float)
    r22 = 1.0 - 2.0 * (q[:, 0] ** 2 + q[:, 1] ** 2)
    tilt = np.degrees(np.arccos(np.clip(r22, -1.0, 1.0)))
    cmd = np.asarray(control["cmd_motor_speeds"], dtype=float)
    w_max, w_min = float(params["rotor_speed_max"]), float(params["rotor_speed_min"])
    at_limit = ((cmd >= w_max) | (cmd <= w_min)).any(axis=1)
    xte = cross_track(pts, pos[:, :2])
    if world is not None:
        clr = clearance(world, pos[:, :2])
        route_clr = float(clearance(world, pts).min())
    else:
        clr = np.full(pos.shape[0], np.inf)
        route_clr = math.inf
    worst = int(np.argmax(xte))
    goal = pts[-1]
    times = np.asarray(time, dtype=float)
    return SimResult(
        time=times, position=pos,
        velocity=np.asarray(state["v"], dtype=float),
        reference=np.asarray(flat["x"], dtype=float), cross_track=xte, clearance=clr,
        tilt_deg=tilt, rotor_cmd=cmd,
        cross_track_max_m=float(xte.max()), cross_track_mean_m=float(xte.mean()),
        min_clearance_m=float(clr.min()), route_clearance_m=route_clr,
        tilt_max_deg=float(tilt.max()), saturation_share=float(at_limit.mean()),
        cmd_max_ratio=float(cmd.max() / w_max), flight_time_s=float(ref.duration),
        altitude_error_max_m=float(np.abs(pos[:, 2] - np.asarray(flat["x"])[:, 2]).max()),
        goal_error_m=float(np.hypot(*(pos[-1, :2] - goal))),
        simulator_status=getattr(exit_status, "name", str(exit_status)), worst_index=worst,
        goal_tolerance_m=run["goal_tolerance_m"],
        cross_track_tolerance_m=run["cross_track_tolerance_m"],
        tilt_limit_deg=run["tilt_limit_deg"],
        corners=_corner_overshoot(ref, times, xte),
        params={"vehicle": run["vehicle"], "mass_kg": float(params["mass"]),
                "thrust_to_weight": float(params["num_rotors"] * params["k_eta"]
                                          * params["rotor_speed_max"] ** 2
                                          / (params["mass"] * 9.81)),
                "controller": "rotorpy SE3Control" + ("" if run["tilt_max_deg"] is None
                                                      else f", force clipped to "
                                                           f"{run['tilt_max_deg']:g} deg tilt")
                + ("" if not run["position_integral"] else
                   f", position integral {run['position_integral']:g} 1/s^3"),
                "position_integral": run["position_integral"],
                "profile": ref.profile,
                "v_max": ref.limits.v_max, "a_lat_max": ref.limits.a_lat_max,
                "a_long_max": ref.limits.a_long_max, "altitude_m": ref.altitude,
                "climb": None if ref.climb is None else
                f"{ref.climb.z.min():.1f}-{ref.climb.z.max():.1f} m",
                "rate_hz": run["rate_hz"], "settle_s": run["settle_s"],
                "smoothing_s": ref.law.smoothing_s, "aero": run["aero"], "yaw": 0.0,
                "tilt_max_deg": run["tilt_max_deg"], "wind": run["wind"],
                "route_length_m": ref.curve.length},
    )
