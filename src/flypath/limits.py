"""Resource limits: every cap on what one input may make flypath allocate or compute, in one
place, each refused in one line that gives the limit and how to raise it.

A file or an option can ask for far more than a planning job needs (``--samples 1e9``, an 11 KB
PNG that decompresses to gigabytes, ``--tolerance 1e-300``): each such quantity is checked
against a named limit *before* the work or the allocation, and refused with
:class:`flypath.errors.OptionError` (an option) or :class:`flypath.errors.ScenarioError` (a
file's content) whose message names the limit. The defaults (:data:`LIMITS`) are far above what
the bundled scenes, the benchmarks and real maps use; a user who needs more raises one with the
environment variable ``FLYPATH_LIMITS`` (``FLYPATH_LIMITS=obstacles=500000,grid_pixels=1e8``),
read at each check.

Examples
--------
>>> limit("samples")
10000
>>> check_limit("samples", 30)
>>> try:
...     check_limit("samples", 10**9)
... except OptionError as exc:
...     print(str(exc)[:50])
samples: at most 10000 (flypath's 'samples' limit;
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from flypath.errors import OptionError, ScenarioError

__all__ = ["ENV", "LIMITS", "Limit", "limit", "check_limit"]

ENV = "FLYPATH_LIMITS"
"""The environment variable that overrides limits: ``NAME=VALUE`` pairs separated by commas."""


@dataclass(frozen=True)
class Limit:
    """A cap: ``value`` is a maximum, or a minimum where ``minimum`` (a tolerance)."""

    value: float
    unit: str
    why: str
    minimum: bool = False


LIMITS: dict[str, Limit] = {
    "samples": Limit(10_000, "", "curve samples per segment check (planners' samples); the "
                     "default is 30 and the dense verification uses 2000"),
    "sides": Limit(1024, "", "sides of the polygons standing for circles (flyable's sides, "
                   "shortest --sides): the visibility graph grows with their square"),
    "grid_cells": Limit(25_000_000, "cells", "cells of theta-rrt's occupancy grid (map area / "
                        "cell^2; a 5 km square at 1 m): about 35 bytes each (measured: 16 "
                        "million cells 0.53 GB), 0.9 GB at the limit"),
    "grid_pixels": Limit(25_000_000, "pixels", "pixels of an imported grid map (ROS image, "
                         "Moving AI map; 5000 x 5000), checked from the header before "
                         "decoding"),
    "obstacles": Limit(100_000, "", "obstacles in one scenario (a city district of "
                       "footprints has a few thousand; Boston's 11 000)"),
    "features": Limit(100_000, "", "features in one imported GeoJSON file"),
    "city_size": Limit(20_000, "m", "side of a generated city (flypath generate city --size)"),
    "file_bytes": Limit(256_000_000, "bytes", "size of a file flypath reads on a route's or a "
                        "map's word (a route's scenario, a ROS map's image): a scenario at the "
                        "obstacles limit is well under it"),
    "tolerance": Limit(1e-3, "m", "export tolerance of the waypoints: below a millimetre "
                       "(finer than any positioning) the waypoint count explodes",
                       minimum=True),
}
"""The limits by name: value, unit and why."""


def _overrides() -> dict[str, float]:
    text = os.environ.get(ENV, "").strip()
    out: dict[str, float] = {}
    for item in filter(None, (t.strip() for t in text.split(","))):
        name, sep, raw = item.partition("=")
        name = name.strip()
        if not sep or name not in LIMITS:
            raise OptionError(ENV, text, f"expected NAME=VALUE pairs, NAME one of "
                                         f"{', '.join(LIMITS)}")
        try:
            value = float(raw)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise OptionError(ENV, text, f"{name}: expected a number > 0")
        out[name] = value
    return out


def limit(name: str) -> float:
    """The limit ``name`` (:data:`LIMITS`), or its value in ``FLYPATH_LIMITS``. A whole number
    is an ``int``."""
    value = _overrides().get(name, LIMITS[name].value)
    return int(value) if float(value).is_integer() else value


def check_limit(name: str, value: float, *, field: str | None = None,
                error: type[OptionError] | type[ScenarioError] = OptionError,
                shown: Any = None) -> None:
    """Refuse ``value`` beyond the limit ``name``: ``error(field, shown, message)`` (``field``
    defaults to the limit's name, ``shown`` to the value); the message gives the limit and the
    override. A value that is not a number is left to the caller's own checks."""
    if isinstance(value, bool) or not isinstance(value, int | float) or math.isnan(value):
        return
    cap, spec = limit(name), LIMITS[name]
    if (value >= cap) if spec.minimum else (value <= cap):
        return
    unit = f" {spec.unit}" if spec.unit else ""
    number = f"{cap}" if isinstance(cap, int) else f"{cap:g}"
    raise error(field or name, value if shown is None else shown,
                f"{'at least' if spec.minimum else 'at most'} {number}{unit} (flypath's "
                f"'{name}' limit; {ENV}={name}=N {'lowers' if spec.minimum else 'raises'} it)")
