"""What the subcommands share: the parser class, value types, exit codes, and the flag groups
defined once (scene, planner, problem, budget, outputs, speed limits)."""

from __future__ import annotations

import argparse
import math
import re
import time
from pathlib import Path
from typing import Any, NoReturn

from flypath.checking import Verification
from flypath.errors import OptionError, ScenarioError
from flypath.mission import route_scenario
from flypath.planners import DEFAULT_MAX_ITER, PLANNERS
from flypath.planners.options import OPTION_FLAGS, flag, parse_options
from flypath.spatial.navmesh import MESH_POLYGONS, MESH_VERTICES
from flypath.trajectory import SpeedLimits
from flypath.vehicle import DEFAULT_VEHICLE, VEHICLES, Vehicle, load_vehicle
from flypath.world import (
    DEFAULT_SCENARIO,
    Scenario,
    bundled_scenario,
    load_scenario,
)
from flypath.world.scenario import FOOTPRINTS

__all__ = [
    "EXIT_OK", "EXIT_NO_PATH", "EXIT_BAD_INPUT", "DEFAULT_SEED", "Parser", "finite",
    "positive_int", "seed", "heading", "plot_target", "pair", "add_scene", "load_scene",
    "add_planner", "planner_options",
    "add_problem", "add_budget", "add_outputs", "add_speed_limits", "vehicle_from",
    "limits_for", "json_default",
    "printable", "route_scenario",
]

EXIT_OK, EXIT_NO_PATH, EXIT_BAD_INPUT = 0, 1, 2
DEFAULT_SEED = 0


_NEGATIVE = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(deg|rad|,\s*-?[\d.eE+-]*)?$")
"""What argparse takes as a value, not an option, though it starts with '-': a negative number
a heading with its unit (``-45deg``) or a coordinate pair (``--start -3,4``)."""


def printable(text: object) -> str:
    """``text`` as the terminal should see it: every character that is not printable (``\\n``,
    ``\\r``, ESC and the other control characters, bidirectional overrides) written as its
    escape (``\\n``, ``\\x1b``), so that a name read from a file cannot start a line of its
    own, move the cursor or recolour the terminal.

    >>> printable("medium\\nroute found: forged")
    'medium\\\\nroute found: forged'
    """
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii")
                   for c in str(text))


