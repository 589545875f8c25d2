"""The fixed-wing's flight check in wind: a steady wind against the same wind with gusts, and
the path loop's bandwidth, on the default planner's routes for the ``fixed-wing`` preset.

    python benchmarks/fixed_wing_wind.py --out docs/results/fixed-wing-wind.md

Per scene (bundled ``low`` and ``medium``), twice: keeping only the scene's margin (0 for the
bundled scenes: the preset with ``clearance_m`` 0) and keeping the preset's clearance (as
``flypath plan``), ``flyable`` (5000 iterations, seed 0) plans the route
(``Problem.from_scenario(..., kappa_max, turn_jerk)``), and
:func:`flypath.sim.fixed_wing.simulate_fixed_wing` flies it in still air, in a steady 5 m/s
wind to 135° and in the same wind with 1 m/s gusts (seed 0: the wind of
``benchmarks/vehicle_flights.py``). Then the gusty flight again with the cross-track loop at
1.0, 1.3 and 1.6 rad/s (``kp = w^2``, ``kd = 1.7 w``, ``ki`` scaled with ``w^3``; the model's
own gains are about 0.7 rad/s), to show what a tighter loop buys: the model's :data:`GAINS`
are changed for those flights only and put back.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from flypath.planners import Budget, Problem, make_planner
from flypath.sim import Wind
from flypath.sim import fixed_wing as fw
from flypath.trajectory import SpeedLimits, speed_profile
from flypath.vehicle import Vehicle, get_vehicle
from flypath.world import bundled_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from vehicle_flights import toppra_time  # noqa: E402  (the script beside this one)

SCENES = ("low", "medium")
WINDS = {"still air": None, "steady 5 m/s to 135 deg": (5.0, 0.0),
         "5 m/s to 135 deg + 1 m/s gusts": (5.0, 1.0)}
LOOPS_RAD_S = (1.0, 1.3, 1.6)


def _fly(segments, world, vehicle, wind):  # type: ignore[no-untyped-def]
    w = None if wind is None else Wind(wind[0], 135.0, gust=wind[1], seed=0)
    res = fw.simulate_fixed_wing(segments, world, vehicle=vehicle, wind=w)
    status = "passed" if res.passed else ", ".join(res.failures)
    return (f"{res.cross_track_max_m:.3f} | {res.cross_track_tolerance_m:g} | "
            f"{res.min_clearance_m:.2f} | {res.tilt_max_deg:.1f} | {status}")


def _rows(name: str, vehicle: Vehicle, keeps: str) -> list[str]:
    """The flights of one scene's route for ``vehicle`` (planned keeping the larger of the
    scene's margin and its clearance, as ``flypath plan`` does)."""
    scene = bundled_scenario(name)
    scene = scene.with_safety_margin(vehicle.margin_for(scene.safety_margin))
    problem = Problem.from_scenario(scene, kappa_max=vehicle.kappa_max,
                                    turn_jerk=vehicle.turn_jerk)
    route = make_planner("flyable").solve(problem, budget=Budget(max_iter=5000), rng=0)
    head = f"| {name} | {keeps} ({scene.safety_margin:g} m)"
    if not route.success:
        return [f"{head} | – | – | – | – | no route | – | – | – | – |"]
    t_jerk = speed_profile(route.segments, SpeedLimits.for_vehicle(vehicle)).duration_s
    head += f" | {t_jerk:.2f} | {t_jerk / toppra_time(route.segments, vehicle)[0]:.3f}"
    world, own, out = scene.world(0.0), dict(fw.GAINS), []
    for label, wind in WINDS.items():
        out.append(f"{head} | {label} | the model's (~0.7 rad/s) | "
                   f"{_fly(route.segments, world, vehicle, wind)} |")
    for w in LOOPS_RAD_S:
        fw.GAINS.update(kp=w * w, kd=2 * 0.85 * w, ki=own["ki"] * (w / 0.7) ** 3)
        try:
            cell = _fly(route.segments, world, vehicle, WINDS[list(WINDS)[2]])
        finally:
            fw.GAINS.clear()
            fw.GAINS.update(own)
        out.append(f"{head} | {list(WINDS)[2]} | {w:g} rad/s | {cell} |")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="also write the tables as Markdown here")
    args = ap.parse_args(argv)
    preset = get_vehicle("fixed-wing")
    rows = ["| scene | route keeps | jerk-limited flight (s) | over toppra's v+a | wind | path "
            "loop | cross-track max (m) | tolerance (m) | min clearance (m) | max bank (deg) | "
            "check |", "|---|---|---:|---:|---|---|---:|---:|---:|---:|---|"]
    for name in SCENES:
        rows += _rows(name, dataclasses.replace(preset, clearance_m=0.0), "the scene's margin")
        rows += _rows(name, preset, "the preset's clearance")
    text = "\n".join([
        "# The fixed-wing in wind: steady wind against gusts, and the path loop", "",
        "`python benchmarks/fixed_wing_wind.py --out docs/results/fixed-wing-wind.md`: the "
        "`fixed-wing` preset's `flyable` routes on the bundled scenes, flown in flypath's "
        "coordinated-turn model. Each scene twice: planned keeping only the scene's margin "
        "(0 m; the preset with `clearance_m` 0, checked at the 1 m tolerance of a "
        "fixed-wing that keeps none), and keeping the preset's clearance "
        f"({preset.clearance_m:g} m, checked at that tolerance), as `flypath plan --vehicle "
        "fixed-wing` does. *jerk-limited flight*: the duration of the route's speed profile "
        "(`SpeedLimits.for_vehicle`), and *over toppra's v+a* that over the time-optimal "
        "profile under the velocity and acceleration limits alone (`toppra_time` of "
        "`benchmarks/vehicle_flights.py`). *min clearance*: of the flown track to the true "
        "obstacles.", "",
        *rows, ""])
    print(text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
