"""Flight check in a multirotor simulator (RotorPy, optional extra ``sim``).

:mod:`flypath.sim.reference` turns a route and a speed profile into position and its first four
time derivatives (pure numpy); :mod:`flypath.sim.rotorpy_check` flies it in RotorPy with its SE3
controller. RotorPy is imported only when a flight is simulated. The figure is
:func:`flypath.plotting.sim.sim_figure`.
"""

from flypath.sim.reference import (
    ArcLengthCurve,
    FlightReference,
    TimeLaw,
    flight_reference,
)
from flypath.sim.rotorpy_check import (
    DEFAULT_CROSS_TRACK_TOLERANCE_M,
    FAILURES,
    VEHICLE,
    VEHICLE_POSITION_INTEGRAL,
    SimResult,
    SimulatorMissing,
    Wind,
    cross_track,
    require_rotorpy,
    simulate_route,
    vehicle_params,
)

__all__ = [
    "DEFAULT_CROSS_TRACK_TOLERANCE_M",
    "FAILURES",
    "VEHICLE",
    "VEHICLE_POSITION_INTEGRAL",
    "Wind",
    "ArcLengthCurve",
    "FlightReference",
    "SimResult",
    "SimulatorMissing",
    "TimeLaw",
    "cross_track",
    "flight_reference",
    "require_rotorpy",
    "simulate_route",
    "vehicle_params",
]