class Parser(argparse.ArgumentParser):
    """Bad input is one line on stderr and exit status 2, no traceback; negative coordinate
    pairs are values (``--start -3,4``, as ``--start=-3,4``)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)  # '--start' is not '--start-heading'
        super().__init__(*args, **kwargs)
        # argparse's own test for negative numbers, widened to coordinate pairs
        self._negative_number_matcher = _NEGATIVE

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def finite(kind: str, minimum: float | None = None, strict: bool = True):  # type: ignore[no-untyped-def]
    """An argparse type: a finite number, above ``minimum`` (or at least it, ``strict=False``)."""

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
        if minimum is not None and (x <= minimum if strict else x < minimum):
            rel = ">" if strict else ">="
            raise argparse.ArgumentTypeError(f"{kind} must be {rel} {minimum:g}, got {text}")
        return x

    return parse


def positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return n


def seed(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text}")
    return n


HEADING_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}


def heading(text: str) -> float:
    """An argparse type: a heading counter-clockwise from +x (east), in degrees unless it ends
    in ``rad`` (``90``, ``90deg``, ``1.5708rad``); at most one full turn either way. Returns
    radians."""
    body, unit = text.strip(), "deg"
    for name in HEADING_UNITS:
        if body.lower().endswith(name):
            body, unit = body[: -len(name)].strip(), name
            break
    try:
        value = float(body)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a heading in degrees (e.g. 90 or 90deg) or radians (1.57rad), got "
            f"{text!r}") from None
    turn = 360.0 if unit == "deg" else 2.0 * math.pi
    if not (math.isfinite(value) and abs(value) <= turn):
        raise argparse.ArgumentTypeError(
            f"a heading is at most one turn ({turn:g} {unit}) either way, got {text!r}")
    return value * HEADING_UNITS[unit]


PLOT_OFF = ("none", "no", "off", "false")
"""``--plot none`` (any of these): no figure."""


def plot_target(text: str) -> str | None:
    """An argparse type for ``--plot``: a file whose suffix names a figure format matplotlib
    writes, or one of :data:`PLOT_OFF` for no figure (``None``)."""
    if text.strip().lower() in PLOT_OFF or not text.strip():
        return None
    suffix = Path(text).suffix.lstrip(".").lower()
    if suffix not in FIGURE_FORMATS:
        raise argparse.ArgumentTypeError(
            f"{text!r}: the suffix must name a figure format ({', '.join(FIGURE_FORMATS)}), "
            f"or give 'none' for no figure")
    return text


FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff",
                  "webp", "pgf")
"""Figure formats every matplotlib writes (by the file's suffix); written down rather than
asked of matplotlib so that parsing the command line does not import it (a test checks the
list against matplotlib's own)."""


def pair(text: str, name: str) -> tuple[float, float]:
    """``"X,Y"`` -> two numbers, an :class:`OptionError` naming ``name`` otherwise."""
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise OptionError(name, text, "expected two numbers X,Y") from None
    return a, b


def json_default(value: Any) -> Any:
    """``json.dump`` ``default`` for numpy arrays and scalars."""
    import numpy as np

    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.floating | np.integer):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


# -- flag groups ------------------------------------------------------------------------------


def add_scene(p: argparse.ArgumentParser, default: str | None = None) -> None:
    """The scenario argument and ``--footprints``."""
    p.add_argument("scenario", nargs="?", default=default,
                   help="scenario JSON file, or the name of a bundled scene "
                        f"(default: {default or DEFAULT_SCENARIO})")
    add_footprints(p)


def add_footprints(p: argparse.ArgumentParser) -> None:
    p.add_argument("--footprints", choices=FOOTPRINTS, default=None,
                   help="polygon footprints as they are ('true'), or each reduced to its "
                        "bounding rectangle or enclosing circle as the paper does ('paper'); "
                        "default: as the scenario says (true unless it says paper)")


def load_scene(name: str | None, footprints: str | None = None,
               safety_margin: float | None = None) -> Scenario:
    """The scenario (bundled name or file; default :data:`DEFAULT_SCENARIO`), with its
    footprints taken as ``footprints`` and its margin as ``safety_margin`` where given (a
    margin covering the start or goal is bad input, as in a file)."""
    scenario = bundled_scenario(DEFAULT_SCENARIO) if name is None else load_scenario(name)
    if footprints is not None:
        scenario = scenario.with_footprints(footprints)
    return scenario if safety_margin is None else scenario.with_safety_margin(safety_margin)


def add_planner(p: argparse.ArgumentParser, default: str | None, *, flags: bool = False) -> None:
    """``--planner``, ``--seed``, ``-o KEY=VALUE`` and, with ``flags``, the planner options
    that have flags of their own (:data:`flypath.planners.options.OPTION_FLAGS`)."""
    p.add_argument("--planner", default=default,
                   help="registered planner (see 'flypath planners')"
                        + (f"; default {default}" if default else ""))
    p.add_argument("--seed", type=seed, default=DEFAULT_SEED,
                   help="random seed, an integer >= 0 (default 0)")
    p.add_argument("-o", "--option", action="append", default=[], metavar="KEY=VALUE",
                   help="any option of the planner (repeatable), typed by its options, e.g. "
                        "-o alpha_min=0.3 -o shortcut=false")
    if flags:
        for option, text in OPTION_FLAGS.items():
            p.add_argument(flag(option), dest=f"opt_{option}", default=None, metavar="VALUE",
                           help=text)


def planner_options(args: argparse.Namespace, name: str) -> dict[str, Any]:
    """The planner options the flags and ``-o KEY=VALUE`` give, typed for planner ``name``."""
    PLANNERS[name]  # an unknown planner is an OptionError naming the registered ones
    texts = {o: getattr(args, f"opt_{o}") for o in OPTION_FLAGS
             if getattr(args, f"opt_{o}", None) is not None}
    for item in args.option:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise OptionError("option", item, "expected KEY=VALUE")
        texts[key.strip()] = value.strip()
    return parse_options(name, texts)


def add_problem(p: argparse.ArgumentParser, *, headings: bool = True) -> None:
    """``--kappa-max``, ``--safety-margin`` and (``headings``) ``--start-heading``,
    ``--goal-heading``."""
    p.add_argument("--kappa-max", type=finite("kappa-max", 0.0), default=None,
                   help="curvature limit 1/m (default: the scenario's, else 0.5)")
    p.add_argument("--safety-margin", type=finite("safety-margin", 0.0, strict=False),
                   default=None, help="clearance to keep from every obstacle, zone and the "
                                      "boundary (m; default: the scenario's)")
    if headings:
        p.add_argument("--start-heading", type=heading, default=None, metavar="DEG",
                       help="heading at the start, degrees counter-clockwise from +x (east); "
                            "'1.57rad' for radians (default: the scenario's)")
        p.add_argument("--goal-heading", type=heading, default=None, metavar="DEG",
                       help="heading at the goal, as --start-heading; planners that cannot "
                            "honour it say so")


def add_budget(p: argparse.ArgumentParser) -> None:
    p.add_argument("--max-iter", type=positive_int, default=DEFAULT_MAX_ITER,
                   help=f"iteration budget, the paper's max_try (default {DEFAULT_MAX_ITER})")
    p.add_argument("--time-limit", type=finite("time-limit", 0.0), default=None,
                   help="wall-clock budget (s), in addition to --max-iter")
    p.add_argument("--time-budget", type=finite("time-budget", 0.0), default=None,
                   help="anytime: keep improving the route until this many seconds are spent "
                        "(the first route still comes as fast as possible)")


def add_outputs(p: argparse.ArgumentParser, out: str, plot: str) -> None:
    p.add_argument("--out", default=out, help=f"output file (default {out})")
    p.add_argument("--plot", type=plot_target, default=plot,
                   help=f"figure, any format matplotlib writes by its suffix (default {plot}); "
                        "'none' for no figure")
    p.add_argument("--no-plot", action="store_true", help="do not write a figure")


def add_speed_limits(p: argparse.ArgumentParser) -> None:
    """``--vehicle`` and the limits that override the vehicle's (see :func:`vehicle_from`)."""
    p.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                   help=f"the aircraft: a preset ({', '.join(VEHICLES)}; default "
                        f"{DEFAULT_VEHICLE}), a JSON file of its fields (docs/vehicles.md), or "
                        f"'{POINT}' (the paper's model: a point at bounded curvature, no jerk "
                        f"limit; v-max 10, a-lat-max 5, a-long-max 2 unless given)")
    p.add_argument("--v-max", type=finite("v-max", 0.0), default=None,
                   help="cruise ceiling (m/s, default: the vehicle's)")
    p.add_argument("--a-lat-max", type=finite("a-lat-max", 0.0), default=None,
                   help="lateral acceleration limit (m/s^2, default: the vehicle's)")
    p.add_argument("--a-long-max", type=finite("a-long-max", 0.0), default=None,
                   help="longitudinal acceleration limit (m/s^2, default: the vehicle's)")


