"""Planner options given as text (``-o KEY=VALUE``, ``--samples 40``, specs
``NAME:key=value``), typed by the planner's options dataclass, and the options that have a
command-line flag of their own.

    >>> parse_options("bezier-rrt", {"samples": "40", "continuity": "c1"})
    {'samples': 40, 'continuity': 'c1'}
    >>> flag("goal_bias")
    '--goal-bias'

Values take the field types of the options dataclass (``int``, ``float``, ``bool``, ``str``,
``Literal[...]``, ``X | None``); the dataclass's own validation then runs when the planner is
built. Every error is an :class:`~flypath.errors.OptionError` naming the bad key.
"""

from __future__ import annotations

import dataclasses
import math
import re
import textwrap
import types
import typing
from collections.abc import Mapping
from typing import Any

from flypath.errors import OptionError
from flypath.planners.base import PLANNERS

__all__ = ["OPTION_FLAGS", "flag", "option_types", "parse_value", "format_value",
           "parse_options", "OptionDoc", "describe_options"]

OPTION_FLAGS: dict[str, str] = {
    "samples": "N: sample points per segment are k/N, k=0..N (default 30)",
    "step": "d_max: largest extension (m, default 20)",
    "continuity": "bezier-rrt: joint continuity, c2 (the paper, default) or c1",
    "c2_formula": "bezier-rrt: C2 rule, corrected (Q2 = P1-4P2+4P3) or paper (P1-5P2+5P3)",
    "goal_bias": "probability of sampling the goal (default 0)",
    "backend": "segment-check implementation: auto, numba or numpy (default auto)",
    "check": "Bezier planners: segment check, sampled or certified (bezier-rrt default "
             "sampled, g2-bezier-rrt default certified)",
}
"""Planner options with a flag of their own in ``flypath plan`` (:func:`flag`), with the flag's
help; every other option is given as ``-o KEY=VALUE``. The benchmark's reproduction commands
use the same table."""


def flag(option: str) -> str:
    """The command-line flag of a planner option (``goal_bias`` -> ``--goal-bias``)."""
    return "--" + option.replace("_", "-")


@dataclasses.dataclass(frozen=True)
class OptionDoc:
    """One planner option as ``flypath planners`` lists it."""

    name: str
    default: str
    type_text: str
    text: str


def describe_options(name: str) -> list[OptionDoc]:
    """The options of the registered planner ``name``: default (as ``-o KEY=VALUE`` takes it),
    type and the first sentence of its entry in the options class's ``Attributes`` section."""
    cls = PLANNERS[name].options_type
    docs = _attribute_docs(cls.__doc__ or "")
    out = []
    for f in dataclasses.fields(cls):
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        type_text, text = docs.get(f.name, ("", ""))
        out.append(OptionDoc(f.name, format_value(default), type_text, text))
    return out


def _attribute_docs(doc: str) -> dict[str, tuple[str, str]]:
    """``name -> (type, first sentence)`` from a numpydoc ``Attributes`` section (an entry
    ``a, b : type`` describes both)."""
    lines = textwrap.dedent("\n".join(doc.splitlines()[1:])).splitlines()
    out: dict[str, tuple[str, str]] = {}
    names: list[str] = []
    for line in lines:
        head = re.fullmatch(r"([A-Za-z_][\w, ]*?) : (.+)", line.rstrip())
        if head and not line.startswith(" "):
            names = [n.strip() for n in head.group(1).split(",")]
            for n in names:
                out[n] = (head.group(2).strip(), "")
        elif names and line.startswith(" ") and line.strip():
            for n in names:
                t, text = out[n]
                out[n] = (t, f"{text} {line.strip()}".strip())
        elif not line.strip() or not line.startswith(" "):
            names = []
    return {n: (t, _first_sentence(text)) for n, (t, text) in out.items()}


def _first_sentence(text: str) -> str:
    text = text.replace("``", "").replace(":mod:", "").replace(":func:", "")
    m = re.match(r"(.+?\.)(\s|$)", text)
    return m.group(1) if m else text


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



def parse_options(name: str, texts: Mapping[str, str]) -> dict[str, Any]:
    """Option texts typed for the registered planner ``name``; an option it does not have is
    an :class:`OptionError` naming it and the planner's options."""
    types_ = option_types(name)
    out: dict[str, Any] = {}
    for key, text in texts.items():
        if key not in types_:
            raise OptionError(key, text, f"unknown option for planner {name!r} "
                                         f"(have: {', '.join(types_)})")
        out[key] = parse_value(key, text, types_[key])
    return out
