"""The ``flypath`` command line: thin; parses, calls the library, prints.

One module per subcommand (``add_parser(sub)`` declares it, ``run(args)`` runs it); the flag
groups they share are defined once in :mod:`flypath.cli.common`.

Exit status: 0 success (a route found *and* verified collision-free on exact geometry, a flight
that reached the goal, a simulation flown to the goal, a file written), 1 no verified route (none
within the budget, or the exact check found a collision: the record is then written as
``NAME.failed.json``) / a flight that did not reach the goal / a simulated flight that lost
control, touched an obstacle or ended away from the goal, 2 bad input (one line naming it).
Outputs are written whole or not at all.

Nothing that compiles is imported before :func:`main` has asked :func:`flypath._warm.choose_kernels`
whether this run uses the compiled kernels or the plain ones.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import sys
from collections.abc import Sequence
from typing import TextIO

from flypath import __version__, _warm
from flypath.errors import FlypathError

__all__ = ["main", "build_parser", "EXIT_OK", "EXIT_NO_PATH", "EXIT_BAD_INPUT"]

EXIT_OK, EXIT_NO_PATH, EXIT_BAD_INPUT = 0, 1, 2
"""Exit statuses (the module docstring); :mod:`flypath.cli.common` has the same."""

COMMANDS = {
    "plan": "plan", "plan3d": "plan3d", "planners": "listing", "scenes": "listing",
    "formats": "listing", "export": "export", "upload": "mavlink", "download": "mavlink",
    "import": "import_map",
    "fly": "fly", "shortest": "shortest", "generate": "generate", "simulate": "simulate",
    "bench": "bench", "view": "view", "matrix": "matrix", "tour": "tour",
}
"""Each subcommand and the module of :mod:`flypath.cli` that declares it, in the order
``flypath --help`` lists them."""


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The command line's parser. With ``argv`` starting with a subcommand, only that command's
    module is imported and declared (a command runs without importing the others: ~0.05-0.1 s
    at every start); otherwise every command, for the help and the errors that list them."""
    from flypath.cli.common import Parser

    parser = Parser(prog="flypath", description="Flyable route planning for delivery drones.",
                    epilog="Exit status: 0 done and verified, 1 no verified route / flight did "
                           "not reach the goal, 2 bad input. 'flypath COMMAND --help' for a "
                           "command's options.")
    parser.add_argument("--version", action="version", version=f"flypath {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    word = argv[0] if argv else None
    names = [COMMANDS[word]] if word in COMMANDS else list(dict.fromkeys(COMMANDS.values()))
    for name in names:
        importlib.import_module(f"flypath.cli.{name}").add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``) and return its exit status.
    Only as the process's entry point (``argv`` not given: the ``flypath`` script, ``python -m
    flypath``) does it choose the kernels the run uses (:mod:`flypath._warm`); called from
    Python with ``argv``, it leaves them as the caller's process has them (compiled)."""
    words = sys.argv[1:] if argv is None else list(argv)
    plain = _warm.choose_kernels(words) if argv is None else ""
    parser = build_parser(words)
    args = parser.parse_args(words)
    if args.command is None:  # bare `flypath`: what it can do
        parser.print_help()
        return EXIT_OK
    args.argv = words
    no_cache_notice()
    try:
        with compile_notice():
            status = int(args.run(args))
    except (FlypathError, OSError) as exc:
        from flypath.cli.common import printable

        print(f"flypath: error: {printable(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if plain == "cold" and _warm.start_warmup():
        print(WARMUP_NOTICE, file=sys.stderr, flush=True)
    return status


WARMUP_NOTICE = ("flypath: this run used the plain kernels (same routes) while the compiled "
                 "ones are not built yet; building them in the background for larger jobs "
                 "(once, 30-40 s of CPU; FLYPATH_JIT=on compiles in the run instead)")


NO_CACHE_NOTICE = ("flypath: no writable cache location for the compiled kernels (read-only "
                   "install and home?): they compile on every run; set NUMBA_CACHE_DIR to a "
                   "writable folder to keep them")
_SAID_NO_CACHE: list[bool] = []


def no_cache_notice(stream: TextIO | None = None) -> None:
    """Say once per process, on stderr, that the kernels have no on-disk cache (a read-only
    install: :data:`flypath._jit.UNCACHED`), so that every run's compile wait is explained."""
    from flypath._jit import UNCACHED

    if UNCACHED and not _SAID_NO_CACHE:
        _SAID_NO_CACHE.append(True)
        print(NO_CACHE_NOTICE, file=sys.stderr if stream is None else stream, flush=True)


COMPILE_NOTICE = ("flypath: compiling the planning kernels for this machine (once, about 20 s; "
                  "cached after)...")


def compile_notice(stream: TextIO | None = None) -> contextlib.AbstractContextManager[None]:
    """Say once, on a terminal, when a flypath kernel starts compiling (a cache miss: the first
    run after installing or upgrading), so that the wait is not a silent one. Kernels loaded
    from the cache say nothing; neither does anything when ``stream`` is not a terminal."""
    from flypath._jit import first_compile

    out = sys.stderr if stream is None else stream
    if not out.isatty():
        return contextlib.nullcontext()
    return first_compile(lambda: print(COMPILE_NOTICE, file=out, flush=True))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
