"""The one planner interface: problem, budget, result, status, and the registry by name.

A planner is a small object built from a frozen options dataclass. It sees a :class:`Problem`
(the inflated world, start, goal, curvature limit) and nothing else, and returns a frozen
:class:`PlanResult` with a :class:`PlanStatus`. Expected failures (no path in budget, start in
an obstacle) are statuses; exceptions are for bad input and bugs.

    >>> from flypath.planners import make_planner
    >>> planner = make_planner("bezier-rrt", continuity="c1")
    >>> planner.name
    'bezier-rrt'
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol, TypeVar, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flypath.checking.checks import points_collide
from flypath.errors import OptionError
from flypath.geometry.corners import TurnJerk
from flypath.limits import check_limit
from flypath.world.obstacles import World
from flypath.world.scenario import Scenario

__all__ = [
    "Capabilities",
    "DEFAULT_PLANNER",
    "DEFAULT_MAX_ITER",
    "default_budget",
    "refuse_unsupported",
    "PlanStatus",
    "Budget",
    "Problem",
    "Tree",
    "Timing",
    "PlanResult",
    "Planner",
    "PlannerInfo",
    "PLANNERS",
    "register_planner",
    "make_planner",
    "normalize_rng",
    "DEFAULT_KAPPA_MAX",
    "endpoint_status",
    "empty_result",
    "no_route_message",
    "check_positive",
    "check_probability",
    "check_count",
    "check_choice",
]

DEFAULT_KAPPA_MAX = 0.5
"""Paper default curvature limit (1/m): a 2 m turning radius."""
DEFAULT_PLANNER = "flyable"
"""The planner ``flypath plan`` and :func:`flypath.plan` use when none is named: the house
planner (near-shortest G2 route, certified)."""
DEFAULT_MAX_ITER = 5000
"""The default iteration budget (the paper's ``max_try``)."""


# ----------------------------------------------------------------- option checks


def check_positive(name: str, value: object, unit: str, allow_zero: bool = False) -> None:
    ok = (isinstance(value, int | float) and not isinstance(value, bool)
          and math.isfinite(value) and (value >= 0 if allow_zero else value > 0))
    if not ok:
        raise OptionError(name, value, f"must be a finite number {'>=' if allow_zero else '>'} 0"
                                       f"{f' ({unit})' if unit else ''}")


def check_probability(name: str, value: object) -> None:
    if not (isinstance(value, int | float) and not isinstance(value, bool)
            and 0.0 <= value <= 1.0):
        raise OptionError(name, value, "must lie in [0, 1]")


def check_count(name: str, value: object, minimum: int, limit: str | None = None) -> None:
    """An integer option ``>= minimum`` and, with ``limit``, within that limit of
    :mod:`flypath.limits`."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise OptionError(name, value, f"must be an integer >= {minimum}")
    if limit is not None:
        check_limit(limit, value, field=name)


def check_choice(name: str, value: object, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise OptionError(name, value, "must be " + " or ".join(repr(c) for c in choices))


class PlanStatus(enum.Enum):
    SOLVED = "solved"
    NO_PATH = "no_path"
    """No route within the budget."""
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"


@dataclass(frozen=True)
class Budget:
    """How long a planner may search. Iteration budgets make runs deterministic.

    Attributes
    ----------
    max_iter : int or None
        Iterations of the planner's main loop (the paper's ``max_try``).
    time_limit_s : float or None
        Wall-clock limit (s), for re-planning in flight.
    stop_at_first : bool
        Return the first route found (the paper), or keep improving until the budget ends.
    """

    max_iter: int | None = DEFAULT_MAX_ITER
    time_limit_s: float | None = None
    stop_at_first: bool = True

    def __post_init__(self) -> None:
        if self.max_iter is None and self.time_limit_s is None:
            raise OptionError("budget", self, "needs max_iter or time_limit_s (or both)")
        if self.max_iter is not None and (
            isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int)
            or self.max_iter < 1
        ):
            raise OptionError("max_iter", self.max_iter, "must be an integer >= 1")
        if self.time_limit_s is not None and not (
            math.isfinite(self.time_limit_s) and self.time_limit_s > 0
        ):
            raise OptionError("time_limit_s", self.time_limit_s, "must be a finite number > 0")


def _point(p: ArrayLike, name: str) -> NDArray[np.float64]:
    a = np.array(p, dtype=float).reshape(-1)
    if a.shape != (2,) or not np.isfinite(a).all():
        raise OptionError(name, p, "must be a finite point (x, y)")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Problem:
    """What a planner solves: reach ``goal`` from ``start`` in ``world`` within ``kappa_max``.

    ``world`` already carries any safety margin. ``start_heading`` and ``goal_heading`` (rad,
    from +x, counter-clockwise), when given, are the headings the route must leave the start and
    arrive at the goal with. A planner that cannot honour a heading it is given raises
    :class:`OptionError` rather than ignoring it.
    """

    world: World
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    kappa_max: float = DEFAULT_KAPPA_MAX
    start_heading: float | None = None
    goal_heading: float | None = None
    start_curvature: float = 0.0
    """Signed curvature (1/m) the route must start with (re-planning from a point on a curve);
    needs ``start_heading``. Planners that cannot start on a curve refuse a non-zero value."""
    turn_jerk: TurnJerk | None = None
    """The vehicle's lateral-jerk limit (:class:`flypath.geometry.corners.TurnJerk`). Planners
    that bound the rate of change of curvature make each corner's spirals gentle enough to be
    flown at the speed its curvature allows where there is room (``flyable``), or keep every
    edge within :attr:`sigma_max` (``g2-bezier-rrt``); never beyond what the vehicle can fly at
    its slowest (:meth:`~flypath.geometry.corners.TurnJerk.sigma_floor`). The others ignore it
    (the route's metrics report the figure). ``None``: unbounded."""

    @property
    def sigma_max(self) -> float | None:
        """The curvature rate (1/m²) that the tightest corner (``kappa_max``) can be flown
        with at its full speed, ``j_max / v_turn**3``; ``None`` without :attr:`turn_jerk`."""
        return None if self.turn_jerk is None else self.turn_jerk.sigma_at(self.kappa_max)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _point(self.start, "start"))
        object.__setattr__(self, "goal", _point(self.goal, "goal"))
        if not (math.isfinite(self.kappa_max) and self.kappa_max > 0):
            raise OptionError("kappa_max", self.kappa_max, "must be a finite number > 0 (1/m)")
        for key in ("start_heading", "goal_heading"):
            value = getattr(self, key)
            if value is not None and not math.isfinite(value):
                raise OptionError(key, value, "must be finite (rad)")
        tj = self.turn_jerk
        if tj is not None and not all(math.isfinite(v) and v > 0
                                      for v in (tj.j_max, tj.a_lat_max, tj.v_max)):
            raise OptionError("turn_jerk", tj, "needs finite limits > 0")
        if not math.isfinite(self.start_curvature):
            raise OptionError("start_curvature", self.start_curvature, "must be finite (1/m)")
        if self.start_curvature != 0.0 and self.start_heading is None:
            raise OptionError("start_curvature", self.start_curvature,
                              "a start curvature needs a start heading")

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        *,
        kappa_max: float | None = None,
        safety_margin: float | None = None,
        start_heading: float | None = None,
        goal_heading: float | None = None,
        turn_jerk: TurnJerk | None = None,
    ) -> Problem:
        """The scenario's problem; arguments override the scenario's own values."""
        if safety_margin is not None and not (math.isfinite(safety_margin) and safety_margin >= 0):
            raise OptionError("safety_margin", safety_margin, "must be a finite number >= 0 (m)")
        k = kappa_max if kappa_max is not None else scenario.kappa_max
        h = start_heading if start_heading is not None else scenario.start_heading
        return cls(
            world=scenario.world(safety_margin),
            start=np.asarray(scenario.start, dtype=float),
            goal=np.asarray(scenario.goal, dtype=float),
            kappa_max=DEFAULT_KAPPA_MAX if k is None else k,
            start_heading=h,
            goal_heading=goal_heading,
            turn_jerk=turn_jerk,
        )


