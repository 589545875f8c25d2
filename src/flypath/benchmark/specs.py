"""Planner specs: a registered planner name with options, written ``NAME[:key=value,...]``.

    >>> spec = parse_spec("bezier-rrt:continuity=c1,samples=40")
    >>> spec.name, dict(spec.options)
    ('bezier-rrt', {'samples': 40, 'continuity': 'c1'})
    >>> str(spec)
    'bezier-rrt:samples=40,continuity=c1'
    >>> spec == parse_spec("bezier-rrt:samples=40,continuity=c1")
    True

Values are typed by the field types of the planner's options dataclass (``int``, ``float``,
``bool``, ``str``, ``Literal[...]``, ``X | None``), and the options are built once so the
dataclass's own validation runs; every error is an :class:`~flypath.errors.OptionError` naming the
bad key (or the planner). The canonical string (:meth:`PlannerSpec.__str__`) lists the given
options in the dataclass's field order, so equal specs print equally; it is the ``planner`` column
of the benchmark's tables.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from flypath.errors import OptionError
from flypath.planners import PLANNERS, make_options
from flypath.planners.options import format_value, option_types, parse_value

__all__ = [
    "PlannerSpec",
    "parse_spec",
    "parse_planner_list",
    "all_planner_specs",
    "option_types",
    "parse_value",
    "format_value",
    "PAPER_ORDER",
]

PAPER_ORDER = (
    "rrt",
    "rrt-global-bezier",
    "rrt-piecewise-bezier",
    "rrt-star",
    "theta-rrt",
    "rrt-star-fn",
    "bezier-rrt:continuity=c2",
    "bezier-rrt:continuity=c1",
)
"""The rows of the paper's Table 1 in its order, then our C1 variant; ``all`` lists these first
(those that are registered), then every other registered planner."""


@dataclass(frozen=True, eq=False)
class PlannerSpec:
    """A planner name and the options given to it (only those given; the rest are defaults)."""

    name: str
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        info = PLANNERS[self.name]  # unknown planner -> OptionError naming it
        order = [f.name for f in dataclasses.fields(info.options_type)]
        unknown = sorted(set(self.options) - set(order))
        if unknown:
            raise OptionError(
                unknown[0], self.options[unknown[0]],
                f"unknown option for planner {self.name!r} (have: {', '.join(order)})",
            )
        ordered = {k: self.options[k] for k in order if k in self.options}
        object.__setattr__(self, "options", types.MappingProxyType(ordered))
        make_options(info.options_type, **ordered)  # the dataclass validates the values

    def __str__(self) -> str:
        if not self.options:
            return self.name
        return self.name + ":" + ",".join(f"{k}={format_value(v)}" for k, v in
                                          self.options.items())

    def __hash__(self) -> int:
        return hash(str(self))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, PlannerSpec) and str(self) == str(other)

    def __reduce__(self) -> tuple[Any, ...]:  # mapping proxies do not pickle
        return (PlannerSpec, (self.name, dict(self.options)))

    def with_options(self, **options: Any) -> PlannerSpec:
        """This spec with ``options`` added or replaced."""
        return PlannerSpec(self.name, {**self.options, **options})

    def accepts(self, key: str) -> bool:
        """True when the planner has an option ``key``."""
        return key in option_types(self.name)

    def make(self) -> Any:
        """The planner object (``make_planner(name, **options)``)."""
        return PLANNERS[self.name].factory(**self.options)

    def resolved_options(self) -> dict[str, Any]:
        """Every option value, defaults included."""
        opts = make_options(PLANNERS[self.name].options_type, **self.options)
        return {f.name: getattr(opts, f.name) for f in dataclasses.fields(opts)}


def parse_spec(text: str | PlannerSpec) -> PlannerSpec:
    """``"NAME[:k=v,k=v]"`` -> :class:`PlannerSpec` (see the module docstring)."""
    if isinstance(text, PlannerSpec):
        return text
    name, sep, rest = text.strip().partition(":")
    name = name.strip()
    if not name:
        raise OptionError("planner", text, "expected NAME[:key=value,...]")
    PLANNERS[name]
    types_ = option_types(name)
    options: dict[str, Any] = {}
    if sep and not rest.strip():
        raise OptionError("planner", text, "expected key=value options after ':'")
    for item in rest.split(",") if rest.strip() else []:
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise OptionError(key or "planner", text, f"expected key=value, got {item!r}")
        if key not in types_:
            raise OptionError(key, value, f"unknown option for planner {name!r} "
                                          f"(have: {', '.join(types_)})")
        if key in options:
            raise OptionError(key, value, "given twice")
        options[key] = parse_value(key, value.strip(), types_[key])
    return PlannerSpec(name, options)


def all_planner_specs() -> list[PlannerSpec]:
    """``--planners all``: every registered planner with its defaults, ``bezier-rrt`` as both
    continuity variants (``c2`` the paper's, ``c1``); the paper's rows first in its order."""
    specs: list[PlannerSpec] = []
    for text in PAPER_ORDER:
        if text.partition(":")[0] in PLANNERS:
            specs.append(parse_spec(text))
    for name in PLANNERS:
        if name != "bezier-rrt" and PlannerSpec(name) not in specs:
            specs.append(PlannerSpec(name))
    return specs


def parse_planner_list(items: str | Sequence[str]) -> list[PlannerSpec]:
    """Parse ``--planners``: ``all``, or specs separated by spaces or commas.

    A comma-separated piece that holds ``=`` but no ``:`` continues the previous spec's options,
    so ``rrt,bezier-rrt:continuity=c1,samples=40,rrt-star`` is three planners.
    """
    parts: Iterable[str] = [items] if isinstance(items, str) else items
    pieces = [p.strip() for part in parts for p in part.split(",") if p.strip()]
    if pieces == ["all"]:
        return all_planner_specs()
    texts: list[str] = []
    for p in pieces:
        if p == "all":
            raise OptionError("planners", p, "'all' cannot be combined with other planners")
        if "=" in p and ":" not in p:
            if not texts or ":" not in texts[-1]:
                raise OptionError(p.partition("=")[0], p, "an option needs a planner before it "
                                  "(NAME:key=value)")
            texts[-1] += "," + p
        else:
            texts.append(p)
    if not texts:
        raise OptionError("planners", items, "no planner given")
    specs: list[PlannerSpec] = []
    for t in texts:
        s = parse_spec(t)
        if s not in specs:
            specs.append(s)
    return specs
