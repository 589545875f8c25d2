"""The ``flypath`` command line: thin; parses, calls the library, prints.

Exit status: 0 route found, 1 no route within the budget, 2 bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from flypath.checking import verify_path
from flypath.errors import FlypathError
from flypath.metrics import path_metrics
from flypath.path import path_record, write_path
from flypath.planners import PLANNERS, Budget, Problem, make_planner
from flypath.world import DEFAULT_SCENARIO, bundled_scenario, load_scenario

EXIT_OK, EXIT_NO_PATH, EXIT_BAD_INPUT = 0, 1, 2

DEFAULT_PLANNER = "bezier-rrt"
DEFAULT_PLANNER_OPTIONS: dict[str, Any] = {"continuity": "c1"}
"""Used when ``--planner`` is not given: the best working planner registered today (the paper's
Algorithm 1 as printed, C2, finds no route; its C1 variant does)."""
DEFAULT_SEED = 0

# CLI flag destination -> planner option name
_OPTION_FLAGS = {
    "samples": "samples",
    "step": "step",
    "continuity": "continuity",
    "c2_formula": "c2_formula",
    "goal_bias": "goal_bias",
    "backend": "backend",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2, no traceback
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _finite(kind: str, minimum: float | None = None, strict: bool = True):  # type: ignore[no-untyped-def]
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
        if minimum is not None and (x <= minimum if strict else x < minimum):
            rel = ">" if strict else ">="
            raise argparse.ArgumentTypeError(f"{kind} must be {rel} {minimum:g}, got {text}")
        return x

    return parse


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return n


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="flypath", description="Flyable route planning for delivery drones.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser(
        "plan",
        help="plan a route on a scenario and write the route file and a figure",
        description=(
            "Plan a route. Without SCENARIO, plans the bundled 'medium' scene. Without "
            f"--planner, uses {DEFAULT_PLANNER} with continuity "
            f"{DEFAULT_PLANNER_OPTIONS['continuity']} (the best working planner registered)."
        ),
    )
    p.add_argument("scenario", nargs="?", default=None,
                   help="scenario JSON file, or the name of a bundled scene (default: medium)")
    p.add_argument("--planner", default=None, help="registered planner (see 'flypath planners')")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="random seed (default 0)")
    p.add_argument("--out", default="route.json", help="route file (default route.json)")
    p.add_argument("--plot", default="route.png", help="figure (default route.png)")
    p.add_argument("--no-plot", action="store_true", help="do not write a figure")
    p.add_argument("--samples", type=_positive_int, default=None,
                   help="N: sample points per segment are k/N, k=0..N (default 30)")
    p.add_argument("--kappa-max", type=_finite("kappa-max", 0.0), default=None,
                   help="curvature limit 1/m (default: the scenario's, else 0.5)")
    p.add_argument("--step", type=_finite("step", 0.0), default=None,
                   help="d_max: largest extension (m, default 20)")
    p.add_argument("--max-iter", type=_positive_int, default=5000,
                   help="iteration budget, the paper's max_try (default 5000)")
    p.add_argument("--time-limit", type=_finite("time-limit", 0.0), default=None,
                   help="wall-clock budget (s), in addition to --max-iter")
    p.add_argument("--safety-margin", type=_finite("safety-margin", 0.0, strict=False),
                   default=None, help="inflate obstacles by this (m; default: the scenario's)")
    p.add_argument("--start-heading", type=_finite("start-heading"), default=None,
                   help="heading at the start (rad from +x; default: the scenario's)")
    p.add_argument("--goal-bias", type=_finite("goal-bias", 0.0, strict=False), default=None,
                   help="probability of sampling the goal (default 0)")
    p.add_argument("--continuity", choices=("c1", "c2"), default=None,
                   help="bezier-rrt: joint continuity (planner default c2, the paper)")
    p.add_argument("--c2-formula", choices=("corrected", "paper"), default=None,
                   help="bezier-rrt: C2 rule Q2 = P1-4P2+4P3 (corrected) or the printed P1-5P2+5P3")
    p.add_argument("--backend", choices=("auto", "numba", "numpy"), default=None,
                   help="segment-check implementation (default auto)")

    sub.add_parser("planners", help="list the registered planners")
    sub.add_parser("scenes", help="list the bundled scenes")
    return parser


def _cmd_planners() -> int:
    width = max(len(n) for n in PLANNERS)
    for name, info in PLANNERS.items():
        print(f"{name:<{width}}  {info.summary}")
    return EXIT_OK


def _cmd_plan(args: argparse.Namespace) -> int:
    if args.scenario is None:
        scenario = bundled_scenario(DEFAULT_SCENARIO)
    else:
        scenario = load_scenario(args.scenario)

    options: dict[str, Any] = {}
    name = args.planner
    if name is None:
        name = DEFAULT_PLANNER
        options.update(DEFAULT_PLANNER_OPTIONS)
    PLANNERS[name]  # unknown planner -> OptionError naming it
    for dest, opt in _OPTION_FLAGS.items():
        value = getattr(args, dest)
        if value is not None:
            options[opt] = value
    planner = make_planner(name, **options)
    problem = Problem.from_scenario(
        scenario, kappa_max=args.kappa_max, safety_margin=args.safety_margin,
        start_heading=args.start_heading,
    )
    budget = Budget(max_iter=args.max_iter, time_limit_s=args.time_limit)
    result = planner.solve(problem, budget=budget, rng=args.seed)

    params: dict[str, Any] = {
        "kappa_max": problem.kappa_max,
        **result.options,
        "max_iter": budget.max_iter,
        "time_limit_s": budget.time_limit_s,
        "safety_margin": scenario.safety_margin if args.safety_margin is None
        else args.safety_margin,
    }
    metrics = verification = None
    if result.success:
        metrics = path_metrics(result.segments)
        verification = verify_path(problem.world, result.segments)
    extra = None
    if verification is not None:
        extra = {"verification": {
            "collides": verification.collides,
            "min_clearance_m": verification.min_clearance_m,
            "samples_per_segment": verification.samples_per_segment,
        }}
    record = path_record(result, scenario=scenario.name, seed=args.seed, params=params,
                         metrics=metrics, extra=extra)
    write_path(args.out, record)
    wrote = [args.out]
    if not args.no_plot and args.plot:
        from flypath.plotting import plan_figure

        fig = plan_figure(scenario, result, world=problem.world, kappa_max=problem.kappa_max,
                          verification=verification)
        fig.savefig(args.plot, dpi=120)
        wrote.append(args.plot)

    t = result.timing
    if result.success:
        assert metrics is not None and verification is not None
        check = ("collision-free" if not verification.collides
                 else f"COLLIDES (segment {verification.first_hit_segment} at "
                      f"{verification.first_hit_point})")
        print(
            f"route found: {scenario.name}, {name} (seed {args.seed}): "
            f"{result.segments.shape[0]} segments, {metrics.length_m:.1f} m, "
            f"kappa_max {metrics.kappa_max:.3f} 1/m, {t.total_ms:.1f} ms "
            f"(tree {t.tree_ms:.1f}, bezier {t.bezier_ms:.1f}), {result.iterations} iterations; "
            f"exact check: {check}, min clearance {verification.min_clearance_m:.2f} m; "
            f"wrote {', '.join(wrote)}"
        )
        return EXIT_OK
    print(f"no route: {scenario.name}, {name} (seed {args.seed}): {result.status.value}: "
          f"{result.message}; wrote {', '.join(wrote)}")
    return EXIT_NO_PATH


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "planners":
            return _cmd_planners()
        if args.command == "scenes":
            from flypath.world import bundled_scenario_names

            for n in bundled_scenario_names():
                print(n)
            return EXIT_OK
        return _cmd_plan(args)
    except FlypathError as exc:
        print(f"flypath: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"flypath: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
