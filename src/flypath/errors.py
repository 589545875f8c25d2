"""Exceptions. Expected planning failures are statuses (:class:`flypath.PlanStatus`), not errors."""

from __future__ import annotations

from typing import Any

__all__ = ["FlypathError", "ScenarioError", "OptionError"]


class FlypathError(Exception):
    """Base class of every error flypath raises on purpose."""


class ScenarioError(FlypathError, ValueError):
    """A scenario is malformed. ``field`` is the path of the bad field (``obstacles[2].radius``),
    ``value`` the offending value.

    Examples
    --------
    >>> str(ScenarioError("obstacles[2].radius", -1, "must be > 0"))
    'obstacles[2].radius: must be > 0 (got -1)'
    """

    def __init__(self, field: str, value: Any, message: str) -> None:
        self.field = field
        self.value = value
        self.message = message
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{field}: {message} (got {shown})")


class OptionError(FlypathError, ValueError):
    """A planner option or budget is out of range; names the option and the value."""

    def __init__(self, option: str, value: Any, message: str) -> None:
        self.option = option
        self.value = value
        super().__init__(f"{option}: {message} (got {value!r})")
