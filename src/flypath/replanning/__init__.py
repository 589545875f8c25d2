"""Re-planning in flight: pop-up obstacles, a new route from the aircraft's state.

* :class:`Replanner` — the onboard API: map updates (:meth:`~Replanner.add_obstacle`,
  :meth:`~Replanner.remove_obstacle`), a check of the remaining route, and
  :meth:`~Replanner.replan`, which keeps the route up to a point ahead of the aircraft and plans
  a new one from there with the same position, heading and curvature.
* :func:`simulate_flight` — the simulated loop of ``flypath fly``: the aircraft follows its route
  at cruise speed, detects the scenario's ``events`` with its sensor and re-plans.
"""

from flypath.replanning.flight import (
    FlightResult,
    FlightStatus,
    Replanner,
    RouteChain,
    simulate_flight,
)

__all__ = ["FlightResult", "FlightStatus", "Replanner", "RouteChain", "simulate_flight"]
