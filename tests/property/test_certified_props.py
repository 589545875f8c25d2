"""The certified checks against brute force, on random segments near obstacles."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flypath.checking import OK, SegmentChecker, verify_path
from flypath.checking.certified import curvature_bound
from flypath.geometry import bezier
from flypath.world import Circle, Rect, World

WORLD = World.from_obstacles(
    [0, 0], [40, 40],
    [Rect((10, 10), (18, 16)), Rect((24, 22), (25, 34)), Circle((28, 12), 4),
     Circle((12, 28), 2.5)],
)
CERT = SegmentChecker(WORLD, kappa_max=0.5, mode="certified")
CERT_FREE = SegmentChecker(WORLD, kappa_max=np.inf, mode="certified")
DENSE_T = np.linspace(0, 1, 4001)

# coordinates on a 1 cm grid: realistic scales (hypothesis would otherwise explore segments of
# 1e-60 m, where every curvature is rounding noise)
cm = st.integers(-200, 4200).map(lambda v: v / 100)
leg = st.integers(-800, 800).map(lambda v: v / 100)
pt = st.tuples(cm, cm)
offset = st.tuples(leg, leg)


@st.composite
def segments(draw):
    p0 = np.array(draw(pt))
    legs = np.array([draw(offset) for _ in range(3)])
    return np.vstack([p0, p0 + np.cumsum(legs, axis=0)])


@settings(max_examples=3000, deadline=None)
@given(seg=segments())
def test_accepted_segments_are_free_on_dense_samples(seg):
    if CERT_FREE.check(seg) != OK:
        return
    v = verify_path(WORLD, seg[None], samples=4000)
    assert not v.collides, f"certified free but hits at {v.first_hit_point}"


@settings(max_examples=3000, deadline=None)
@given(seg=segments())
def test_accepted_segments_are_within_kappa_everywhere(seg):
    if CERT.check(seg) != OK:
        return
    assert not verify_path(WORLD, seg[None], samples=4000).collides
    k = bezier.curvature(seg, DENSE_T)
    assert k.max() <= 0.5 * (1 + 1e-9)


@settings(max_examples=2000, deadline=None)
@given(seg=segments())
def test_curvature_bound_is_never_below_the_dense_maximum(seg):
    bound = curvature_bound(seg)
    k = bezier.curvature(seg, DENSE_T)
    if np.isfinite(k).all():
        assert bound >= k.max() * (1 - 1e-6) - 1e-6  # rounding: huge kappa, or cm-long legs
    # and on both halves of a split (the bound the subdivision uses)
    for half in bezier.split(seg, 0.5):
        kh = bezier.curvature(half, DENSE_T)
        if np.isfinite(kh).all():
            assert curvature_bound(half) >= kh.max() * (1 - 1e-6) - 1e-6


@settings(max_examples=500, deadline=None)
@given(seg=segments())
def test_compiled_and_python_agree(seg):
    py = SegmentChecker(WORLD, kappa_max=0.5, mode="certified", backend="numpy")
    assert py.check(seg) == CERT.check(seg)