POINT = "point"
"""``--vehicle point``: no vehicle model (the paper's point at bounded curvature)."""
POINT_LIMITS = {"v_max": 10.0, "a_lat_max": 5.0, "a_long_max": 2.0}


def add_mesh(p: argparse.ArgumentParser) -> None:
    """``--mesh FILE``: the city's navigation mesh kept in a file (:func:`keep_mesh`)."""
    p.add_argument("--mesh", metavar="FILE", default=None,
                   help="keep the city's navigation mesh with landmarks in FILE (.npz; maps "
                        f"of {MESH_POLYGONS} obstacles or {MESH_VERTICES} search-polygon vertices "
                        "or more): read when it was made for this "
                        "scene and vehicle's search polygons, else built and written; every "
                        "route's searches then expand far fewer nodes")


def keep_mesh(city: Any, path: str | None) -> None:
    """Prepare ``city``'s mesh from ``path`` (``City.keep_mesh``) and say how, on one line."""
    if path is None:
        return
    t0 = time.perf_counter()
    how = city.keep_mesh(path=path)
    took = time.perf_counter() - t0
    if how == "none":
        print(f"mesh: not used ({len(city.world.obstacles)} obstacles: maps of fewer than "
              f"{MESH_POLYGONS} and {MESH_VERTICES} search-polygon vertices are searched "
              f"without one); {printable(path)} "
              + ("left as it was" if Path(path).exists() else "not written"))
    elif how == "read":
        print(f"mesh: read from {printable(path)} in {took:.2f} s")
    else:
        print(f"mesh: built in {took:.2f} s, written to {printable(path)}")


