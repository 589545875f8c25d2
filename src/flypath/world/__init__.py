"""The map: obstacles, footprint reduction and scenario files."""

from flypath.world.obstacles import Circle, Obstacle, Rect, World, bounding_circle, reduce_polygon
from flypath.world.scenario import (
    DEFAULT_SCENARIO,
    Event,
    Scenario,
    bundled_scenario,
    bundled_scenario_names,
    load_scenario,
    scenario_from_dict,
)

__all__ = [
    "Circle",
    "Obstacle",
    "Rect",
    "World",
    "bounding_circle",
    "reduce_polygon",
    "DEFAULT_SCENARIO",
    "Event",
    "Scenario",
    "bundled_scenario",
    "bundled_scenario_names",
    "load_scenario",
    "scenario_from_dict",
]
