"""3-D flights with pop-ups (``flypath fly --3d``): how often a flight reaches the goal with
its flown 3-D route verified and certified against every pop-up, on generated cities.

    python benchmarks/flight3d.py --seeds 0 1 2 3 4 5 6 7 8 9 --out docs/results/flight3d

Per city (``generate_city(1000, seed=s, heights=(5, 100))``, band 30-90 m, the city's start
and goal, the default vehicle and planner), the 3-D plan is made first
(``plan_3d(scene, profile="ramps")``, what ``fly_3d(..., profile="ramps")`` plans: the
cases below measure the ramps' flight, its climb planned at take-off and its descent where it
begins) and three pop-ups are put on it, unknown at take-off:

* **crane**: a mast of radius 3 m, 150 m tall, beside the planned route half-way (its centre
  4 m to the side: 1 m from the route, within the margin, the street left open): it reaches
  every cruise altitude, so the flight re-plans around it in the layer;
* **fence**: a low strip along the route flown with the crane alone (lower pop-ups do not change
  the horizontal flight), 1-4 m to its side (within the 2 m margin), from 40 m before its
  descent begins to 60 m after, 1 m taller than that descent at its far end (and 1 m below the
  cruise altitude less the margin, so that it stays out of the layer): seen before the
  descent begins, it must move the descent;
* **late**: the same, from 40 m to 70 m after the descent begins, on the seeds in
  ``--late-seeds`` only (a separate flight): seen after the descent began, the descent is
  re-planned from where it was seen (levelled off, then down again over what is known by
  then; the 3-D checks must pass).

Per flight: reached, the 3-D check and the certificate against every pop-up (and the flown
route's 3-D Bézier curve proven, ``certify_curve3d``), re-plans, where
each pop-up was seen against where the descent began, the descent's start moved by the fence,
the wall time. Writes ``runs.csv`` and ``summary.md``.

**profiles** (``--profiles``): per seed, the crane beside the route each profile plans
(``plan_3d(scene, profile=p)``: the taut one may fly another layer, around the roofs beside the
pads), flown with ``fly_3d(..., profile=p)`` for ``p`` = taut (``fly --3d --profile taut``:
the taut profile until a change ahead, then re-planned taut from there) and ramps (the
default), side by side: both
checks, the flown trip and 3-D length. Writes ``profiles.csv``.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from tqdm import tqdm

CRANE_OFFSET_M = 4.0
"""The crane's centre beside the route (m): its 3 m radius comes 1 m from the route, inside the
2 m margin, and leaves the street open."""
KEYS = ["seed", "case", "reached", "verified", "certified", "curve_certified", "collides",
        "jerk_across_max", "curve_jerk_bound", "kappa_tau_max", "replans",
        "turns_at_rest",
        "crane_seen_s", "popup_seen_s", "descent_planned_s", "descent_flown_s", "wall_s",
        "message"]


def _city(seed: int, events: list[dict[str, Any]]) -> Any:
    from flypath.world.generate import generate_city
    from flypath.world.scenario import load_scenario

    d = generate_city(1000, seed=seed, heights=(5.0, 100.0)).to_dict()
    d["altitude"] = {"min": 30, "max": 90}
    d["events"] = events
    return load_scenario(d)


def _strip(route: Any, a: float, b: float) -> list[list[float]]:
    from flypath.route3d import sample_route

    smp = sample_route(route, 200)
    keep = (smp.s >= a) & (smp.s <= b)
    g = shapely.LineString(smp.points[keep, :2]).offset_curve(2.5).buffer(
        1.5, cap_style="flat").simplify(0.2)
    return np.asarray(g.exterior.coords)[:-1].round(3).tolist()


def crane(route: Any) -> dict[str, Any]:
    """The crane on ``route`` half-way (module docstring)."""
    from flypath.route3d import sample_route

    smp = sample_route(route, 200)
    i = int(np.argmin(abs(smp.s - 0.5 * smp.s[-1])))
    tangent = smp.points[i + 1, :2] - smp.points[i - 1, :2]
    side = np.array([-tangent[1], tangent[0]]) / np.linalg.norm(tangent)
    centre = smp.points[i, :2] + CRANE_OFFSET_M * side
    return {"type": "obstacle_appears", "obstacle": {
        "type": "circle", "center": centre.round(3).tolist(), "radius": 3.0, "height": 150.0}}


def low(route: Any, case: str, margin: float) -> dict[str, Any]:
    """The fence or the late pop-up along the flown ``route`` (module docstring)."""
    begins = float(route.profile.s[-2])
    a, b = (begins - 40.0, begins + 60.0) if case == "fence" else (begins + 40.0, begins + 70.0)
    top = min(float(route.profile.at(b)) + 1.0, route.cruise_m - margin - 1.0)
    return {"type": "obstacle_appears", "obstacle": {
        "type": "polygon", "points": _strip(route, a, b), "height": round(top, 2)}}


def fly(seed: int, case: str, events: list[dict[str, Any]]) -> dict[str, Any]:
    from flypath.replanning.flight3d import fly_3d

    t0 = time.perf_counter()
    f = fly_3d(_city(seed, events), profile="ramps")
    row: dict[str, Any] = {"seed": seed, "case": case, "wall_s": time.perf_counter() - t0,
                           "reached": f.flight is not None and f.flight.reached}
    if f.flight is not None:
        row["replans"] = len(f.flight.joins)
        row["turns_at_rest"] = sum(bool(j.get("at_rest")) for j in f.flight.joins)
        row["message"] = f.flight.message
    if f.route is not None and f.verification is not None and f.certificate is not None:
        row.update(verified=f.verification.ok, certified=f.certificate.ok,
                   curve_certified=f.curve_certificate is not None and f.curve_certificate.ok,
                   collides=f.verification.collides,
                   jerk_across_max=f.verification.jerk_across_max,
                   curve_jerk_bound=None if f.curve_certificate is None
                   else f.curve_certificate.jerk_across_bound,
                   kappa_tau_max=f.verification.kappa_tau_max,
                   descent_flown_s=float(f.route.profile.s[-2]))
    row["crane_seen_s"] = f.detected_s[0] if f.detected_s else None
    row["popup_seen_s"] = f.detected_s[1] if len(f.detected_s) > 1 else None
    return row


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    from flypath.plan3d import plan_3d
    from flypath.replanning.flight3d import fly_3d

    rows = []
    cases = [(s, c) for s in args.seeds for c in ("fence", "late")
             if c == "fence" or s in args.late_seeds]
    flown: dict[int, tuple[dict[str, Any], Any]] = {}
    for seed, case in tqdm(cases, desc="flights", unit="flight"):
        if seed not in flown:  # the crane alone: the horizontal flight the low pop-ups keep
            # the route fly --3d plans (the ramps: the taut profile's plan may go round the
            # roofs beside the pads, another horizontal route)
            mast = crane(plan_3d(_city(seed, []), profile="ramps").route)
            flown[seed] = mast, fly_3d(_city(seed, [mast]), profile="ramps")
        mast, alone = flown[seed]
        route = alone.route
        if route is None:
            said = "no flight" if alone.flight is None else \
                f"{alone.flight.status.value}: {alone.flight.message}"
            rows.append({"seed": seed, "case": case, "reached": False,
                         "message": f"with the crane alone: {said}"})
            continue
        row = fly(seed, case, [mast, low(route, case, _city(seed, []).safety_margin)])
        row["descent_planned_s"] = float(route.profile.s[-2])
        rows.append(row)
    return rows


PROFILE_KEYS = ["seed", "profile", "cruise_m", "replans", "verified", "certified",
                "curve_certified", "trip_s",
                "length_m", "wall_s"]


def profiles(seeds: list[int]) -> list[dict[str, Any]]:
    """The crane flights of each profile (module docstring)."""
    from flypath.plan3d import plan_3d
    from flypath.replanning.flight3d import fly_3d

    rows = []
    for seed, shape in tqdm([(s, p) for s in seeds for p in ("taut", "ramps")],
                            desc="profiles", unit="flight"):
        mast = crane(plan_3d(_city(seed, []), profile=shape).route)
        t0 = time.perf_counter()
        f = fly_3d(_city(seed, [mast]), profile=shape)
        row: dict[str, Any] = {"seed": seed, "profile": shape,
                               "wall_s": time.perf_counter() - t0}
        if f.route is not None and f.verification is not None and f.certificate is not None:
            flown = f.flown()
            row.update(cruise_m=f.route.cruise_m, verified=f.verification.ok,
                       certified=f.certificate.ok, trip_s=flown.trip_s,
                       curve_certified=f.curve_certificate is not None
                       and f.curve_certificate.ok,
                       length_m=flown.length_m,
                       replans=len(f.flight.joins) if f.flight is not None else None)
        rows.append(row)
    return rows


def profiles_summary(rows: list[dict[str, Any]]) -> list[str]:
    lines = ["", "## Taut against ramps (`--profiles`): the crane beside each one's route", "",
             "| profile | flights | verified and certified | its 3-D Bézier curve proven "
             "| re-plans (median) | trip (median, s) | 3-D length (median, m) "
             "| wall (median, s) |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for shape in ("taut", "ramps"):
        sel = [r for r in rows if r["profile"] == shape]
        ok = [r for r in sel if r.get("verified") and r.get("certified")]

        def med(key: str, rs: list[dict[str, Any]] = ok) -> float:
            return statistics.median([r[key] for r in rs]) if rs else float("nan")

        curve = sum(bool(r.get("curve_certified")) for r in sel)
        lines.append(f"| {shape} | {len(sel)} | {len(ok)} | {curve} | {med('replans'):.0f} | "
                     f"{med('trip_s'):.1f} | {med('length_m'):.0f} | "
                     f"{statistics.median([r['wall_s'] for r in sel]):.1f} |")
    pairs = [(a, b) for a in rows for b in rows if a["seed"] == b["seed"]
             and a["profile"] == "taut" and b["profile"] == "ramps"
             and a.get("trip_s") and b.get("trip_s")]
    if pairs:
        trip = statistics.median([a["trip_s"] / b["trip_s"] for a, b in pairs])
        length = statistics.median([a["length_m"] / b["length_m"] for a, b in pairs])
        faster = sum(a["trip_s"] < b["trip_s"] for a, b in pairs)
        lines += ["", f"Taut / ramps, same seed: trip {trip:.3f}, 3-D length {length:.3f} "
                      f"(medians); the taut flight faster on {faster} of {len(pairs)}."]
    return lines


def summary(rows: list[dict[str, Any]], argv: list[str], wall: float) -> str:
    lines = ["# 3-D flights with pop-ups", "",
             f"`python benchmarks/flight3d.py {' '.join(argv)}` ({platform.machine()}, "
             f"{os.cpu_count()} cores, Python {platform.python_version()}; {wall:.0f} s). "
             "See the script's docstring for the cases.", "",
             "| case | flights | reached | verified and certified in 3-D "
             "| its 3-D Bézier curve proven | re-plans (median) "
             "| turned on the spot (stopped short of the crane) "
             "| pop-up seen before the descent began | descent moved later (median, m) "
             "| wall (median, s) |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for case in ("fence", "late"):
        sel = [r for r in rows if r["case"] == case]
        if not sel:
            continue
        ok = sum(bool(r.get("verified") and r.get("certified")) for r in sel)
        before = sum(r.get("popup_seen_s") is not None and r.get("descent_planned_s")
                     is not None and r["popup_seen_s"] < r["descent_planned_s"] for r in sel)
        moved = [r["descent_flown_s"] - r["descent_planned_s"] for r in sel
                 if r.get("descent_flown_s") is not None
                 and r.get("descent_planned_s") is not None]
        curve = sum(bool(r.get("curve_certified")) for r in sel)
        lines.append(f"| {case} | {len(sel)} | {sum(bool(r['reached']) for r in sel)} | {ok} | "
                     f"{curve} | "
                     f"{statistics.median([r.get('replans', 0) for r in sel]):.0f} | "
                     f"{sum(r.get('turns_at_rest', 0) > 0 for r in sel)} | {before} | "
                     f"{statistics.median(moved):.1f} | "
                     f"{statistics.median([r.get('wall_s', 0.0) for r in sel]):.1f} |" if moved else
                     f"| {case} | {len(sel)} | – | – | – | – | – | – | – | – |")
    flown = [r for r in rows if r.get("jerk_across_max") is not None]
    if flown:
        worst = max(flown, key=lambda r: r["jerk_across_max"])
        lines += ["", f"The jerk across the osculating plane (`v^3 K tau`, flown with each "
                      f"route's speed profile), largest: {worst['jerk_across_max']:.2f} m/s^3 "
                      f"measured, {max(r.get('curve_jerk_bound') or 0.0 for r in flown):.2f} "
                      f"proven on the curves (the vehicle's `j_max` "
                      f"{_vehicle_jerk():g}); `K tau` itself up to "
                      f"{max(r['kappa_tau_max'] for r in flown):.2f} 1/m^2."]
    lines += ["", "Per flight: `runs.csv`. A **late** pop-up is seen after the descent began: "
              "the descent is re-planned from there (levelled off, down again beyond what is "
              "known by then); *descent moved later* is where the flown descent's last "
              "stretch begins against the planned one's.", "",
              "Not reached:", "", *([f"- seed {r['seed']} ({r['case']}): {r.get('message')}"
                                     for r in rows if not r.get("reached")] or ["None."]), "",
              "Reached but not verified and certified:", "",
              *([f"- seed {r['seed']} ({r['case']}): verified {r.get('verified')}, certified "
                 f"{r.get('certified')}, curve proven {r.get('curve_certified')}, collides "
                 f"{r.get('collides')}, jerk across the plane {r.get('jerk_across_max')} m/s^3"
                 for r in rows if r.get("reached")
                 and not (r.get("verified") and r.get("certified"))] or ["None."]), ""]
    return "\n".join(lines)


def _vehicle_jerk() -> float:
    from flypath.vehicle import load_vehicle

    return float(load_vehicle(None).j_max)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    ap.add_argument("--late-seeds", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--out", default="docs/results/flight3d")
    ap.add_argument("--profiles", action="store_true",
                    help="also fly the crane with the taut profile and the ramps, side by side")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = run(args)
    with (out / "runs.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=KEYS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) for k in KEYS})
    extra: list[str] = []
    if args.profiles:
        both = profiles(args.seeds)
        with (out / "profiles.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=PROFILE_KEYS)
            w.writeheader()
            for r in both:
                w.writerow({k: r.get(k) for k in PROFILE_KEYS})
        extra = profiles_summary(both)
    text = summary(rows, argv, time.perf_counter() - t0) + "\n".join(extra) + "\n"
    (out / "summary.md").write_text(text, encoding="utf-8")
    print(text)
    fence = [r for r in rows if r["case"] == "fence"]
    return 0 if all(r.get("verified") and r.get("certified") for r in fence) else 1


if __name__ == "__main__":
    raise SystemExit(main())
