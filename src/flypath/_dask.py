"""Connecting to a Dask cluster, as the commands that run on one do (``--scheduler``): one
place for the missing extra, the TLS address rule and a refused connection, each a one-line
:class:`~flypath.errors.OptionError`."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

from flypath.errors import OptionError

__all__ = ["dask_client"]


@contextlib.contextmanager
def dask_client(scheduler: str | Any, security: Any = None) -> Iterator[tuple[Any, Any]]:
    """``(distributed, client)`` for ``scheduler``: an address (connected here and closed on
    leaving, with ``security`` for a ``tls://`` one) or a ready ``distributed.Client`` (used
    as it is, left open)."""
    try:
        import distributed
    except ImportError:
        raise OptionError("scheduler", scheduler,
                          "running on a Dask cluster needs the 'distributed' extra: "
                          "pip install 'flypath[distributed]'") from None
    own = isinstance(scheduler, str)
    try:
        if own and security is not None and not scheduler.startswith("tls://"):
            raise OptionError("scheduler", scheduler,
                              "with TLS certificates the address must be tls://HOST:PORT")
        client: Any = (distributed.Client(scheduler, timeout="20s", security=security)
                       if own else scheduler)
    except (OSError, TimeoutError) as exc:
        raise OptionError("scheduler", scheduler, f"cannot connect: {exc}") from None
    try:
        yield distributed, client
    finally:
        if own:
            client.close()
