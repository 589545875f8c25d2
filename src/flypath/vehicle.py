r"""The aircraft: its limits, the curvature limit its routes are planned with, and presets.

A :class:`Vehicle` states what the aircraft can do (SI units): a speed ceiling (and, for a
fixed-wing, a floor), lateral and longitudinal acceleration, jerk, tilt and thrust, whether it
can hover. Routes are planned with its ``kappa_max`` and flown with the speed profile of
:mod:`flypath.trajectory` within its limits. Two rules tie the curvature limit to the speeds,
so that they never contradict each other:

* **Turn speed.** In the tightest turn the planner may draw (curvature ``kappa_max``) the
  aircraft flies at most :math:`v_{turn} = \min(v_{max}, \sqrt{a_{lat} / \kappa_{max}})`, so
  its lateral acceleration :math:`v^2 \kappa` stays within ``a_lat_max`` (the speed profile
  slows down there). A fixed-wing cannot slow below ``v_min``, so it needs
  :math:`\kappa_{max} \le a_{lat} / v_{min}^2`; a vehicle that breaks this is refused.
* **Curvature rate.** Flying a curvature that changes at the rate
  :math:`\sigma = d\kappa/ds` at speed ``v`` is a lateral jerk of :math:`v^3 \sigma`; routes are
  planned with :math:`\sigma_{max} = j_{max} / v_{turn}^3`, so that a turn entered at the turn
  speed stays within the jerk limit.

* **Clearance.** ``clearance_m`` is the least clearance its routes keep from every obstacle,
  zone and the boundary (m): room for its tracking error, as the scene's safety margin is.
  Planning for a vehicle takes the larger of the two (:meth:`Vehicle.margin_for`), and a
  fixed-wing's flight check takes it as its cross-track tolerance: a flight within it never
  touches what the route cleared. The multirotor presets keep 0 (the scene's margin governs).

Presets (:data:`VEHICLES`; ``--vehicle NAME`` on the command line, or ``--vehicle FILE`` with a
JSON object of the same fields):

``delivery-quad`` (the default)
    A small delivery multirotor: RotorPy's ``px4_sihsim_quadx`` (PX4's SIH quadrotor: 1 kg,
    four rotors of 5 N, so a thrust-to-weight ratio of 2.04), flown with PX4's multicopter
    position-control defaults: cruise ``MPC_XY_CRUISE`` 5 m/s, acceleration ``MPC_ACC_HOR``
    3 m/s² (``MPC_ACC_HOR_MAX`` 5 m/s² in turns), jerk ``MPC_JERK_AUTO`` 4 m/s³, tilt
    ``MPC_TILTMAX_AIR`` 45°; curvature limit 0.5 1/m (the paper's default); climbs at up to
    3 m/s and descends at up to 1.5 m/s (``MPC_Z_V_AUTO_UP``, ``MPC_Z_V_AUTO_DN``), as the
    other presets do unless said.
``heavy-lift``
    A heavy-lift multirotor like the paper's DJI Matrice 600 example: curvature limit 0.2 1/m
    (the paper's value for it), 8 m/s, 2.5 m/s² lateral, 1.5 m/s² longitudinal, 2 m/s³, tilt
    25° (the M600's published maximum); simulated as a 10 kg quadrotor of thrust-to-weight 1.8
    (RotorPy's controller allocates thrust to four rotors only).
``fixed-wing``
    A small delivery fixed-wing: no hover, 12 to 18 m/s, banking up to 30° (its control limit,
    ``tilt_max_deg``) but planned at 25°: lateral acceleration :math:`g \tan 25° = 4.57` m/s²,
    so a curvature limit of :math:`4.57 / 12^2 = 0.032` 1/m (a 31.5 m turn radius). The 5° left
    are for the path loop's corrections: a turn flown at the bank limit leaves none (as
    ``delivery-quad`` plans 5 m/s², a 27° tilt, against its 45°). Lateral jerk 10 m/s³
    (rolling into the bank at about 60°/s: :math:`g \dot\phi` near level flight). Flown in
    flypath's coordinated-turn model (:mod:`flypath.sim.fixed_wing`; RotorPy flies
    multirotors). Its routes keep 2.5 m from everything (``clearance_m``): in 5 m/s of wind
    with 1 m/s gusts its path loop tracks within 1.7-2.1 m, and tighter loops would saturate
    the bank it keeps for corrections (``docs/results/fixed-wing-wind.md``). Climbs at up to
    3 m/s and descends at up to 2 m/s, never steeper than 10° (a small airframe's usual flight
    path angle limit, the margin above the stall kept).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from flypath._files import parse_json, read_regular
from flypath.errors import OptionError
from flypath.geometry.corners import TurnJerk

__all__ = ["Vehicle", "VEHICLES", "DEFAULT_VEHICLE", "get_vehicle", "load_vehicle"]

G = 9.80665


@dataclass(frozen=True)
class Vehicle:
    """What an aircraft can do (SI units; see the module docstring for the rules).

    Attributes
    ----------
    name : str
    kind : str
        ``"multirotor"`` or ``"fixed-wing"``.
    kappa_max : float
        Curvature limit of its routes (1/m).
    v_max : float
        Cruise ceiling (m/s).
    v_min : float
        Slowest it may fly (m/s): 0 for a multirotor, the minimum airspeed of a fixed-wing.
    a_lat_max, a_long_max : float
        Lateral and longitudinal acceleration limits (m/s²).
    j_max : float
        Jerk limit (m/s³), longitudinal and lateral.
    tilt_max_deg : float
        Largest tilt (multirotor) or bank (fixed-wing) angle (degrees).
    thrust_to_weight : float
        Largest total thrust over weight (multirotor; 0 when not modelled).
    can_hover : bool
    rotorpy : str
        RotorPy parameter set ``simulate`` flies it with (``""``: none).
    clearance_m : float
        Least clearance (m) its routes keep from obstacles, zones and the boundary: room for
        its tracking error (0: the scene's safety margin alone).
    climb_mps, descent_mps : float
        Largest vertical speeds up and down (m/s); a 3-D route's climbs and descents keep them
        at any speed up to ``v_max`` (:mod:`flypath.route3d`).
    climb_angle_max_deg : float
        Steepest climb or descent along a route (degrees from the horizontal; 90: only the
        vertical speeds bound it, as for a multirotor).
    description : str
    """

    name: str
    kind: str
    kappa_max: float
    v_max: float
    a_lat_max: float
    a_long_max: float
    j_max: float
    tilt_max_deg: float
    v_min: float = 0.0
    thrust_to_weight: float = 0.0
    can_hover: bool = True
    rotorpy: str = ""
    description: str = ""
    clearance_m: float = 0.0
    climb_mps: float = 3.0
    descent_mps: float = 1.5
    climb_angle_max_deg: float = 90.0

    def __post_init__(self) -> None:
        if self.kind not in ("multirotor", "fixed-wing"):
            raise OptionError("vehicle.kind", self.kind, "must be 'multirotor' or 'fixed-wing'")
        for name in ("kappa_max", "v_max", "a_lat_max", "a_long_max", "j_max", "tilt_max_deg",
                     "climb_mps", "descent_mps", "climb_angle_max_deg"):
            _positive(name, getattr(self, name))
        if self.climb_angle_max_deg > 90.0:
            raise OptionError("vehicle.climb_angle_max_deg", self.climb_angle_max_deg,
                              "must lie in (0, 90]")
        if not 0.0 < self.tilt_max_deg < 90.0:
            raise OptionError("vehicle.tilt_max_deg", self.tilt_max_deg, "must lie in (0, 90)")
        if not (_is_number(self.v_min) and 0.0 <= self.v_min <= self.v_max):
            raise OptionError("vehicle.v_min", self.v_min, f"must lie in [0, v_max = "
                                                           f"{self.v_max:g}]")
        if not (_is_number(self.thrust_to_weight) and (self.thrust_to_weight == 0.0
                                                       or self.thrust_to_weight > 1.0)):
            raise OptionError("vehicle.thrust_to_weight", self.thrust_to_weight,
                              "must be > 1 (it must lift itself), or 0 when not modelled")
        if not (_is_number(self.clearance_m) and 0.0 <= self.clearance_m <= MAX_CLEARANCE_M):
            raise OptionError("vehicle.clearance_m", self.clearance_m,
                              f"must lie in [0, {MAX_CLEARANCE_M:g}] m")
        if self.can_hover != (self.v_min == 0.0):
            raise OptionError("vehicle.v_min", self.v_min,
                              "a vehicle hovers exactly when its v_min is 0")
        if self.v_min > 0 and self.kappa_max > self.a_lat_max / self.v_min**2 * (1 + 1e-12):
            raise OptionError(
                "vehicle.kappa_max", self.kappa_max,
                f"cannot be flown: at its slowest ({self.v_min:g} m/s) a turn of curvature "
                f"kappa_max needs {self.v_min**2 * self.kappa_max:.3g} m/s^2, above a_lat_max "
                f"{self.a_lat_max:g} (kappa_max <= a_lat_max / v_min^2 = "
                f"{self.a_lat_max / self.v_min**2:.4g})")

    @property
    def v_turn(self) -> float:
        """Speed in the tightest turn: ``min(v_max, sqrt(a_lat_max / kappa_max))`` (m/s)."""
        return min(self.v_max, math.sqrt(self.a_lat_max / self.kappa_max))

    @property
    def sigma_max(self) -> float:
        """Curvature-rate limit of its routes: ``j_max / v_turn**3`` (1/m²), that of its
        tightest turn (gentler corners are flown faster and get gentler spirals,
        :class:`~flypath.geometry.corners.TurnJerk`)."""
        return self.j_max / self.v_turn**3

    @property
    def turn_jerk(self) -> TurnJerk:
        """Its lateral-jerk limit, as the planners size corners with it."""
        return TurnJerk(self.j_max, self.a_lat_max, self.v_max, self.v_min)

    def slope_max(self, up: bool) -> float:
        """The steepest slope (rise over horizontal run) of its climbs (``up``) or descents:
        at ``v_max`` along that slope the vertical speed is ``climb_mps`` (``descent_mps``),
        so at any slower speed it is less; and no steeper than ``climb_angle_max_deg``."""
        vz = self.climb_mps if up else self.descent_mps
        angle = math.radians(self.climb_angle_max_deg)
        by_speed = math.inf if vz >= self.v_max else vz / math.sqrt(self.v_max**2 - vz**2)
        return by_speed if angle >= math.pi / 2 else min(by_speed, math.tan(angle))

    def margin_for(self, margin: float) -> float:
        """The safety margin its routes are planned with on a scene of ``margin`` (m): the
        larger of that and its ``clearance_m``."""
        return max(float(margin), self.clearance_m)

    def with_kappa_max(self, kappa_max: float) -> Vehicle:
        """The same aircraft planned with another curvature limit (checked as above)."""
        return Vehicle(**{**asdict(self), "kappa_max": kappa_max})

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _positive(name: str, v: Any) -> None:
    if not (_is_number(v) and v > 0):
        raise OptionError(f"vehicle.{name}", v, "must be a finite number > 0")


MAX_CLEARANCE_M = 100.0
"""The largest ``clearance_m`` a vehicle may ask for (m)."""
FIXED_WING_CLEARANCE_M = 2.5
"""The ``fixed-wing`` preset's clearance (m; module docstring)."""
FIXED_WING_PLAN_BANK_DEG = 25.0
"""The bank the ``fixed-wing`` preset's turns are planned at; it may bank 30° (module
docstring)."""

VEHICLES: dict[str, Vehicle] = {v.name: v for v in (
    Vehicle("delivery-quad", "multirotor", kappa_max=0.5, v_max=5.0, a_lat_max=5.0,
            a_long_max=3.0, j_max=4.0, tilt_max_deg=45.0, thrust_to_weight=20.0 / G,
            rotorpy="px4_sihsim_quadx",
            description="small delivery quadrotor (PX4 SIH, 1 kg) with PX4's position-control "
                        "defaults"),
    Vehicle("heavy-lift", "multirotor", kappa_max=0.2, v_max=8.0, a_lat_max=2.5,
            a_long_max=1.5, j_max=2.0, tilt_max_deg=25.0, thrust_to_weight=1.8,
            rotorpy="heavy_lift_quad",
            description="heavy-lift multirotor like the DJI M600 (10 kg, kappa_max 0.2)"),
    Vehicle("fixed-wing", "fixed-wing",
            kappa_max=G * math.tan(math.radians(FIXED_WING_PLAN_BANK_DEG)) / 144.0,
            v_max=18.0, v_min=12.0, a_lat_max=G * math.tan(math.radians(FIXED_WING_PLAN_BANK_DEG)),
            a_long_max=1.5, j_max=10.0, tilt_max_deg=30.0, can_hover=False,
            clearance_m=FIXED_WING_CLEARANCE_M, climb_mps=3.0, descent_mps=2.0,
            climb_angle_max_deg=10.0,
            description="small delivery fixed-wing, 12-18 m/s, planned at a 25 deg bank "
                        "(31.5 m turns), may bank 30, keeps 2.5 m clear"),
)}
"""The presets, by name (see the module docstring for their sources)."""
DEFAULT_VEHICLE = "delivery-quad"


def get_vehicle(name: str = DEFAULT_VEHICLE) -> Vehicle:
    """A preset by name."""
    if name not in VEHICLES:
        raise OptionError("vehicle", name, f"no such preset (have: {', '.join(VEHICLES)}; or "
                                           f"give a JSON file)")
    return VEHICLES[name]


def load_vehicle(source: str | Vehicle | None = None) -> Vehicle:
    """A preset name, a JSON file of :class:`Vehicle` fields, or a vehicle as it is (``None``:
    the default preset). Unknown or missing fields in a file are one-line errors."""
    if isinstance(source, Vehicle):
        return source
    if source is None or source in VEHICLES or not Path(source).exists():
        return get_vehicle(source or DEFAULT_VEHICLE)
    try:
        data = parse_json(read_regular(source, "vehicle").decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise OptionError("vehicle", source, f"not a JSON vehicle file ({exc})") from None
    if not isinstance(data, dict):
        raise OptionError("vehicle", source, "must hold a JSON object of vehicle fields")
    known = {f.name for f in fields(Vehicle)}
    unknown = sorted(set(data) - known - {"format"})
    if unknown:
        raise OptionError("vehicle", source, f"unknown field {unknown[0]!r} (fields: "
                                             f"{', '.join(sorted(known))})")
    data = {k: v for k, v in data.items() if k != "format"}
    data.setdefault("name", Path(source).stem)
    try:
        return Vehicle(**data)
    except TypeError as exc:
        raise OptionError("vehicle", source, f"missing fields ({exc})") from None
