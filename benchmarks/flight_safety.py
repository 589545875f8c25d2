"""Flights that try to fool the exit code: fast, short-sighted, and obstacles that appear on the
aircraft. Counts the flights that exit 0 while their flown route touches an obstacle (must be 0).

    python benchmarks/flight_safety.py --seeds 5 --out docs/results/flight-safety.md

Each flight is ``flypath fly`` in process (``flypath.cli.main``), so the exit status is the
command's own. Cases:

- the bundled ``popup`` scene at speeds 5, 20, 100 and 400 m/s with sensor ranges 0.1, 1 and
  15 m, both re-planning planners, ``--seeds`` seeds each;
- obstacles that appear on the aircraft: ``popup`` with its events replaced by circles centred
  on the first planned route (at 30 % and 60 % of its length, radius 3 m), each detected when
  the aircraft reaches its centre (``detected_at``) with a 0.1 m sensor, so that it is inside
  the obstacle when it learns of it.

A flight "touches" when the file's exact verification of the flown route (every obstacle, the
pop-ups included) says it collides.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from flypath.cli import main as flypath
from flypath.geometry import bezier
from flypath.planners import Problem, make_planner
from flypath.world import bundled_scenario

PLANNERS = ("flyable", "g2-bezier-rrt")
SPEEDS = (5.0, 20.0, 100.0, 400.0)
SENSORS = (0.1, 1.0, 15.0)


def _on_route_scene(folder: Path) -> Path:
    """popup with its events replaced by obstacles on the first planned route."""
    scene = bundled_scenario("popup")
    route = make_planner("flyable").solve(Problem.from_scenario(scene)).segments
    ts = np.linspace(0.0, 1.0, 200)
    pts = bezier.evaluate(route, ts).reshape(-1, 2)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    data = scene.to_dict()
    events = []
    for share in (0.3, 0.6):
        c = pts[int(np.searchsorted(s, share * s[-1]))].tolist()
        events.append({"type": "obstacle_appears", "detected_at": c,
                       "obstacle": {"type": "circle", "center": c, "radius": 3.0}})
    data["events"] = events
    data["name"] = "popup-on-the-aircraft"
    path = folder / "on_route.json"
    path.write_text(json.dumps(data))
    return path


def _fly(argv: list[str], folder: Path) -> tuple[int, bool, str]:
    """(exit status, flown route collides, status) of one ``flypath fly``."""
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        code = flypath(argv + ["--no-plot", "--out", str(folder / "f.json")])
    name = "f.json" if code == 0 else "f.failed.json"
    rec = json.loads((folder / name).read_text())
    (folder / name).unlink()
    v = rec.get("verification")
    return code, bool(v and v["collides"]), str(rec["status"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    folder = Path(tempfile.mkdtemp(prefix="flypath-flight-safety-"))
    on_route = _on_route_scene(folder)
    rows: list[tuple[str, int, int, int, int]] = []  # case, flights, exit 0, collided, both
    cases = [(f"popup, {p}, {v:g} m/s, sensor {r:g} m", ["fly", "popup", "--planner", p,
                                                          "--speed", str(v),
                                                          "--sensor-range", str(r)])
             for p in PLANNERS for v in SPEEDS for r in SENSORS]
    cases += [(f"obstacles on the aircraft, {p}, {v:g} m/s",
               ["fly", str(on_route), "--planner", p, "--speed", str(v), "--sensor-range",
                "0.1"])
              for p in PLANNERS for v in SPEEDS]
    for name, base in cases:
        out = [_fly(base + ["--seed", str(seed)], folder) for seed in range(args.seeds)]
        rows.append((name, len(out), sum(c == 0 for c, _, _ in out),
                     sum(col for _, col, _ in out), sum(c == 0 and col for c, col, _ in out)))
        print(f"{name}: {rows[-1][1:]}", flush=True)
    total = [sum(r[i] for r in rows) for i in range(1, 5)]
    lines = ["# Flights that try to fool the exit code", "",
             f"`python benchmarks/flight_safety.py --seeds {args.seeds}` ({os.cpu_count()} "
             "cores). *exit 0*: the flight reached the goal and its flown route passed the exact "
             "check; *collided*: the flown route touches an obstacle (pop-ups included); *both*: "
             "must be 0.", "",
             "| case | flights | exit 0 | collided | exit 0 and collided |",
             "|---|---:|---:|---:|---:|"]
    lines += [f"| {n} | {a} | {b} | {c} | {d} |" for n, a, b, c, d in rows]
    lines += ["| **all** | " + " | ".join(f"**{t}**" for t in total) + " |", ""]
    text = "\n".join(lines)
    print(text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    return 0 if total[3] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
