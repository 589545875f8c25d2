"""Properties of every route ``flyable`` returns, on random worlds: a chain from start to
goal, every segment certified free and within the curvature limit, exactly verified against
the true obstacles and the margin, curvature-continuous; and the tightened route no longer
than the one the repair rounds found (``tighten=False``)."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from flypath.checking import SegmentChecker, points_collide, verify_path
from flypath.geometry import bezier
from flypath.metrics import path_metrics
from flypath.planners import Budget, Problem, make_planner
from flypath.vehicle import load_vehicle
from flypath.world import Circle, Polygon, Rect, World

coord = st.floats(15, 85, allow_nan=False)
size = st.floats(2, 14, allow_nan=False)
rects = st.lists(st.tuples(coord, coord, size, size), max_size=7)
circles = st.lists(st.tuples(coord, coord, st.floats(1, 7)), max_size=5)
triangles = st.lists(st.tuples(coord, coord, st.floats(4, 15), st.floats(0, 2 * np.pi)),
                     max_size=3)


def _triangle(x: float, y: float, r: float, a: float) -> Polygon:
    angles = a + np.array([0.0, 2.2, 4.1])
    return Polygon.of(np.c_[x + r * np.cos(angles), y + r * np.sin(angles)])


@settings(max_examples=30, deadline=None)
@given(rects=rects, circles=circles, triangles=triangles, margin=st.sampled_from([0.0, 1.0, 2.0]),
       vehicle=st.booleans(), seed=st.integers(0, 2**31 - 1))
def test_every_flyable_route_is_certified_verified_and_no_longer_tightened(
        rects, circles, triangles, margin, vehicle, seed):
    obstacles = [Rect((x, y), (x + w, y + h)) for x, y, w, h in rects]
    obstacles += [Circle((x, y), r) for x, y, r in circles]
    obstacles += [_triangle(*t) for t in triangles]
    world = World.from_obstacles([0, 0], [100, 100], obstacles, margin=margin)
    turn = load_vehicle(None).with_kappa_max(0.5).turn_jerk if vehicle else None
    problem = Problem(world, [5.0, 5.0], [95.0, 95.0], kappa_max=0.5, turn_jerk=turn)
    assume(not bool(points_collide(world, problem.start)))
    assume(not bool(points_collide(world, problem.goal)))
    budget = Budget(max_iter=300, stop_at_first=True)
    res = make_planner("flyable").solve(problem, budget=budget, rng=seed)
    event("found" if res.success else "no route")
    if not res.success:
        return
    segs = res.segments
    np.testing.assert_array_equal(segs[0, 0], problem.start)
    np.testing.assert_array_equal(segs[-1, 3], problem.goal)
    np.testing.assert_array_equal(segs[1:, 0], segs[:-1, 3])
    check = SegmentChecker(world, kappa_max=problem.kappa_max, mode="certified")
    assert (check.check_batch(segs) == 0).all()
    v = verify_path(world, segs, samples=1000)
    assert v.ok and v.kappa_max <= problem.kappa_max * (1 + 1e-9)
    assert path_metrics(segs).kappa_jump <= 1e-6
    plain = make_planner("flyable", tighten=False).solve(problem, budget=budget, rng=seed)
    if plain.success and "fallback" not in res.stats:
        assert bezier.arc_length(segs).sum() <= bezier.arc_length(plain.segments).sum() + 1e-9
