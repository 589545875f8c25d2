"""The files flypath's compiled kernels come from, their digest, and the ``FLYPATH_JIT``
setting: what both :mod:`flypath._jit` (which compiles) and :mod:`flypath._warm` (which decides,
before anything compiles, which kernels a command-line run uses) need. Imports nothing."""

from __future__ import annotations

import hashlib
import os

__all__ = ["JIT_ENV", "KERNEL_MODULES", "KERNEL_FILES", "kernel_digest", "jit_setting"]

JIT_ENV = "FLYPATH_JIT"
"""Environment variable: ``on`` compiled kernels always (compiling them in the run when they are
not cached), ``off`` never (numba is not even imported), unset or ``auto``: the command line
chooses per run (:mod:`flypath._warm`), the library compiles."""

KERNEL_MODULES = (
    "spatial/grid.py",
    "spatial/visibility.py",
    "spatial/navmesh.py",
    "spatial/meshcut.py",
    "checking/_kernels.py",
    "checking/_certified_impl.py",
    "checking/lines.py",
    "planners/theta_rrt.py",
)
"""Every module (relative to the package) that defines functions with
:func:`flypath._jit.kernel`; a test keeps this list complete."""

_PACKAGE = os.path.dirname(os.path.abspath(__file__))
KERNEL_FILES = frozenset(os.path.join(_PACKAGE, *m.split("/")) for m in KERNEL_MODULES)
"""The kernel modules' absolute paths."""


def kernel_digest(files: frozenset[str] | None = None) -> bytes:
    """SHA-256 over the contents of the kernel modules (sorted by path): the stamp of numba's
    cache (:mod:`flypath._jit`) and of the warm mark."""
    h = hashlib.sha256()
    for path in sorted(KERNEL_FILES if files is None else files):
        h.update(path.encode())
        with open(path, "rb") as fh:
            h.update(fh.read())
    return h.digest()


def jit_setting() -> str:
    """``FLYPATH_JIT`` read: ``on``, ``off`` or ``auto`` (unset, empty or any other value)."""
    value = os.environ.get(JIT_ENV, "").strip().lower()
    if value in ("on", "1", "yes", "true"):
        return "on"
    if value in ("off", "0", "no", "false"):
        return "off"
    return "auto"
