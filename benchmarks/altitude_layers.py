"""Flying over buildings: routes in the layer at a cruise altitude against routes around every
building, on generated cities with heights.

    python benchmarks/altitude_layers.py --out docs/results/altitude-layers

Cities: ``flypath generate city --size 1000 --heights 5,100 --seed s`` (seeds 0-19 by default:
buildings 5-100 m tall, drawn uniformly after the layout), the city's own start and goal, the
default planner (``flyable``, seed 0) and vehicle (``delivery-quad``). Per city:

* **walls**: the route around every building (what the planners did before heights: a scene
  without heights, or no ``--altitude``);
* **at z** for z = 30, 45, 60, 75, 90 m (the band of the issue, 30-90 m): the route in the
  layer at z (``Scenario.at_altitude``: the buildings whose height plus the 2 m margin is below
  z are flown over), exactly verified against that layer (``verify_path``).

Reported per altitude: routes found and verified, the horizontal length (median, and over the
walls route of the same city), the flight time of the jerk-limited speed profile, and a
**whole-trip time** that adds the vertical legs the layer needs and the route does not contain:
a vertical climb above the start from the ground to z at 3 m/s and a descent above the goal at
1.5 m/s (PX4's ``MPC_Z_V_AUTO_UP`` and ``MPC_Z_V_AUTO_DN`` defaults; the walls route is taken at
the band's lowest altitude, 30 m). Writes ``runs.csv``, ``summary.md`` and ``layers.png``.
"""

from __future__ import annotations

import argparse
import csv
import platform
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

ALTITUDES = (30.0, 45.0, 60.0, 75.0, 90.0)
CLIMB_MPS, DESCENT_MPS = 3.0, 1.5
WALLS_AT_M = 30.0
"""The altitude the walls route is flown at (the band's lowest) for its whole-trip time."""


def _one(scene: Any, altitude: float | None) -> dict[str, Any]:
    import flypath
    from flypath.checking import verify_path
    from flypath.geometry import bezier
    from flypath.trajectory import SpeedLimits, speed_profile
    from flypath.vehicle import get_vehicle

    layer = scene if altitude is None else scene.at_altitude(altitude)
    t0 = time.perf_counter()
    res = flypath.plan(layer)
    took = time.perf_counter() - t0
    row: dict[str, Any] = {"altitude": "walls" if altitude is None else altitude,
                           "flown_over": len(scene.obstacles) - len(layer.obstacles),
                           "found": res.success, "plan_s": took}
    if not res.success:
        return row
    verified = not verify_path(layer.world(), res.segments).collides
    flight = speed_profile(res.segments, SpeedLimits.for_vehicle(get_vehicle())).duration_s
    z = WALLS_AT_M if altitude is None else altitude
    row.update(verified=verified, length_m=float(bezier.arc_length(res.segments).sum()),
               flight_s=flight, trip_s=flight + z / CLIMB_MPS + z / DESCENT_MPS)
    return row


def _rows(seeds: list[int], size: float) -> list[dict[str, Any]]:
    from flypath.world.generate import generate_city

    rows = []
    cases = [(s, a) for s in seeds for a in (None, *ALTITUDES)]
    scenes: dict[int, Any] = {}
    for seed, alt in tqdm(cases, desc="routes", unit="route"):
        if seed not in scenes:
            scenes[seed] = generate_city(size, seed=seed, heights=(5.0, 100.0))
        rows.append({"seed": seed, **_one(scenes[seed], alt)})
    walls = {r["seed"]: r for r in rows if r["altitude"] == "walls"}
    for r in rows:
        w = walls[r["seed"]]
        if r.get("length_m") and w.get("length_m"):
            r["length_vs_walls"] = r["length_m"] / w["length_m"]
            r["trip_vs_walls"] = r["trip_s"] / w["trip_s"]
    return rows


def _summary(rows: list[dict[str, Any]], seeds: list[int], size: float, wall_s: float) -> str:
    def med(key: str, sel: list[dict[str, Any]]) -> str:
        vals = [r[key] for r in sel if r.get(key) is not None]
        return f"{statistics.median(vals):.3f}" if vals else "–"

    lines = ["# Routes over buildings: the layer at a cruise altitude against walls", "",
             f"`python benchmarks/altitude_layers.py --out docs/results/altitude-layers` "
             f"({len(seeds)} cities of {size:g} m, seeds {seeds[0]}-{seeds[-1]}, buildings 5-100 "
             f"m tall; {platform.machine()}, Python {platform.python_version()}; {wall_s:.0f} s "
             f"in all). See the script's docstring for what each column is.", "",
             "| altitude | buildings flown over (median) | found / verified | length (m) | "
             "length / walls | profile flight (s) | whole trip (s) | trip / walls | "
             "planning (s) |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for alt in ("walls", *ALTITUDES):
        sel = [r for r in rows if r["altitude"] == alt]
        found = sum(bool(r["found"]) for r in sel)
        ver = sum(bool(r.get("verified")) for r in sel)
        over = statistics.median(r["flown_over"] for r in sel)
        label = "walls (no heights)" if alt == "walls" else f"{alt:g} m"
        lines.append(f"| {label} | {over:g} | {found}/{len(sel)} / {ver} | "
                     f"{med('length_m', sel)} | {med('length_vs_walls', sel)} | "
                     f"{med('flight_s', sel)} | {med('trip_s', sel)} | "
                     f"{med('trip_vs_walls', sel)} | {med('plan_s', sel)} |")
    best = []
    for s in seeds:
        sel = [r for r in rows if r["seed"] == s and r.get("trip_s") is not None]
        if sel:
            best.append(min(sel, key=lambda r: r["trip_s"])["altitude"])
    counts = {a: best.count(a) for a in ("walls", *ALTITUDES)}
    lines += ["", "Fastest whole trip per city: " + ", ".join(
        f"{'walls' if a == 'walls' else f'{a:g} m'} {n}" for a, n in counts.items() if n), "",
        "![layers](layers.png)", ""]
    return "\n".join(lines)


def _figure(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = ["walls", *[f"{a:g}" for a in ALTITUDES]]
    keys = ["walls", *ALTITUDES]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for ax, key, title in ((axes[0], "length_vs_walls", "horizontal length / walls route"),
                           (axes[1], "trip_vs_walls", "whole trip time / walls route")):
        data = [[r[key] for r in rows if r["altitude"] == k and r.get(key) is not None]
                for k in keys]
        ax.boxplot(data, tick_labels=labels)
        ax.axhline(1.0, color="0.5", linestyle="--", linewidth=0.8)
        ax.set_xlabel("cruise altitude (m)")
        ax.set_title(title)
    fig.suptitle("1 km cities of 5-100 m buildings: the layer at a cruise altitude, "
                 "default planner and vehicle")
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(20)))
    ap.add_argument("--size", type=float, default=1000.0)
    ap.add_argument("--out", default="docs/results/altitude-layers")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = _rows(args.seeds, args.size)
    keys = ["seed", "altitude", "flown_over", "found", "verified", "length_m", "length_vs_walls",
            "flight_s", "trip_s", "trip_vs_walls", "plan_s"]
    with open(out / "runs.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r.get(k), float) else r.get(k, ""))
                        for k in keys})
    text = _summary(rows, args.seeds, args.size, time.perf_counter() - t0)
    (out / "summary.md").write_text(text, encoding="utf-8")
    _figure(rows, out / "layers.png")
    print(text)
    return 0 if all(r.get("verified", True) for r in rows if r["found"]) and np.all(
        [r["found"] for r in rows]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
