"""Certified segment checks: exact cases, the stated tolerance, and the false-reject rate."""

from __future__ import annotations

import numpy as np
import pytest

from flypath.checking import COLLISION, CURVATURE, OK, OUT_OF_MAP, SegmentChecker, verify_path
from flypath.geometry import bezier
from flypath.world import Circle, Rect, World

BOX = World.from_obstacles([0, 0], [20, 10], [Rect((5.0, 0.0), (5.05, 10.0))])


def test_thin_wall_that_the_sampled_check_misses_is_caught():
    seg = bezier.straight([0, 5], [20, 5])
    assert SegmentChecker(BOX, samples=30).check(seg) == OK
    assert SegmentChecker(BOX, mode="certified").check(seg) == COLLISION


def test_curvature_peak_between_samples_is_caught():
    world = World.from_obstacles([-50, -50], [50, 50])
    seg = np.array([[0.0, 0.0], [12.0, 6.0], [0.0, 6.0], [10.0, 0.0]])
    t = np.linspace(0, 1, 31)
    k_sampled = bezier.curvature(seg, t).max()
    k_dense = bezier.curvature(seg, np.linspace(0, 1, 20001)).max()
    limit = 0.5 * (k_sampled + k_dense)
    assert SegmentChecker(world, kappa_max=limit).check(seg) == OK
    assert SegmentChecker(world, kappa_max=limit, mode="certified").check(seg) == CURVATURE
    # and a limit 1 % above the true maximum is proven
    assert SegmentChecker(world, kappa_max=1.01 * k_dense, mode="certified").check(seg) == OK


def _bowl(gap):
    """A cubic whose lowest point is ``gap`` above y = 10 at x = 7.5 (control points below)."""
    seg = np.array([[0.0, 14.0], [5.0, 8.0], [10.0, 8.0], [15.0, 14.0]])
    low = bezier.evaluate(seg, [0.5])[0, 1]
    seg[:, 1] += 10.0 + gap - low
    return seg


@pytest.mark.parametrize("gap", [1e-6, 1e-4, 1e-2, 1.0])
def test_free_curves_are_proven_free_however_close(gap):
    """The control polygon dips below the curve, but subdivision shrinks the dip quadratically:
    a smooth curve is proven free long before its pieces reach the tolerance."""
    world = World.from_obstacles([0, 0], [20, 20], [Rect((5, 5), (10, 10))])
    seg = _bowl(gap)
    assert verify_path(world, seg[None]).ok
    assert SegmentChecker(world, kappa_max=np.inf, mode="certified").check(seg) == OK


def test_touching_collides_and_tolerance_bounds_the_false_rejects():
    world = World.from_obstacles([0, 0], [20, 20], [Rect((5, 5), (10, 10))])
    assert SegmentChecker(world, kappa_max=np.inf, mode="certified").check(_bowl(0.0)) \
        == COLLISION
    # with a tolerance larger than the whole segment, no subdivision happens: a free curve
    # whose control polygon overlaps the obstacle is rejected (a false reject within tolerance)
    seg = _bowl(0.5)
    assert verify_path(world, seg[None]).ok
    coarse = SegmentChecker(world, kappa_max=np.inf, mode="certified", tolerance=50.0)
    assert coarse.check(seg) == COLLISION


def test_circle_tangent_and_clear():
    world = World.from_obstacles([0, 0], [20, 20], [Circle((10, 10), 3)])
    chk = SegmentChecker(world, kappa_max=np.inf, mode="certified")
    assert chk.check(bezier.straight([0, 13.01], [20, 13.01])) == OK
    assert chk.check(bezier.straight([0, 13.0], [20, 13.0])) == COLLISION  # touching collides
    # a curve bulging into the circle between its end points
    seg = np.array([[4.0, 16.0], [8.0, 11.0], [12.0, 11.0], [16.0, 16.0]])
    assert not verify_path(world, seg[None]).ok
    assert chk.check(seg) == COLLISION


def test_leaving_the_map_between_control_points():
    world = World.from_obstacles([0, 0], [20, 20])
    seg = np.array([[2.0, 18.0], [8.0, 23.0], [12.0, 23.0], [18.0, 18.0]])  # peaks at y = 21.75
    assert SegmentChecker(world, kappa_max=np.inf, mode="certified").check(seg) == OUT_OF_MAP
    inside = np.array([[2.0, 18.0], [8.0, 19.0], [12.0, 19.0], [18.0, 18.0]])
    assert SegmentChecker(world, kappa_max=np.inf, mode="certified").check(inside) == OK


def test_cusp_is_rejected():
    world = World.from_obstacles([-10, -10], [10, 10])
    cusp = np.array([[0.0, 0.0], [4.0, 4.0], [0.0, 4.0], [4.0, 0.0]])  # B'(1/2) = 0
    assert SegmentChecker(world, kappa_max=100.0, mode="certified").check(cusp) == CURVATURE


def test_bad_mode_and_tolerance():
    with pytest.raises(ValueError, match="mode"):
        SegmentChecker(BOX, mode="exact")
    with pytest.raises(ValueError, match="tolerance"):
        SegmentChecker(BOX, mode="certified", tolerance=0)


def test_false_reject_rate_on_random_segments(medium):
    """Segments certified-rejected although a dense check finds them free and within
    kappa_max: rare, and only near obstacles (within the tolerance) or near the limit."""
    world = medium.world()
    cert = SegmentChecker(world, kappa_max=0.5, mode="certified")
    rng = np.random.default_rng(11)
    p0 = rng.uniform(0, 100, (4000, 2))
    segs = p0[:, None, :] + np.cumsum(rng.normal(0, 4, (4000, 4, 2)), axis=1)
    segs[:, 0] = p0
    t = np.linspace(0, 1, 2001)
    codes = cert.check_batch(segs)
    kappa_ok = bezier.curvature(segs, t).max(axis=1) <= 0.5
    # the dense check of the segments within kappa_max (a third of them): the others are not
    # truly ok whatever it says
    truly_ok = kappa_ok.copy()
    truly_ok[kappa_ok] = [not verify_path(world, s[None]).collides for s in segs[kappa_ok]]
    accepted = codes == OK
    assert not (accepted & ~truly_ok).any()  # never accepts a bad one
    false_rejects = (~accepted & truly_ok).sum()
    assert truly_ok.sum() > 100
    assert false_rejects / truly_ok.sum() < 0.02


def test_exactly_straight_segments_pass_the_curvature_proof():
    """Three (nearly) equal hodograph points, a degenerate triangle, must not read as 'the speed
    may vanish': a straight cubic has zero curvature."""
    world = World.from_obstacles([0, 0], [100, 100], [Rect((40, 10), (50, 30)),
                                                     Circle((70, 20), 3)])
    seg = bezier.straight([10, 10], [90, 90])
    h = np.diff(seg, axis=0)
    np.testing.assert_allclose(h, h[[0, 0, 0]], rtol=1e-14)  # the degenerate case itself
    assert SegmentChecker(world, kappa_max=0.5, mode="certified").check(seg) == OK
    assert SegmentChecker(world, kappa_max=0.5, mode="certified", backend="numpy").check(seg) \
        == OK
    # and a single-corner cubic (P1 = P2) near a circle is still decided exactly
    corner = np.array([[60.0, 10.0], [70.0, 10.0], [70.0, 10.0], [80.0, 20.0]])
    assert SegmentChecker(world, kappa_max=np.inf, mode="certified").check(corner) == OK