@dataclass(frozen=True, eq=False)
class Tree:
    """A search tree: ``nodes`` ``(n, 2)``, ``parents`` ``(n,)`` (-1 for the root) and the edge
    into each node as a cubic ``edges`` ``(n, 4, 2)`` (NaN for the root)."""

    nodes: NDArray[np.float64]
    parents: NDArray[np.int64]
    edges: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.nodes.shape[0])


@dataclass(frozen=True)
class Timing:
    """Planning time (ms), split into tree building and Bézier fitting + curvature checks."""

    total_ms: float
    tree_ms: float
    bezier_ms: float

    def to_dict(self) -> dict[str, float]:
        return {"total": self.total_ms, "tree": self.tree_ms, "bezier": self.bezier_ms}


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What every planner returns."""

    status: PlanStatus
    planner: str
    segments: NDArray[np.float64]
    """The route as cubic segments ``(m, 4, 2)``; ``(0, 4, 2)`` when there is none."""
    timing: Timing
    iterations: int = 0
    tree: Tree | None = None
    rejections: Mapping[str, int] = field(default_factory=dict)
    """Rejected candidates by reason (``collision``, ``curvature``, ``out_of_map``, ...)."""
    stats: Mapping[str, Any] = field(default_factory=dict)
    options: Mapping[str, Any] = field(default_factory=dict)
    message: str = ""

    @property
    def success(self) -> bool:
        return self.status is PlanStatus.SOLVED

    @property
    def nodes(self) -> int:
        return 0 if self.tree is None else len(self.tree)


@runtime_checkable
class Planner(Protocol):
    """A planner: built from options, solves problems. Stateless between calls."""

    name: ClassVar[str]

    def solve(
        self,
        problem: Problem,
        *,
        budget: Budget | None = None,
        rng: int | np.random.Generator | np.random.SeedSequence | None = None,
    ) -> PlanResult: ...


@dataclass(frozen=True)
class Capabilities:
    """What a planner accepts and promises, declared once on its registry entry and read by
    ``flypath plan``, :func:`flypath.plan`, the benchmark, the re-planner and the conformance
    check (:func:`flypath.planners.check_planner`).

    Attributes
    ----------
    anytime : bool
        Improves its route over the whole budget: ``flypath plan``, :func:`flypath.plan` and the
        benchmark give it ``Budget(stop_at_first=False)`` (:func:`default_budget`).
    start_heading, goal_heading : bool
        Honours a heading prescribed at the start (re-planning in flight) or at the goal; a
        problem with one it cannot honour is refused with :class:`OptionError`.
    start_curvature : bool
        Starts a route on a curve (a non-zero ``Problem.start_curvature``).
    checks : {"exact", "sampled", "none"}
        How each returned segment is checked: ``exact`` (proved or exact tests, so every route
        passes exact verification), ``sampled`` (the paper's ``N + 1`` points only) or ``none``
        (a smoothing that is not re-checked, by design).
    bounds_curvature : bool
        Each segment's curvature is within ``kappa_max`` (everywhere with ``exact`` checks, at
        the samples with ``sampled`` ones). Corners between segments are ``joints``' business.
    joints : {"none", "c1", "g2"}
        Continuity at the joints: ``none`` (heading jumps: polyline corners or random cubics),
        ``c1`` (parametric first derivative) or ``g2`` (heading and curvature continuous).
    deterministic : bool
        The route does not depend on the seed.
    complete : bool
        Decides infeasible problems exactly (so it may stop before its budget with no route).
    curvature_rate : bool
        Sizes its corners for the vehicle's lateral jerk (``Problem.turn_jerk``); the others
        ignore it.
    """

    anytime: bool = False
    start_heading: bool = False
    goal_heading: bool = False
    start_curvature: bool = False
    checks: str = "sampled"
    bounds_curvature: bool = True
    joints: str = "none"
    deterministic: bool = False
    complete: bool = False
    curvature_rate: bool = False

    def __post_init__(self) -> None:
        check_choice("checks", self.checks, ("exact", "sampled", "none"))
        check_choice("joints", self.joints, ("none", "c1", "g2"))
        if self.start_curvature and not self.start_heading:
            raise OptionError("start_curvature", True, "a start curvature needs start_heading")


@dataclass(frozen=True)
class PlannerInfo:
    """A registry entry: name, one-line summary, options dataclass, factory and capabilities
    (fixed, or a function of the options when an option changes them)."""

    name: str
    summary: str
    options_type: type
    factory: Callable[..., Planner]
    capabilities_of: Capabilities | Callable[[Any], Capabilities] = Capabilities()

    def option_fields(self) -> list[dataclasses.Field[Any]]:
        return list(dataclasses.fields(self.options_type))

    def capabilities(self, options: Any = None) -> Capabilities:
        """The capabilities with ``options`` (an options object; ``None``: the defaults)."""
        if isinstance(self.capabilities_of, Capabilities):
            return self.capabilities_of
        return self.capabilities_of(options if options is not None else self.options_type())


class _Registry(Mapping[str, PlannerInfo]):
    """Planners by name. Filled when :mod:`flypath.planners` is imported."""

    def __init__(self) -> None:
        self._items: dict[str, PlannerInfo] = {}

    def add(self, info: PlannerInfo) -> None:
        if info.name in self._items:
            raise ValueError(f"planner {info.name!r} is registered twice")
        self._items[info.name] = info

    def __getitem__(self, name: str) -> PlannerInfo:
        try:
            return self._items[name]
        except KeyError:
            raise OptionError("planner", name, f"unknown planner (have: {sorted(self._items)})")\
                from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)


PLANNERS = _Registry()

P = TypeVar("P")


def register_planner(name: str, summary: str, options: type,
                     capabilities: Capabilities | Callable[[Any], Capabilities] = Capabilities()
                     ) -> Callable[[type[P]], type[P]]:
    """Class decorator: register a planner class whose ``__init__`` takes one options object,
    with its :class:`Capabilities` (or a function of its options object giving them). The
    class gets ``name`` and a ``capabilities`` property read from the entry."""

    def deco(cls: type[P]) -> type[P]:
        info = PlannerInfo(name, summary, options,
                           lambda **kw: cls(make_options(options, **kw)),  # type: ignore[call-arg, arg-type]
                           capabilities)
        cls.name = name  # type: ignore[attr-defined]
        cls.capabilities = property(  # type: ignore[attr-defined]
            lambda self: info.capabilities(self.options))
        PLANNERS.add(info)
        return cls

    return deco


def capabilities_of(planner: Planner) -> Capabilities:
    """A planner object's capabilities (its registry entry's, for its options; the defaults
    for an unregistered object without a ``capabilities`` attribute)."""
    caps = getattr(planner, "capabilities", None)
    return caps if isinstance(caps, Capabilities) else Capabilities()


def default_budget(planner: Planner, *, max_iter: int | None = DEFAULT_MAX_ITER,
                   time_limit_s: float | None = None, time_budget_s: float | None = None
                   ) -> Budget:
    """The budget ``flypath plan`` and :func:`flypath.plan` give ``planner``: ``max_iter``
    iterations (and ``time_limit_s`` seconds), stopping at the first route unless the planner
    is ``anytime``; or, with ``time_budget_s``, improving the route until that time is spent."""
    if time_budget_s is not None:
        return Budget(max_iter=None, time_limit_s=time_budget_s, stop_at_first=False)
    return Budget(max_iter=max_iter, time_limit_s=time_limit_s,
                  stop_at_first=not capabilities_of(planner).anytime)


def refuse_unsupported(problem: Problem, planner: Planner,
                       reasons: Mapping[str, str] | None = None) -> None:
    """Raise :class:`OptionError` for a start or goal heading, or a start curvature, that the
    planner's capabilities say it cannot honour (``reasons``: why, by problem field, for the
    message)."""
    caps = capabilities_of(planner)
    name = getattr(planner, "name", type(planner).__name__)
    why = {k: f" ({v})" for k, v in (reasons or {}).items()}
    for key in ("start_heading", "start_curvature", "goal_heading"):
        value = getattr(problem, key)
        if value is None or (key == "start_curvature" and value == 0.0) or getattr(caps, key):
            continue
        if key == "start_curvature":
            raise OptionError(key, value, f"{name} starts routes with zero curvature"
                                          f"{why.get(key, '')}; use g2-bezier-rrt")
        raise OptionError(key, value, f"{name} cannot honour a {key.replace('_', ' ')}"
                                      f"{why.get(key, '')}; leave it unset or use g2-bezier-rrt")


def make_options(options_type: type, **kwargs: Any) -> Any:
    """Build an options dataclass, naming any unknown option."""
    names = {f.name for f in dataclasses.fields(options_type)}
    unknown = sorted(set(kwargs) - names)
    if unknown:
        raise OptionError(unknown[0], kwargs[unknown[0]],
                          f"unknown option for {options_type.__name__} (have: {sorted(names)})")
    return options_type(**kwargs)


def make_planner(name: str, **options: Any) -> Planner:
    """Build the registered planner ``name`` with ``options`` (see its options dataclass)."""
    return PLANNERS[name].factory(**options)


def normalize_rng(
    rng: int | np.random.Generator | np.random.SeedSequence | None,
) -> np.random.Generator:
    """``int | SeedSequence | Generator | None`` -> ``Generator`` (a Generator is used as is)."""
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, bool):
        raise OptionError("rng", rng, "expected an int seed, a SeedSequence or a Generator")
    return np.random.default_rng(rng)


# ----------------------------------------------------------------- helpers shared by planners


def endpoint_status(problem: Problem) -> tuple[PlanStatus, str] | None:
    """``INVALID_START`` / ``INVALID_GOAL`` with a message, or ``None`` when both are free."""
    world = problem.world
    if points_collide(world, problem.start):
        return (PlanStatus.INVALID_START,
                f"start {problem.start.tolist()} is outside the map or in an obstacle")
    if points_collide(world, problem.goal):
        return (PlanStatus.INVALID_GOAL,
                f"goal {problem.goal.tolist()} is outside the map or in an obstacle")
    return None


def empty_result(planner: str, status: PlanStatus, message: str, t_start: int,
                 options: dict[str, object]) -> PlanResult:
    """A result without a route (invalid start or goal)."""
    total = (time.perf_counter_ns() - t_start) * 1e-6
    return PlanResult(status=status, planner=planner, segments=np.zeros((0, 4, 2)),
                      timing=Timing(total, total, 0.0), options=options, message=message)


def no_route_message(budget: Budget, iterations: int, rejections: dict[str, int],
                     nodes: int, goal_attempts: int) -> str:
    shown = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in rejections.items())
    if budget.max_iter is not None and iterations >= budget.max_iter:
        budget_txt = f"{budget.max_iter} iterations"
    else:
        budget_txt = f"the time limit of {budget.time_limit_s} s ({iterations} iterations)"
    return (f"no route within {budget_txt}: rejected candidates: {shown}; "
            f"tree has {nodes} nodes; {goal_attempts} goal connections tried")
