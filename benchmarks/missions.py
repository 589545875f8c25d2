"""Missions from the default route of every bundled scene and of a 1 km city: the flown
polyline's distance from the route, the waypoint count against uniform sampling, each mission
file read back equal to what was written, and the verification gate. Writes
docs/results/missions.md.

    python benchmarks/missions.py [--out docs/results/missions.md]
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from pathlib import Path

import numpy as np

from flypath.cli import main
from flypath.export import LocalFrame, build_mission, waypoints
from flypath.geometry import bezier
from flypath.metrics import path_metrics
from flypath.mission import (
    PLAN_ITEM_KEYS,
    PLAN_KEYS,
    PLAN_MISSION_KEYS,
    mission_difference,
    read_plan,
    read_wpl,
    write_plan,
    write_wpl,
)
from flypath.path import read_path
from flypath.trajectory import SpeedLimits
from flypath.vehicle import get_vehicle
from flypath.world import bundled_scenario_names

TOL = 0.05
LIMITS = SpeedLimits.for_vehicle(get_vehicle())
ORIGIN = LocalFrame(47.3769, 8.5417)


def _dist_to_polyline(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    a, d = poly[:-1], np.diff(poly, axis=0)
    out = np.full(pts.shape[0], np.inf)
    for i in range(0, pts.shape[0], 2000):  # bounded memory
        p = pts[i:i + 2000, None, :]
        t = np.clip(((p - a) * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-300), 0, 1)
        out[i:i + 2000] = np.hypot(*(p - a - t[..., None] * d).transpose(2, 0, 1)).min(axis=1)
    return out


def _plan_keys_ok(path: Path) -> bool:
    plan = json.loads(path.read_text())
    m = plan["mission"]
    return set(PLAN_KEYS) <= set(plan) and set(PLAN_MISSION_KEYS) <= set(m) and all(
        set(PLAN_ITEM_KEYS) <= set(it) and len(it["params"]) == 7 for it in m["items"])


def measure(name: str, route: Path, work: Path) -> dict:
    segs = read_path(route).segments
    dense = bezier.evaluate(segs, np.linspace(0, 1, 1001)).reshape(-1, 2)
    row: dict = {"scene": name, "segments": int(segs.shape[0])}
    for autopilot in ("px4", "ardupilot"):
        m = build_mission(segs, ORIGIN, alt=30.0, tolerance=TOL, autopilot=autopilot,
                          limits=LIMITS)  # as flypath export: the default vehicle's profile
        write_plan(m.items, work / "m.plan", autopilot=autopilot, cruise_speed=10.0,
                   hover_speed=10.0)
        write_wpl(m.items, work / "m.waypoints")
        row[f"{autopilot}_plan_equal"] = mission_difference(read_plan(work / "m.plan"),
                                                            m.items) is None
        row[f"{autopilot}_wpl_equal"] = mission_difference(read_wpl(work / "m.waypoints"),
                                                           m.items) is None
        row[f"{autopilot}_plan_keys"] = _plan_keys_ok(work / "m.plan")
    row["items"] = len(m.items)
    row["speed_items"] = sum(it.command == 178 for it in m.items)
    row["waypoints"] = len(m.waypoints)
    row["poly_dev_m"] = float(_dist_to_polyline(dense, m.waypoints).max())
    row["corner_bound_m"] = float(m.corner_bound.max())
    row["flown_bound_m"] = row["poly_dev_m"] + row["corner_bound_m"]
    row["old_count"] = len(waypoints(segs, TOL))
    met = path_metrics(segs)
    kappa = max(met.kappa_max, 1e-9)  # uniform chords of sagitta <= tol on the tightest turn
    chord = math.sqrt(8 * TOL / kappa) if kappa > 1e-6 else met.length_m
    row["uniform_count"] = int(math.ceil(met.length_m / chord)) + 1
    row["length_m"] = met.length_m
    row["v_cmd"] = f"{m.speeds.min():g}-{m.speeds.max():g}"
    row["wpnav_cm"] = round(100 * (m.wpnav_radius_m or 0))
    return row


def gate(work: Path) -> list[str]:
    bad = work / "bad.json"
    main(["plan", "medium", "--planner", "rrt-global-bezier", "--seed", "673228719",
          "--out", str(bad), "--no-plot"])
    bad = work / "bad.failed.json"
    refused = main(["export", str(bad), "--origin", "47.3769,8.5417", "--out",
                    str(work / "bad.plan")])
    written_before = (work / "bad.plan").exists()
    override = main(["export", str(bad), "--origin", "47.3769,8.5417", "--out",
                     str(work / "bad.plan"), "--allow-unverified"])
    return [f"- `flypath plan medium --planner rrt-global-bezier --seed 673228719` "
            f"(reported colliding): `flypath export` exits **{refused}**, file written: "
            f"{written_before}; with `--allow-unverified` it exits **{override}** and the file "
            f"is written: {(work / 'bad.plan').exists()} (warning on stderr)."]


def run(out: Path) -> None:
    with tempfile.TemporaryDirectory() as d:
        work = Path(d)
        rows = []
        scenes = [(n, n) for n in bundled_scenario_names()]
        assert main(["generate", "city", "--size", "1000", "--out", str(work / "city.json")]) == 0
        scenes.append(("city 1 km", str(work / "city.json")))
        for label, scene in scenes:
            route = work / "r.json"
            assert main(["plan", scene, "--out", str(route), "--no-plot"]) == 0, label
            rows.append(measure(label, route, work))
        lines = gate(work)
    write(out, rows, lines)


def write(out: Path, rows: list[dict], gate_lines: list[str]) -> None:
    head = ("| scene | length m | waypoints | old export (tol) | uniform | max dist polyline "
            "m | corner bound m | flown bound m | items | speed items | v cmd m/s | "
            "WPNAV_RADIUS cm | .plan = written (px4/ardupilot) | WPL = written | plan keys |")
    text = [
        "# Missions: tolerance, waypoint counts, round trips, the gate",
        "",
        "Generated by `python benchmarks/missions.py` (the default route, `flypath plan SCENE`, "
        f"of every bundled scene and of `flypath generate city --size 1000`; export tolerance "
        f"{TOL} m, altitude 30 m, end `land`).",
        "",
        "- *waypoints*: the mission's route waypoints, sampled at tolerance/2 (start and goal "
        "included); *old export (tol)*: the previous export's count (adaptive at the full "
        "tolerance, no corner allowance); *uniform*: equal chords short enough that the "
        "tightest turn's sagitta stays within the tolerance (`ceil(L / sqrt(8 tol / "
        "kappa_max)) + 1`).",
        "- *max dist polyline*: the largest distance of 1001 curve samples per segment from the "
        "waypoint polyline; *corner bound*: the largest `r sin(theta) / 2` (how far an "
        "autopilot that turns within its acceptance radius can leave the polyline); *flown "
        "bound*: their sum, to compare with the tolerance.",
        "- *= written*: the file read back (WPL by pymavlink's `MAVWPLoader`, .plan by its "
        "JSON) is the written list of mission items (positions to 1e-9 degrees, parameters "
        "to 1e-6); *plan keys*: every key QGroundControl requires of a plan, its mission and "
        "each item is there.",
        "",
        head,
        "|" + "---|" * (head.count("|") - 1),
    ]
    for r in rows:
        text.append(
            f"| {r['scene']} | {r['length_m']:.1f} | {r['waypoints']} | {r['old_count']} | "
            f"{r['uniform_count']} | {r['poly_dev_m']:.4f} | {r['corner_bound_m']:.4f} | "
            f"{r['flown_bound_m']:.4f} | {r['items']} | {r['speed_items']} | {r['v_cmd']} | "
            f"{r['wpnav_cm']} | {r['px4_plan_equal']}/{r['ardupilot_plan_equal']} | "
            f"{r['px4_wpl_equal']}/{r['ardupilot_wpl_equal']} | "
            f"{r['px4_plan_keys'] and r['ardupilot_plan_keys']} |")
    text += ["", "## The gate", "", *gate_lines, ""]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(text))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/results/missions.md"))
    run(ap.parse_args().out)
