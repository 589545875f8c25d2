"""The one way flypath compiles its inner loops: :func:`kernel`, numba's ``njit`` with an
on-disk cache that notices a changed callee.

Inner loops are plain Python over floats and small arrays, decorated with :func:`kernel`. With
numba installed (a dependency) they are compiled on first use and cached on disk; without it they
run as the Python they are written in, with the same answers. ``fn.py_func`` (numba's name) is
the plain Python function in both cases, which the ``numpy`` backends and the reference tests
call.

Why a cache of our own making
    numba's cache keys a compiled function on the source of *its own* file. A kernel that calls
    a compiled function of another module (every check calls the grid queries of
    :mod:`flypath.spatial.grid`) is therefore loaded stale from the cache after that callee
    changes. Here every kernel module's cache is stamped with one digest of *all* the kernel
    modules (:data:`KERNEL_MODULES`): changing any of them recompiles all of them. The stamp is
    given through numba's cache-locator classes (the mechanism numba uses to choose where a
    cache lives); where that mechanism is not as expected (another numba version, or the user
    set ``NUMBA_CACHE_LOCATOR_CLASSES``), kernels compile with no cache on disk, which is slower
    to start but never stale.

Read-only installs
    Where no cache location is writable (a read-only package directory and home, no
    ``NUMBA_CACHE_DIR``), numba would refuse to decorate a cached function at import; there
    :func:`cache_usable` says no, the kernels of that module compile with no cache on disk, and
    :data:`UNCACHED` records the module for the command line to say so once.

Without compiling
    ``FLYPATH_JIT=off`` in the environment (read once, at import) gives the plain kernels without
    importing numba at all, as where it is not installed. The command line sets it for the small
    jobs that are faster that way (:mod:`flypath._warm` says which and why).
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import os
import sys
import types
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

from flypath._kernel_files import KERNEL_FILES, KERNEL_MODULES, jit_setting, kernel_digest

__all__ = ["HAVE_NUMBA", "CACHE_ON_DISK", "KERNEL_MODULES", "UNCACHED", "cache_folders", "kernel",
           "kernel_digest",
           "cache_usable", "first_compile"]

_FILES = KERNEL_FILES

F = TypeVar("F", bound=Callable[..., Any])


@functools.cache
def _family_stamp() -> bytes:
    return kernel_digest()


def _install_locators() -> bool:
    """Put cache locators for the kernel modules first in numba's list: the same places numba
    would use (``NUMBA_CACHE_DIR``, the module's ``__pycache__``, the user cache), stamped with
    :func:`kernel_digest`. False when numba's caching machinery is not as expected."""
    try:
        from numba.core import caching, config
    except ImportError:
        return False
    if getattr(config, "CACHE_LOCATOR_CLASSES", ""):
        return False  # the user chose locators: ours would not be asked
    impl = getattr(caching, "CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    found = [getattr(caching, n, None) or getattr(caching, "_" + n, None)
             for n in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")]
    if not isinstance(classes, list) or any(b is None for b in found):
        return False
    bases: list[type] = [b for b in found if b is not None]
    if any(getattr(c, "_flypath_family", False) for c in classes):
        return True

    class _Family:
        _flypath_family = True

        def get_source_stamp(self) -> bytes:
            return _family_stamp()

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            if os.path.abspath(py_file) not in _FILES:
                return None
            return super().from_function(py_func, py_file)  # type: ignore[misc]

    family = [type(f"Flypath{b.__name__.lstrip('_')}", (_Family, b), {}) for b in bases]
    classes[:0] = family
    return True


numba: Any = None
HAVE_NUMBA = False
if jit_setting() != "off":  # FLYPATH_JIT=off: the plain kernels, without even importing numba
    try:
        import numba

        HAVE_NUMBA = True
    except ImportError:  # pragma: no cover - numba is a dependency
        numba = None

_RTSYS: Any = None
if HAVE_NUMBA:
    try:
        from numba.core.runtime import rtsys as _RTSYS
    except ImportError:  # pragma: no cover - another numba: loads refresh as numba does
        _RTSYS = None

CACHE_ON_DISK = HAVE_NUMBA and _install_locators()
"""True when compiled kernels are cached on disk (stamped with :func:`kernel_digest`)."""


UNCACHED: set[str] = set()
"""Kernel modules (paths) compiled with no cache on disk because no cache location was
writable (see :func:`cache_usable`); empty when every kernel is cached."""


def _probe() -> None:  # pragma: no cover - never called: a function for the locators to look at
    pass


def cache_folders() -> list[str]:
    """numba's cache folders of the kernel modules (where their ``.nbi`` indexes are written),
    as the locators find them; empty without an on-disk cache."""
    if not CACHE_ON_DISK:
        return []
    from numba.core import caching

    folders = set()
    for path in sorted(_FILES):
        for cls in getattr(getattr(caching, "CacheImpl", None), "_locator_classes", []):
            try:
                locator = cls.from_function(_probe, path)
            except Exception:  # noqa: BLE001 - a locator that cannot tell is not a usable one
                continue
            if locator is not None:
                folders.add(locator.get_cache_path())
                break
    return sorted(folders)


@functools.cache
def cache_usable(py_file: str) -> bool:
    """True when numba finds a writable cache location for the functions of ``py_file``: asks
    the locators numba would ask (ours first), each of which tries to write where it would cache.
    """
    from numba.core import caching

    for cls in getattr(getattr(caching, "CacheImpl", None), "_locator_classes", []):
        try:
            if cls.from_function(_probe, py_file) is not None:
                return True
        except Exception:  # noqa: BLE001 - a locator that cannot tell is not a usable one
            continue
    return False


def _deep_call(fn: Callable[..., Any], *args: Any) -> Any:  # pragma: no cover - replaced below
    return fn(*args)


_DEEP_SLOTS = 1 << 16
"""Stack slots reserved by :func:`_deep` (512 KiB): CPython 3.11+ gets a 1 MiB chunk of its
frame stack for it, and the compiler's recursion runs in the rest of that chunk."""

_deep: Callable[..., Any] = _deep_call
if sys.implementation.name == "cpython" and sys.version_info >= (3, 11):
    _deep = types.FunctionType(_deep_call.__code__.replace(co_stacksize=_DEEP_SLOTS),
                               _deep_call.__globals__, "_deep")
_deep.__doc__ = """``fn(*args)`` from a frame that reserves :data:`_DEEP_SLOTS` stack slots.

Why: CPython 3.11+ keeps Python frames on a stack of 16 KiB chunks, each mapped when a call
crosses into it and unmapped as soon as it empties again. numba's compiler recurses deeply and
crosses chunk boundaries ~300 000 times for the first ``flypath plan`` (an ``mmap``/``munmap``
pair each: ~1.5-3 s of system time). A frame this large is given a chunk of its own of twice its
size, and the compile's frames fit in the free half: no chunk is mapped while it runs. Answers
do not change (only where frames live)."""


def _compile_deep(dispatcher: Any) -> Any:
    """Make a compile of ``dispatcher`` (numba calls ``_compile_for_args`` on a cache miss;
    nested compiles happen inside it) run in :func:`_deep`."""
    compile_for_args = dispatcher._compile_for_args

    def _compile_for_args(*args: Any, **kws: Any) -> Any:
        return _deep(compile_for_args, *args, **kws) if not kws else \
            compile_for_args(*args, **kws)

    dispatcher._compile_for_args = _compile_for_args
    return dispatcher


def _light_loads(dispatcher: Any) -> None:
    """Load ``dispatcher``'s cached code without numba's target refresh.

    numba's ``load_overload`` refreshes the target context before every cache load: it imports
    and installs all of numba's typing and lowering registries (~0.3 s; ~0.3 s more where scipy
    is installed, whose ``scipy.linalg`` numba's ``arraymath`` imports to look for BLAS). A load
    needs none of that, only the runtime (NRT) that the loaded code calls; a compile still
    refreshes (numba's compiler does it itself). Where numba's cache is not as expected, the
    cache is left as numba made it."""
    cache: Any = getattr(dispatcher, "_cache", None)
    load = getattr(cache, "_load_overload", None)
    guard = getattr(cache, "_guard_against_spurious_io_errors", None)
    if load is None or guard is None or _RTSYS is None:
        return

    def load_overload(sig: Any, target_context: Any) -> Any:
        _RTSYS.initialize(target_context)
        with guard():
            return load(sig, target_context)
        return None  # pragma: no cover - the guard swallowed an error (Windows only)

    cache.load_overload = load_overload


def kernel(fn: F | None = None, *, error_model: str = "python") -> Any:
    """Compile ``fn`` with numba (``nogil``, cached as the module docstring says); without
    numba, give ``fn`` back with ``fn.py_func = fn``. ``error_model="numpy"`` lets float
    division by zero give inf/NaN instead of raising."""

    def wrap(f: F) -> Any:
        cache = CACHE_ON_DISK
        if cache and not cache_usable(inspect.getfile(f)):
            cache = False
            UNCACHED.add(os.path.abspath(inspect.getfile(f)))
        compiled: Any = f if numba is None else \
            numba.njit(cache=cache, nogil=True, error_model=error_model)(f)
        if hasattr(compiled, "_compile_for_args"):
            _compile_deep(compiled)
            _light_loads(compiled)
        if not hasattr(compiled, "py_func"):  # no numba, or NUMBA_DISABLE_JIT=1
            compiled.py_func = f
        return compiled

    return wrap if fn is None else wrap(fn)


@contextlib.contextmanager
def first_compile(callback: Callable[[], None]) -> Iterator[None]:
    """Within the ``with`` block, call ``callback()`` once, when a flypath kernel starts
    compiling (a cache miss: the first run after installing or changing flypath; kernels loaded
    from the cache do not count). Without numba, nothing compiles and nothing is called."""
    if numba is None:
        yield
        return
    from numba.core import event

    called: list[bool] = []

    class _First(event.Listener):  # type: ignore[misc]
        def on_start(self, ev: Any) -> None:
            fn = getattr(ev.data.get("dispatcher"), "py_func", None)
            if not called and getattr(fn, "__module__", "").startswith("flypath."):
                called.append(True)
                callback()

        def on_end(self, ev: Any) -> None:
            pass

    listener = _First()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)
