"""The core of benchmarks/vehicle_flights.py on one small route (no flight): toppra's
time-optimal time under velocity and acceleration limits agrees with flypath's forward/backward
passes, and the jerk-limited profile is no faster than either."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np

from flypath.vehicle import get_vehicle

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "vehicle_flights.py"
_spec = importlib.util.spec_from_file_location("_bench_vehicle_flights", _PATH)
assert _spec is not None and _spec.loader is not None
vf = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = vf  # its dataclasses look their module up
_spec.loader.exec_module(vf)

# a 30 m U-turn: 12 m straight, a half circle of radius 2 m (two cubic quarter arcs, curvature
# 0.5 1/m: at most 3.16 m/s within the quad's 5 m/s^2), 12 m back; the lateral row binds
_C = 0.5523 * 2.0
ROUTE = np.array([[[0.0, 0.0], [4.0, 0.0], [8.0, 0.0], [12.0, 0.0]],
                  [[12.0, 0.0], [12.0 + _C, 0.0], [14.0, 2.0 - _C], [14.0, 2.0]],
                  [[14.0, 2.0], [14.0, 2.0 + _C], [12.0 + _C, 4.0], [12.0, 4.0]],
                  [[12.0, 4.0], [8.0, 4.0], [4.0, 4.0], [0.0, 4.0]]])
QUAD = get_vehicle("delivery-quad")


def test_toppra_agrees_with_the_passes_and_the_jerk_limit_costs_time():
    row = vf.Row("delivery-quad", "test")
    jerk, accel = vf.profile_row(row, ROUTE, QUAD)
    assert jerk is not None and accel is not None
    assert math.isfinite(row.t_toppra_s) and row.t_toppra_s > 0
    assert abs(row.t_toppra_s - row.t_accel_s) <= 0.02 * row.t_accel_s, (row.t_toppra_s,
                                                                         row.t_accel_s)
    assert row.t_jerk_s >= max(row.t_toppra_s, row.t_accel_s) * (1 - 1e-9), row
    # the lateral limit binds: the profile slows below v_max in the turn
    assert float(np.max(np.abs(accel.a_lat))) > 0.9 * QUAD.a_lat_max
    assert row.v_min_toppra == 0.0  # from and to rest


def test_the_comparison_sees_a_wrong_limit():
    """toppra's time moves with each limit by more than the 2 % the comparison allows, so a
    formulation that dropped or mis-scaled a constraint would fail it."""
    base, _ = vf.toppra_time(ROUTE, QUAD)
    for name in ("a_lat_max", "a_long_max", "v_max"):
        other = dataclasses.replace(QUAD, **{name: 1.5 * getattr(QUAD, name)})
        t, _ = vf.toppra_time(ROUTE, other)
        assert t < 0.98 * base, (name, t, base)


def test_fixed_wing_starts_and_ends_at_its_minimum_speed():
    fw = get_vehicle("fixed-wing")
    straight = np.array([[[0.0, 0.0], [40.0, 0.0], [80.0, 0.0], [120.0, 0.0]]])
    t, v_low = vf.toppra_time(straight, fw)
    assert math.isclose(v_low, fw.v_min, rel_tol=1e-6)
    # 12 -> 18 m/s at 1.5 m/s^2 takes 4 s over 60 m each way: exactly the 120 m
    assert math.isclose(t, 8.0, rel_tol=1e-3), t