def vehicle_from(args: argparse.Namespace, scenario_kappa: float | None = None
                 ) -> Vehicle | None:
    """The vehicle a command flies: ``--vehicle`` (default preset without it) with the limits
    given on the command line, and the curvature limit ``--kappa-max``, else the vehicle's when
    ``--vehicle`` was given, else the scenario's, else the vehicle's. ``None`` for ``--vehicle
    point`` (see :func:`point_limits`)."""
    if args.vehicle == POINT:
        return None
    v = load_vehicle(args.vehicle)
    k = getattr(args, "kappa_max", None)
    if k is None:
        k = v.kappa_max if args.vehicle is not None or scenario_kappa is None else scenario_kappa
    changes: dict[str, Any] = {"kappa_max": k}
    for name in ("v_max", "a_lat_max", "a_long_max"):
        if getattr(args, name, None) is not None:
            changes[name] = getattr(args, name)
    if v.v_min > changes.get("v_max", v.v_max):
        raise OptionError("v-max", changes["v_max"], f"below the vehicle's v_min {v.v_min:g} m/s")
    return Vehicle(**{**v.to_dict(), **changes})


def vehicle_clearance(scenario: Scenario, vehicle: Vehicle | None,
                      safety_margin: float | None) -> tuple[Scenario, float | None]:
    """The scenario (as :func:`load_scene` gave it) and the ``--safety-margin`` a vehicle's
    routes are planned with: its ``clearance_m`` where that is more than the scenario's margin
    (:meth:`~flypath.vehicle.Vehicle.margin_for`), else both as they are."""
    if vehicle is None or vehicle.margin_for(scenario.safety_margin) == scenario.safety_margin:
        return scenario, safety_margin
    try:
        return scenario.with_safety_margin(vehicle.clearance_m), vehicle.clearance_m
    except ScenarioError as exc:
        raise ScenarioError(exc.field, exc.value, f"{exc.message} (the clearance_m of "
                                                  f"{vehicle.name}, more than the scenario's "
                                                  f"margin)") from None


def add_altitude(p: argparse.ArgumentParser) -> None:
    """``--altitude M``: plan in the layer at a cruise altitude (:func:`at_altitude`)."""
    p.add_argument("--altitude", type=finite("altitude", 0.0), default=None, metavar="M",
                   help="cruise altitude (m above the ground): plan in its layer, flying over "
                        "every obstacle whose height plus the safety margin is below it "
                        "(obstacles without a height reach any altitude); within the "
                        "scenario's altitude band (default 0-120 m). Default: no layer, every "
                        "obstacle is a wall")


def at_altitude(scenario: Scenario, altitude: float | None) -> Scenario:
    """The scenario's layer at ``altitude`` (``Scenario.at_altitude``; ``None``: the scenario
    as it is), after its margin is settled."""
    return scenario if altitude is None else scenario.at_altitude(altitude)


def point_limits(args: argparse.Namespace) -> SpeedLimits:
    """The speed limits of ``--vehicle point``: the flags given, else :data:`POINT_LIMITS`;
    no jerk limit."""
    return SpeedLimits(**{k: getattr(args, k, None) or v for k, v in POINT_LIMITS.items()})


def limits_for(args: argparse.Namespace, vehicle: Vehicle | None) -> SpeedLimits:
    """The speed profile's limits: the vehicle's (jerk included), or those of ``point``."""
    return point_limits(args) if vehicle is None else SpeedLimits.for_vehicle(vehicle)


def clearance_text(v: Verification) -> str:
    """The route's clearances as printed: to the true obstacles, the margin beside it, and to
    the no-fly zones and boundary where the world has them."""
    text = (f"min clearance {v.min_clearance_m:.2f} m to the obstacles (margin "
            f"{v.margin_m:g} m)" if math.isfinite(v.min_clearance_m) else "no obstacles")
    if math.isfinite(v.min_zone_clearance_m):
        text += f", {v.min_zone_clearance_m:.2f} m to no-fly zones and boundary"
    return text
