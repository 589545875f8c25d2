"""Pure, vectorised geometry over numpy arrays."""

from flypath.geometry import bezier

__all__ = ["bezier"]
