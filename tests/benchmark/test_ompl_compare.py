"""The independent checks of benchmarks/ompl_compare.py (flypath side: no OMPL needed)."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np

from flypath.world import Circle, Rect, World

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "ompl_compare.py"
_spec = importlib.util.spec_from_file_location("_bench_ompl_compare", _PATH)
assert _spec is not None and _spec.loader is not None
oc = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = oc  # its dataclasses look their module up
_spec.loader.exec_module(oc)

WORLD = World.from_obstacles([0, 0], [20, 20], [Rect((8, 8), (12, 12)), Circle((15, 4), 1.0)])


def test_polyline_through_an_obstacle_fails():
    assert oc.verify_polyline(WORLD, [[2, 10], [18, 10]]).collides


def test_leg_cutting_a_corner_fails_though_every_vertex_is_free():
    # both vertices are free and the leg between them clips the rectangle's corner (8, 12)
    pts = np.array([[7.5, 11.0], [9.0, 12.5]])  # both 0.5 m off the rectangle
    assert not oc.verify_polyline(WORLD, pts[:1].repeat(2, axis=0)).collides
    assert oc.verify_polyline(WORLD, pts).collides


def test_route_around_passes_and_reports_its_corner():
    v = oc.verify_polyline(WORLD, [[2, 2], [2, 18], [18, 18]])
    assert not v.collides
    assert v.length_m == 32.0
    assert math.isclose(v.max_turn_rad, math.pi / 2)
    assert math.isclose(v.min_clearance_m, math.hypot(6, 6))  # (2, 18) to the corner (8, 12)


def test_safety_margin_and_bounds_are_kept():
    near = [[2, 13], [18, 13]]  # 1 m above the rectangle
    assert not oc.verify_polyline(WORLD, near).collides
    assert oc.verify_polyline(WORLD.with_margin(1.5), near).collides
    assert oc.verify_polyline(WORLD, [[2, 2], [2, 21]]).collides  # leaves the map


def test_dubins_curvature_and_its_jump_from_headings():
    r, h = 2.0, 0.01
    s = np.arange(0.0, 10.0 + h / 2, h)  # 10 m straight, then a quarter circle to the left
    line = np.column_stack([s, np.zeros_like(s)])
    a = np.arange(h / r, math.pi / 2, h / r)
    arc = np.column_stack([10 + r * np.sin(a), r - r * np.cos(a)])
    pts = np.vstack([line, arc])
    yaw = np.concatenate([np.zeros_like(s), a])
    kmax, jump = oc.heading_curvature(pts, yaw)
    assert math.isclose(kmax, 1 / r, rel_tol=1e-3)
    assert math.isclose(jump, 1 / r, rel_tol=1e-3)
    kmax, jump = oc.heading_curvature(line, np.zeros_like(s))
    assert kmax == 0.0 and jump == 0.0
