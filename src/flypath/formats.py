"""The file formats flypath reads and writes, as JSON Schemas shipped with the package.

=============  ============================  =========================================
kind           written by                    read by
=============  ============================  =========================================
``scenario``   ``generate``, ``import``      every command that takes a SCENARIO
``route``      ``plan --out``                ``export``, ``upload``, ``simulate``
``flight``     ``fly --out``                 (you)
``simulation`` ``simulate --out``            (you)
``bench-run``  ``bench`` (``runs.csv`` row)  (you)
=============  ============================  =========================================

Each file carries ``"format": "flypath-KIND/N"`` (``N`` = :data:`VERSIONS`); a file without it is
version 1, so files written before the field existed keep loading. A file of a newer version, or
of another kind, is refused in one line that says so. :func:`schema` gives a schema as data (for
an editor or another tool), :func:`violation` checks data against it. The schemas state the
structure (keys, types, ranges); what a schema cannot state (a polygon that crosses itself, a
start inside an obstacle) the loaders check after it (:mod:`flypath.world.scenario`).

Validation uses fastjsonschema, which compiles a schema to Python once per process: a
11 000-building city validates in about 0.3 s where the reference ``jsonschema`` took 10 s.
"""

from __future__ import annotations

import functools
import json
import re
from collections.abc import Callable
from importlib import resources
from typing import Any

__all__ = ["KINDS", "VERSIONS", "format_tag", "schema", "violation", "describe",
           "format_problem"]

VERSIONS = {"scenario": 1, "route": 1, "flight": 1, "simulation": 1, "bench-run": 1}
"""The version of each format this flypath writes and the newest it reads."""
KINDS = tuple(VERSIONS)

_TAG = re.compile(r"^flypath-([a-z-]+)/([0-9]+)$")


def format_tag(kind: str) -> str:
    """``"flypath-route/1"``: the ``format`` value flypath writes for ``kind``."""
    return f"flypath-{kind}/{VERSIONS[kind]}"


@functools.cache
def schema(kind: str) -> dict[str, Any]:
    """The JSON Schema (draft-07) of ``kind``, as shipped in ``flypath/data/schemas``."""
    if kind not in VERSIONS:
        raise ValueError(f"no format {kind!r} (have: {', '.join(KINDS)})")
    res = resources.files("flypath") / "data" / "schemas" / f"{kind}.schema.json"
    data: dict[str, Any] = json.loads(res.read_text(encoding="utf-8"))
    return data


@functools.cache
def _validator(kind: str) -> Callable[[Any], Any]:
    import fastjsonschema

    return fastjsonschema.compile(schema(kind))  # type: ignore[no-any-return]


def format_problem(kind: str, data: Any) -> str | None:
    """Why ``data``'s ``format`` field is not one this flypath reads as ``kind`` (``None``: it
    is, or there is none)."""
    if not isinstance(data, dict) or "format" not in data:
        return None
    tag = data["format"]
    m = _TAG.match(tag) if isinstance(tag, str) else None
    if m is None:
        return f"expected 'flypath-{kind}/N', got {tag!r}"
    other, version = m.group(1), int(m.group(2))
    if other != kind:
        return f"this is a flypath {other} file, not a {kind} file"
    if version > VERSIONS[kind] or version < 1:
        return (f"written in {tag}, which this flypath does not read (it reads {kind} files "
                f"up to {format_tag(kind)}: upgrade flypath)")
    return None


def violation(kind: str, data: Any) -> tuple[str, Any, str] | None:
    """The first place where ``data`` breaks the schema of ``kind``: ``(field, value,
    reason)`` with the field written as flypath's errors write it (``obstacles[2].radius``;
    ``""`` for the whole document), or ``None`` when it conforms."""
    import fastjsonschema

    try:
        _validator(kind)(data)
    except fastjsonschema.JsonSchemaValueException as exc:
        name = exc.name or "data"
        field = name[5:] if name.startswith("data.") else ("" if name == "data" else name)
        return _said(field, exc)
    return None


def describe(found: tuple[str, Any, str]) -> str:
    """A :func:`violation` as one line: ``segments[0][1]: must be array (got 'x')``."""
    field, value, reason = found
    if value is None and reason == "missing required key":
        return f"{field}: {reason}"
    shown = repr(value)
    return f"{field}: {reason} (got {shown[:77] + '...' if len(shown) > 80 else shown})"


def _said(field: str, exc: Any) -> tuple[str, Any, str]:
    """A schema error in flypath's words: a missing or unknown key is named as a field."""
    value, definition = exc.value, exc.definition if isinstance(exc.definition, dict) else {}
    prefix = f"{field}." if field else ""
    if exc.rule == "required" and isinstance(value, dict):
        missing = [k for k in definition.get("required", []) if k not in value]
        if missing:
            return f"{prefix}{missing[0]}", None, "missing required key"
    if exc.rule == "additionalProperties" and isinstance(value, dict):
        known = definition.get("properties", {})
        unknown = sorted(k for k in value if k not in known)
        if unknown:
            return (f"{prefix}{unknown[0]}", value[unknown[0]],
                    f"unknown key (allowed: {', '.join(known)})")
    name = exc.name or "data"
    reason = exc.message[len(name):].strip() if exc.message.startswith(name) else exc.message
    return field or "<document>", value, reason or exc.message

