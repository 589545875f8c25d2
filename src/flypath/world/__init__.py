"""The map: obstacles (rectangles, circles, polygon footprints), no-fly zones, the keep-in
boundary, the paper's footprint reduction and scenario files."""

from flypath.world.obstacles import (
    Circle,
    Obstacle,
    Polygon,
    Rect,
    World,
    bounding_circle,
    reduce_polygon,
)
from flypath.world.scenario import (
    DEFAULT_SCENARIO,
    FOOTPRINTS,
    Event,
    Scenario,
    Zone,
    bundled_scenario,
    bundled_scenario_names,
    load_scenario,
    scenario_from_dict,
)

__all__ = [
    "Circle",
    "Obstacle",
    "Polygon",
    "Rect",
    "World",
    "bounding_circle",
    "reduce_polygon",
    "DEFAULT_SCENARIO",
    "FOOTPRINTS",
    "Event",
    "Scenario",
    "Zone",
    "bundled_scenario",
    "bundled_scenario_names",
    "load_scenario",
    "scenario_from_dict",
]
