from __future__ import annotations

import math

import numpy as np
import pytest

from flypath.geometry import bezier
from flypath.metrics import CORNER_LEG_M, path_metrics
from flypath.path import from_polyline


def test_l_shaped_polyline():
    m = path_metrics(from_polyline([[0, 0], [3, 0], [3, 4]]))
    assert m.length_m == pytest.approx(7.0, abs=1e-12)
    assert m.heading_jump_rad == pytest.approx(math.pi / 2, abs=1e-6)
    assert m.kappa_max == pytest.approx(2 * math.sin(math.pi / 4) / CORNER_LEG_M, rel=1e-6)
    assert m.smoothness_rad == pytest.approx(math.pi / 2, abs=1e-6)
    # derivative jump at the joint: B1'(1) = (3, 0), B2'(0) = (0, 4)
    assert m.c1_jump == pytest.approx(5.0, abs=1e-9)


def test_quarter_circle_cubic():
    r = 10.0
    c = 4.0 / 3.0 * math.tan(math.pi / 8)  # classic circle approximation
    seg = np.array([[r, 0], [r, c * r], [c * r, r], [0, r]])
    m = path_metrics(seg[None])
    assert m.length_m == pytest.approx(math.pi * r / 2, rel=1e-3)
    assert m.kappa_max == pytest.approx(1 / r, rel=1e-2)  # this approximation peaks 0.8 % high
    assert m.smoothness_rad == pytest.approx(math.pi / 2, rel=1e-3)
    assert m.c1_jump == 0 and m.heading_jump_rad == 0


def test_c2_chain_has_no_jumps():
    p = np.array([[0.0, 0.0], [3.0, 1.0], [6.0, 3.0], [9.0, 4.0]])
    q = np.array([p[3], bezier.c1_continuation(p), bezier.c2_continuation(p), [14.0, 5.0]])
    m = path_metrics(np.stack([p, q]))
    assert m.c1_jump < 1e-12 and m.c2_jump < 1e-12
    assert m.kappa_jump < 1e-9 and m.heading_jump_rad < 1e-9


def test_c1_chain_keeps_heading_but_jumps_curvature():
    p = np.array([[0.0, 0.0], [3.0, 1.0], [6.0, 3.0], [9.0, 4.0]])
    q = np.array([p[3], bezier.c1_continuation(p), [10.0, 8.0], [14.0, 5.0]])
    m = path_metrics(np.stack([p, q]))
    assert m.c1_jump < 1e-12
    assert m.c2_jump > 1.0 and m.kappa_jump > 1e-3


def test_rejects_empty_paths():
    with pytest.raises(ValueError):
        path_metrics(np.zeros((0, 4, 2)))


def _straight_then_turn(offset: float) -> np.ndarray:
    """A straight segment and a 6 mm-leg spiral-like cubic starting at zero curvature, turned by
    30 degrees and moved by ``offset`` metres: the first three control points of the second lie
    on the straight line (up to rounding)."""
    a = bezier.straight([[0.0, 0.0]], [[1.0, 0.0]])[0]
    b = np.array([[1.0, 0.0], [1.006, 0.0], [1.0164, 0.0], [1.025, 0.004]])
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    return np.stack([a, b]) @ np.array([[c, s], [-s, c]]) + offset


def test_g2_excess_allows_for_rounding_at_large_coordinates():
    from flypath.metrics import g2_excess, joint_resolution
    near = _straight_then_turn(0.0)
    far = _straight_then_turn(4e5)  # projected map coordinates
    assert path_metrics(near).kappa_jump < 1e-12 and g2_excess(near) == 0.0
    # rounding alone makes the stored joint look broken, by less than its resolution
    assert path_metrics(far).kappa_jump > 1e-9
    assert path_metrics(far).kappa_jump <= joint_resolution(far)[1][0]
    assert g2_excess(far) == 0.0


def test_g2_excess_sees_real_breaks():
    from flypath.metrics import g2_excess
    p = np.array([[0.0, 0.0], [3.0, 1.0], [6.0, 3.0], [9.0, 4.0]])
    q = np.array([p[3], bezier.c1_continuation(p), [10.0, 8.0], [14.0, 5.0]])
    assert g2_excess(np.stack([p, q])) > 1e-3
    corner = from_polyline([[0, 0], [3, 0], [3, 4]])
    assert g2_excess(corner) > 1.0
    assert g2_excess(corner[:1]) == 0.0
