"""``flypath view``: a scene with routes and flights as one self-contained HTML map page
(:mod:`flypath.plotting.html`; docs/view.md)."""

from __future__ import annotations

import argparse
from typing import Any

from flypath.cli.common import EXIT_OK, printable

DEFAULT_HTML = "view.html"
"""The page written without ``--html``, in the working directory."""


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "view", help="draw a scene, routes and flights as one HTML map page (no network)",
        description="Write one self-contained HTML page (inline SVG, style and script: it opens "
                    "without network) drawing a scene's obstacles, margins, no-fly zones and "
                    "pop-ups, and each route or flight given, coloured per file (or per DRONE), "
                    "with pan, zoom and a readout of the segment under the pointer. Without a "
                    "scenario, the scene is the one the first route or flight file names.")
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="a scenario file or bundled scene name (at most one), route files "
                        "('flypath plan --out'), flight files ('flypath fly --out'); "
                        "DRONE=FILE labels a route or flight with its drone id")
    p.add_argument("--html", default=DEFAULT_HTML, metavar="OUT",
                   help=f"the page to write (default {DEFAULT_HTML})")
    p.add_argument("--title", default=None, help="the page's title (default: flypath: SCENE)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from flypath.plotting.html import load_view, write_view

    view = load_view(list(args.files))
    page = write_view(args.html, view, title=args.title)
    geo = "lat/lon readout" if page.geographic else "no geo origin"
    routes = f"{page.routes} route" + ("" if page.routes == 1 else "s")
    print(f"wrote {printable(page.path)}: {printable(view.scenario.name)}, {page.obstacles} "
          f"obstacles, {routes} ({page.segments} segments), {geo}, "
          f"{page.bytes / 1024:.0f} KiB, no network needed")
    return EXIT_OK
