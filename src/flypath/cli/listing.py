"""``flypath planners`` and ``flypath scenes``: what is registered and what is bundled."""

from __future__ import annotations

import argparse
import json
from typing import Any

from flypath import formats
from flypath.cli.common import EXIT_OK, printable
from flypath.planners import PLANNERS, Capabilities
from flypath.planners.options import describe_options
from flypath.world import bundled_scenario, bundled_scenario_names


def add_parser(sub: Any) -> None:
    p = sub.add_parser("planners", help="list the registered planners: what each is, what it "
                                        "can do, and its options with their defaults")
    p.add_argument("name", nargs="*", help="only these planners (default: all)")
    p.add_argument("--short", action="store_true", help="one line per planner")
    p.set_defaults(run=planners)
    s = sub.add_parser("scenes", help="list the bundled scenes: size, obstacles, description")
    s.set_defaults(run=scenes)
    f = sub.add_parser("formats", help="the file formats flypath reads and writes, or one's "
                                       "JSON Schema (flypath formats scenario > s.schema.json)")
    f.add_argument("kind", nargs="?", choices=formats.KINDS, help="print this format's schema")
    f.set_defaults(run=show_formats)


def planners(args: argparse.Namespace) -> int:
    names = list(args.name) or list(PLANNERS)
    for name in names:
        PLANNERS[name]  # an unknown name is an OptionError naming the registered ones
    width = max(len(n) for n in names)
    for name in names:
        info = PLANNERS[name]
        print(f"{name:<{width}}  {info.summary}")
        if args.short:
            continue
        print(f"    can: {capability_text(info.capabilities())}")
        opts = describe_options(name)
        if opts:
            print("    options (-o KEY=VALUE, default shown):")
            w = max(len(o.name) + len(o.default) for o in opts) + 1
            for o in opts:
                print(f"      {f'{o.name}={o.default}':<{w}}  {o.text}")
        print()
    return EXIT_OK


def capability_text(c: Capabilities) -> str:
    """A planner's capabilities in words (one line)."""
    joints = {"none": "heading jumps at joints", "c1": "C1 joints",
              "g2": "G2 joints (heading and curvature continuous)"}[c.joints]
    checks = {"exact": "exact collision checks", "sampled": "sampled collision checks",
              "none": "unchecked smoothing"}[c.checks]
    parts = [checks, joints,
             "curvature within kappa_max" if c.bounds_curvature else "curvature not bounded"]
    headings = [w for w, ok in (("start", c.start_heading), ("goal", c.goal_heading)) if ok]
    if headings:
        parts.append(f"{' and '.join(headings)} heading")
    if c.start_curvature:
        parts.append("starts on a curve")
    if c.curvature_rate:
        parts.append("corners sized for the vehicle's jerk")
    parts.append("anytime (improves over its whole budget)" if c.anytime else "first route")
    parts.append("deterministic" if c.deterministic else "randomised (by --seed)")
    if c.complete:
        parts.append("says when no route exists")
    return "; ".join(parts)


def show_formats(args: argparse.Namespace) -> int:
    if args.kind:
        print(json.dumps(formats.schema(args.kind), indent=1))
        return EXIT_OK
    for kind in formats.KINDS:
        print(f"{formats.format_tag(kind):<24}  {formats.schema(kind)['title']}")
    return EXIT_OK


def scenes(args: argparse.Namespace) -> int:
    rows = []
    for name in bundled_scenario_names():
        sc = bundled_scenario(name)
        w, h = (float(b - a) for a, b in zip(sc.lo, sc.hi, strict=True))
        extra = f", {len(sc.events)} pop-up" if sc.events else ""
        rows.append((name, f"{w:g} m x {h:g} m", f"{len(sc.obstacles)} obstacles{extra}",
                     sc.description))
    widths = [max(len(r[i]) for r in rows) for i in range(3)]
    for r in rows:
        print(printable("  ".join(f"{c:<{widths[i]}}" for i, c in enumerate(r[:3]))
                        + f"  {r[3]}"))
    return EXIT_OK
