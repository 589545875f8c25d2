"""Point and segment checks, and the exact verification that does not trust the planner."""

from __future__ import annotations

import numpy as np
import pytest

from flypath.checking import (
    COLLISION,
    CURVATURE,
    OK,
    OUT_OF_MAP,
    SegmentChecker,
    _kernels,
    clearance,
    points_collide,
    points_in_obstacles,
    points_outside_map,
    sample_parameters,
    verify_path,
)
from flypath.geometry import bezier
from flypath.world import Circle, Rect, World


@pytest.fixture
def box_world():
    return World.from_obstacles([0, 0], [20, 20], [Rect((5, 5), (10, 10)), Circle((15, 15), 2)])


def test_boundary_points_collide(box_world):
    pts = np.array([[5, 7], [10, 10], [7, 5], [17, 15], [15, 13], [4.999, 7], [17.001, 15]])
    assert points_in_obstacles(box_world, pts).tolist() == [True] * 5 + [False, False]


def test_leaving_the_map_collides_but_the_border_does_not(box_world):
    pts = np.array([[0, 0], [20, 20], [-1e-9, 3], [3, 20.0001]])
    assert points_outside_map(box_world, pts).tolist() == [False, False, True, True]
    assert points_collide(box_world, pts).tolist() == [False, False, True, True]


def test_batched_point_shapes(box_world):
    pts = np.zeros((3, 4, 2)) + 1.0
    assert points_collide(box_world, pts).shape == (3, 4)


def test_clearance_exact_values(box_world):
    pts = np.array([[2, 7], [7.5, 7.5], [13, 13], [12, 12], [15, 15]])
    got = clearance(box_world, pts)
    expected = [
        3.0,  # 3 m left of the rect
        -2.5,  # centre of the 5x5 rect
        np.hypot(2, 2) - 2,  # circle: distance to centre minus radius
        min(np.hypot(2, 2), np.hypot(3, 3) - 2),  # rect corner vs circle
        -2.0,  # circle centre
    ]
    np.testing.assert_allclose(got, expected, atol=1e-12)


def test_sample_parameters_are_k_over_n():
    np.testing.assert_allclose(sample_parameters(30), np.arange(31) / 30)
    with pytest.raises(ValueError):
        sample_parameters(0)


def test_reason_codes_in_order(box_world):
    chk = SegmentChecker(box_world, samples=30, kappa_max=0.5)
    free = bezier.straight([1, 1], [1, 19])
    assert chk.check(free) == OK
    # crosses the rect
    assert chk.check(bezier.straight([1, 7], [19, 7])) == COLLISION
    # leaves the map (and crosses the rect): out of map reported first
    assert chk.check(bezier.straight([1, 7], [25, 7])) == OUT_OF_MAP
    # a tight curl: free, inside the map, too curved
    curl = np.array([[1.0, 12.0], [3.0, 14.0], [1.0, 14.0], [3.0, 12.0]])
    assert chk.check(curl) == CURVATURE
    assert not chk.segment_is_free(curl)


def test_zero_speed_is_a_curvature_failure(box_world):
    chk = SegmentChecker(box_world)
    point = np.tile([[1.0, 1.0]], (4, 1))
    assert chk.check(point) == CURVATURE


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_single_and_batch_checks_agree(medium, backend):
    world = medium.world()
    chk = SegmentChecker(world, samples=30, kappa_max=0.5, backend=backend)
    rng = np.random.default_rng(7)
    p0 = rng.uniform(-5, 105, (600, 2))
    segs = p0[:, None, :] + rng.normal(0, 8, (600, 4, 2))
    segs[:, 0] = p0
    single = np.array([chk.check(s) for s in segs])
    batch = chk.check_batch(segs)
    np.testing.assert_array_equal(single, batch)
    # every reason occurs in this sample, so the comparison means something
    assert set(np.unique(single)) == {OK, OUT_OF_MAP, COLLISION, CURVATURE}


def test_backends_agree(medium):
    assert _kernels.HAVE_NUMBA, "numba is part of the test extra"
    world = medium.world(2.0)
    a = SegmentChecker(world, backend="numpy")
    b = SegmentChecker(world, backend="numba")
    rng = np.random.default_rng(3)
    segs = rng.uniform(0, 100, (400, 4, 2))
    assert [a.check(s) for s in segs] == [b.check(s) for s in segs]


def test_unknown_backend_is_an_error(medium):
    with pytest.raises(ValueError, match="backend"):
        SegmentChecker(medium.world(), backend="cuda")


def test_sampled_check_misses_a_thin_wall_that_verification_finds():
    """The paper's N = 30 check lets a segment through a wall thinner than its sample spacing."""
    world = World.from_obstacles([0, 0], [20, 10], [Rect((5.0, 0.0), (5.05, 10.0))])
    seg = bezier.straight([0, 5], [20, 5])  # samples every 0.667 m: x = 4.667, 5.333
    assert SegmentChecker(world, samples=30).check(seg) == OK
    v = verify_path(world, seg[None])
    assert v.collides and not v.out_of_map
    assert v.first_hit_segment == 0
    assert 5.0 <= v.first_hit_point[0] <= 5.05
    assert v.min_clearance_m < 0


def test_sampled_check_misses_a_curvature_peak_between_samples():
    world = World.from_obstacles([-50, -50], [50, 50])
    seg = np.array([[0.0, 0.0], [12.0, 6.0], [0.0, 6.0], [10.0, 0.0]])
    t = sample_parameters(30)
    k_sampled = bezier.curvature(seg, t).max()
    k_dense = verify_path(world, seg[None]).kappa_max
    assert k_dense > 1.02 * k_sampled
    limit = 0.5 * (k_sampled + k_dense)
    assert SegmentChecker(world, samples=30, kappa_max=limit).check(seg) == OK
    assert k_dense > limit


def test_verify_clear_path(box_world):
    v = verify_path(box_world, bezier.straight([[1, 1], [1, 19]], [[1, 19], [19, 19]]))
    assert not v.collides and v.ok
    assert v.min_clearance_m == pytest.approx(2.0, abs=1e-4)  # (15, 19) to the circle
    assert v.kappa_max < 1e-9


def test_verify_needs_dense_sampling(box_world):
    with pytest.raises(ValueError, match="1000"):
        verify_path(box_world, bezier.straight([1, 1], [1, 2])[None], samples=30)


@pytest.mark.parametrize("start, goal", [((10.0, 100.0), (73.3, 100.0)),
                                         ((10.0, 100.0), (0.1, 100.0)),
                                         ((100.0, 3.7), (100.0, 91.9))])
def test_a_route_along_the_map_edge_stays_in_the_map(start, goal):
    """Its samples round a few 1e-14 m beyond the edge; its control points lie on it, so by
    the convex hull the segment is in the (closed) map, as the certified check proves."""
    world = World.from_obstacles((0.0, 0.0), (100.0, 100.0), [Circle((50.0, 50.0), 5.0)])
    seg = bezier.straight(np.array([start]), np.array([goal]))
    pts = bezier.evaluate(seg, np.linspace(0.0, 1.0, 2001))
    assert points_outside_map(world, pts).any()  # the rounding the verification must forgive
    v = verify_path(world, seg)
    assert not v.collides and not v.out_of_map


def test_a_curve_that_bulges_out_of_the_map_still_leaves_it():
    world = World.from_obstacles((0.0, 0.0), (100.0, 100.0), [])
    seg = np.array([[[10.0, 99.0], [30.0, 103.0], [50.0, 103.0], [70.0, 99.0]]])
    v = verify_path(world, seg)
    assert v.collides and v.out_of_map and v.first_hit_point[1] > 100.0
