"""Writing output files whole or not at all.

Every file flypath writes (route, flight, simulation, scenario, mission, figure, CSV) goes through
:func:`atomic_open` or :func:`atomic_savefig`: the content is written to a temporary file beside
the target and renamed onto it only when writing succeeded, so a failure (an exception, a full
disk, an interrupted run) leaves any previous file of that name exactly as it was, and a reader
never sees half a file.
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from flypath.errors import ScenarioError
from flypath.limits import check_limit, limit

__all__ = ["atomic_open", "atomic_path", "atomic_write_text", "atomic_savefig", "failed_name",
           "parse_json", "read_regular"]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[str]:
    """A temporary file name beside ``path``, with its suffix, for a writer that takes a name
    (an animation writer, say): renamed onto ``path`` when the ``with`` block ends without an
    exception, removed otherwise."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix,
                               dir=target.parent if str(target.parent) else ".")
    os.close(fd)
    try:
        yield tmp
        _keep_mode(target, tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", *,
                newline: str | None = None) -> Iterator[IO[Any]]:
    """``open(path, mode)`` that replaces ``path`` only when the ``with`` block ends without an
    exception (``mode`` ``"w"`` or ``"wb"``): :func:`atomic_path`, flushed to disk first."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open writes whole files: mode 'w' or 'wb', got {mode!r}")
    text = {} if "b" in mode else {"encoding": "utf-8", "newline": newline}
    with atomic_path(path) as tmp, open(tmp, mode, **text) as fh:  # type: ignore[call-overload]
        yield fh
        fh.flush()
        os.fsync(fh.fileno())


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all."""
    with atomic_open(path) as fh:
        fh.write(text)


def atomic_savefig(fig: Any, path: str | os.PathLike[str], **kwargs: Any) -> None:
    """``fig.savefig(path, **kwargs)`` whole or not at all (the temporary file has ``path``'s
    suffix, so matplotlib chooses the same format)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **kwargs)


def parse_json(text: str) -> Any:
    """``json.loads`` for files a user hands flypath: a ``ValueError`` with one line for text
    that is not JSON, a key given twice in one object (JSON leaves it open; flypath refuses
    rather than silently keep the last), or nesting too deep to read. ``NaN`` and
    ``Infinity`` tokens parse (as floats), so that the validation can name their field."""
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates)
    except RecursionError:
        raise ValueError("nested too deeply to read") from None


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a device"),
          (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket"))


def read_regular(path: str | os.PathLike[str], field: str = "<file>") -> bytes:
    """The bytes of the regular file ``path``, refused in one :class:`ScenarioError` (naming
    ``field``) when it is missing, not a regular file (a FIFO would block the reader forever,
    a device such as ``/dev/zero`` never ends, a directory is not a file) or larger than the
    ``file_bytes`` limit (:mod:`flypath.limits`). Opened without blocking and checked again on
    the open file, so that a path swapped after the first look is refused too."""
    try:
        kind = os.stat(path).st_mode
        if stat.S_ISREG(kind):
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
            with os.fdopen(fd, "rb") as fh:
                st = os.fstat(fh.fileno())
                kind = st.st_mode
                if stat.S_ISREG(kind):
                    check_limit("file_bytes", st.st_size, field=field, error=ScenarioError,
                                shown=f"{os.fspath(path)}: {st.st_size} bytes")
                    data = fh.read(int(limit("file_bytes")) + 1)
                    check_limit("file_bytes", len(data), field=field, error=ScenarioError,
                                shown=f"{os.fspath(path)}: more than {len(data) - 1} bytes")
                    return data
    except FileNotFoundError:
        raise ScenarioError(field, os.fspath(path), "no such file") from None
    except OSError as exc:
        raise ScenarioError(field, os.fspath(path), f"cannot read: {exc.strerror}") from None
    what = next((name for test, name in _KINDS if test(kind)), "not a plain file")
    raise ScenarioError(field, os.fspath(path), f"not a regular file ({what})")


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"key {key!r} given twice in one object")
        out[key] = value
    return out


def failed_name(path: str | os.PathLike[str]) -> str:
    """The name an output gets when what it holds did not succeed: ``route.json`` ->
    ``route.failed.json`` (so a failure never takes the place of a good result)."""
    p = Path(path)
    return str(p.with_name(f"{p.stem}.failed{p.suffix}"))


def _keep_mode(target: Path, tmp: str) -> None:
    """Give the new file the permissions a plain ``open(..., "w")`` would: those of the file it
    replaces, else the default (``mkstemp`` makes it private)."""
    try:
        mode = target.stat().st_mode & 0o7777
    except OSError:
        mode = 0o666 & ~_umask()
    os.chmod(tmp, mode)


def _umask() -> int:
    """The process's umask, read without changing it (Linux ``/proc``; else the usual 022)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    return 0o022
