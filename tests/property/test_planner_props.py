"""Properties of every route ``bezier-rrt`` returns, on random worlds.

The paper's planner promises its own sampled check, not exact geometry (see docs/bezier-rrt.md),
so the properties are: the route is a chain from start to goal, every segment passes the
sampled collision and curvature check at the planner's N (re-run independently), joints are C1,
and the exact verification agrees with the sampled one on every sample the planner checked.
"""

from __future__ import annotations

import numpy as np
from hypothesis import event, given, settings
from hypothesis import strategies as st

from flypath.checking import SegmentChecker, points_collide, sample_parameters
from flypath.geometry import bezier
from flypath.metrics import path_metrics
from flypath.planners import Budget, Problem, make_planner
from flypath.world import Circle, Rect, World

coord = st.floats(15, 85, allow_nan=False)
size = st.floats(2, 12, allow_nan=False)
rects = st.lists(st.tuples(coord, coord, size, size), max_size=6)
circles = st.lists(st.tuples(coord, coord, st.floats(1, 6)), max_size=6)


@settings(max_examples=40, deadline=None)
@given(rects=rects, circles=circles, seed=st.integers(0, 2**31 - 1),
       samples=st.sampled_from([10, 30, 60]), kappa=st.sampled_from([0.3, 0.5, 1.0]))
def test_every_route_passes_its_own_checks(rects, circles, seed, samples, kappa):
    obstacles = [Rect((x, y), (x + w, y + h)) for x, y, w, h in rects]
    obstacles += [Circle((x, y), r) for x, y, r in circles]
    world = World.from_obstacles([0, 0], [100, 100], obstacles)
    start, goal = np.array([5.0, 5.0]), np.array([95.0, 95.0])
    problem = Problem(world, start, goal, kappa_max=kappa)
    planner = make_planner("bezier-rrt", continuity="c1", samples=samples, goal_bias=0.05)
    res = planner.solve(problem, budget=Budget(1500), rng=seed)
    event(f"solved: {res.success}")
    if not res.success:
        assert res.segments.shape == (0, 4, 2)
        return
    segs = res.segments
    np.testing.assert_allclose(segs[0, 0], start)
    np.testing.assert_allclose(segs[-1, 3], goal)
    np.testing.assert_allclose(segs[1:, 0], segs[:-1, 3])
    chk = SegmentChecker(world, samples=samples, kappa_max=kappa, backend="numpy")
    assert (chk.check_batch(segs) == 0).all()
    pts = bezier.evaluate(segs, sample_parameters(samples))
    assert not points_collide(world, pts).any()
    k = bezier.curvature(segs, sample_parameters(samples))
    assert (k <= kappa * (1 + 1e-9)).all()
    assert path_metrics(segs).c1_jump <= 1e-9 * max(1.0, float(np.abs(segs).max()))
