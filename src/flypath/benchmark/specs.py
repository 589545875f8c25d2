"""Planner specs: a registered planner name with options, written ``NAME[:key=value,...]``.

    >>> spec = parse_spec("bezier-rrt:samples=40,continuity=c1")
    >>> spec.name, dict(spec.options)
    ('bezier-rrt', {'continuity': 'c1', 'samples': 40})
    >>> str(spec)
    'bezier-rrt:continuity=c1,samples=40'

Values are typed by the field types of the planner's options dataclass (``int``, ``float``,
``bool``, ``str``, ``Literal[...]``, ``X | None``), and the options are built once so the
dataclass's own validation runs; every error is an :class:`~flypath.errors.OptionError` naming the
bad key (or the planner). The canonical string (:meth:`PlannerSpec.__str__`) lists the given
options in the dataclass's field order, so equal specs print equally; it is the ``planner`` column
of the benchmark's tables.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from flypath.errors import OptionError
from flypath.planners import PLANNERS, make_options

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


def option_types(name: str) -> dict[str, Any]:
    """Option name -> resolved type annotation for the registered planner ``name``."""
    cls = PLANNERS[name].options_type
    hints = typing.get_type_hints(cls)
    return {f.name: hints.get(f.name, str) for f in dataclasses.fields(cls)}


_TRUE = {"true", "yes", "on", "1"}
_FALSE = {"false", "no", "off", "0"}
_NONE = {"none", "null"}


def parse_value(key: str, text: str, tp: Any) -> Any:
    """Convert ``text`` to the annotation ``tp``; :class:`OptionError` naming ``key`` if it
    does not fit."""
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        choices = typing.get_args(tp)
        for c in choices:
            try:
                if parse_value(key, text, type(c)) == c:
                    return c
            except OptionError:
                continue
        raise OptionError(key, text, f"must be one of {', '.join(map(format_value, choices))}")
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if type(None) in args and text.strip().lower() in _NONE:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return parse_value(key, text, a)
            except OptionError as exc:
                errors.append(str(exc))
        raise OptionError(key, text, "does not fit " + " or ".join(
            getattr(a, "__name__", str(a)) for a in args))
    if tp is bool:
        low = text.strip().lower()
        if low in _TRUE:
            return True
        if low in _FALSE:
            return False
        raise OptionError(key, text, "must be true or false")
    if tp is int:
        try:
            return int(text)
        except ValueError:
            raise OptionError(key, text, "must be an integer") from None
    if tp is float:
        try:
            x = float(text)
        except ValueError:
            raise OptionError(key, text, "must be a number") from None
        if not math.isfinite(x):
            raise OptionError(key, text, "must be a finite number")
        return x
    if tp is str or tp is Any:
        return text
    raise OptionError(key, text, f"options of type {tp!r} cannot be given in a spec")


def format_value(value: Any) -> str:
    """Inverse of :func:`parse_value` in spec strings (``True`` -> ``true``, ``20.0`` -> ``20``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "none"
    if isinstance(value, float):
        return f"{value:g}" if float(f"{value:g}") == value else repr(value)
    return str(value)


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
