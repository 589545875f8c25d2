"""Speed profile and trajectory along a route."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from flypath.errors import OptionError
from flypath.geometry import bezier
from flypath.geometry.corners import spiral_corner
from flypath.path import from_polyline
from flypath.trajectory import CSV_COLUMNS, SpeedLimits, lateral_acceleration_at, speed_profile


def test_straight_route_matches_the_analytic_profile():
    tr = speed_profile(bezier.straight([0, 0], [100, 0])[None],
                       SpeedLimits(v_max=10, a_lat_max=5, a_long_max=2))
    # accelerate over 25 m, cruise 50 m, brake over 25 m: 5 + 5 + 5 s
    assert tr.duration_s == pytest.approx(15.0, rel=1e-3)
    assert tr.speed.max() == pytest.approx(10.0)
    assert tr.speed[0] == 0 and tr.speed[-1] == 0
    assert np.abs(tr.a_long).max() <= 2.0 + 1e-6


def test_turns_cap_the_speed_by_lateral_acceleration():
    segs = np.concatenate([bezier.straight([0, 0], [20, 0])[None],
                           spiral_corner([0, 0], [30, 0], [30, 30], 10.0),
                           bezier.straight([30, 10], [30, 40])[None]])
    segs[1:3, 0] = segs[0:2, 3]  # exact joints
    limits = SpeedLimits(v_max=15, a_lat_max=3, a_long_max=2)
    tr = speed_profile(segs, limits, ds=0.02)
    assert np.abs(tr.a_lat).max() <= 3.0 * (1 + 1e-3)
    kmax = np.abs(tr.curvature).max()
    apex = int(np.argmax(np.abs(tr.curvature)))
    assert tr.speed[apex] == pytest.approx(math.sqrt(3.0 / kmax), rel=1e-2)
    assert (np.diff(tr.t) > 0).all() and (np.diff(tr.s) > 0).all()
    # velocity is tangent and of the profile's magnitude
    np.testing.assert_allclose(np.hypot(*tr.velocity.T), tr.speed, atol=1e-9)


def test_polyline_corners_need_a_stop():
    segs = from_polyline([[0, 0], [30, 0], [30, 30]])
    tr = speed_profile(segs)
    corner = int(np.argmin(np.abs(tr.s - 30.0)))
    assert tr.speed[corner] == 0.0
    assert lateral_acceleration_at(segs, 5.0) == math.inf


def test_lateral_acceleration_check():
    seg = spiral_corner([-10, 0], [0, 0], [0, 10], 4.0)
    k = bezier.curvature(seg, np.linspace(0, 1, 2001)).max()
    assert lateral_acceleration_at(seg, 5.0) == pytest.approx(25 * k, rel=1e-6)


def test_csv(tmp_path):
    tr = speed_profile(bezier.straight([0, 0], [10, 0])[None])
    f = tmp_path / "t.csv"
    tr.write_csv(f)
    rows = list(csv.reader(f.open()))
    assert tuple(rows[0]) == CSV_COLUMNS and len(rows) == len(tr.t) + 1
    assert float(rows[-1][0]) == pytest.approx(tr.duration_s, rel=1e-8)


@pytest.mark.parametrize("kw", [{"v_max": 0}, {"a_lat_max": -1}, {"a_long_max": math.nan},
                                {"v_start": 20}, {"v_end": -1}])
def test_bad_limits(kw):
    with pytest.raises(OptionError):
        SpeedLimits(**kw)
