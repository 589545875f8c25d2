"""The vehicle model (flypath.vehicle): presets, the rules tying curvature to speed, files."""

from __future__ import annotations

import json
import math

import pytest

from flypath.errors import OptionError
from flypath.vehicle import DEFAULT_VEHICLE, VEHICLES, Vehicle, get_vehicle, load_vehicle


@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_presets_are_consistent(name):
    v = VEHICLES[name]
    assert v.name == name and v.description
    # the tightest turn at the turn speed keeps the lateral limit, and its curvature rate the
    # jerk limit
    assert v.v_turn**2 * v.kappa_max <= v.a_lat_max * (1 + 1e-12)
    assert v.v_turn <= v.v_max and v.v_turn >= v.v_min
    assert v.sigma_max * v.v_turn**3 == pytest.approx(v.j_max)
    assert v.turn_jerk.sigma_at(v.kappa_max) == pytest.approx(v.sigma_max)
    assert v.can_hover == (v.v_min == 0.0)


def test_default_and_the_paper_values():
    assert get_vehicle().name == DEFAULT_VEHICLE == "delivery-quad"
    assert get_vehicle().kappa_max == 0.5 and get_vehicle("heavy-lift").kappa_max == 0.2
    fw = get_vehicle("fixed-wing")
    assert not fw.can_hover and fw.v_min == 12.0
    assert fw.kappa_max == pytest.approx(fw.a_lat_max / 144.0)  # flown at v_min in 31.5 m turns
    assert 1 / fw.kappa_max == pytest.approx(31.5, abs=0.1)
    # planned at a 25 deg bank, 5 deg below the bank it may fly (room for the path loop)
    assert math.degrees(math.atan(fw.a_lat_max / 9.80665)) == pytest.approx(25.0)
    assert fw.tilt_max_deg == 30.0


def test_a_contradiction_is_refused():
    fw = get_vehicle("fixed-wing")
    with pytest.raises(OptionError, match="kappa_max"):
        fw.with_kappa_max(0.5)  # at 12 m/s a 2 m turn needs 72 m/s^2
    assert get_vehicle().with_kappa_max(1.0).v_turn == pytest.approx(math.sqrt(5.0))
    with pytest.raises(OptionError, match="hovers"):
        Vehicle("x", "multirotor", 0.5, 5.0, 5.0, 2.0, 4.0, 45.0, v_min=0.0, can_hover=False)
    with pytest.raises(OptionError, match="kind"):
        Vehicle("x", "blimp", 0.5, 5.0, 5.0, 2.0, 4.0, 45.0)
    with pytest.raises(OptionError, match="j_max"):
        Vehicle("x", "multirotor", 0.5, 5.0, 5.0, 2.0, -1.0, 45.0)
    with pytest.raises(OptionError, match="thrust_to_weight"):
        Vehicle("x", "multirotor", 0.5, 5.0, 5.0, 2.0, 4.0, 45.0, thrust_to_weight=0.9)


def test_clearance_is_a_floor_under_the_scene_margin():
    fw = get_vehicle("fixed-wing")
    assert fw.clearance_m == 2.5 and get_vehicle().clearance_m == 0.0
    assert fw.margin_for(0.1) == 2.5 and fw.margin_for(4.0) == 4.0
    assert get_vehicle().margin_for(0.1) == 0.1
    for bad in (-0.1, math.nan, math.inf, 101.0, True):
        with pytest.raises(OptionError, match="clearance_m"):
            Vehicle("x", "multirotor", 0.5, 5.0, 5.0, 2.0, 4.0, 45.0, clearance_m=bad)


def test_vehicle_files(tmp_path):
    good = dict(get_vehicle().to_dict(), name="my-quad", v_max=7.0)
    (tmp_path / "v.json").write_text(json.dumps(good))
    v = load_vehicle(str(tmp_path / "v.json"))
    assert v.name == "my-quad" and v.v_max == 7.0 and v.rotorpy == "px4_sihsim_quadx"
    bad = dict(good, wings=2)
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(OptionError, match="unknown field 'wings'"):
        load_vehicle(str(tmp_path / "bad.json"))
    (tmp_path / "short.json").write_text(json.dumps({"kind": "multirotor"}))
    with pytest.raises(OptionError, match="missing"):
        load_vehicle(str(tmp_path / "short.json"))
    (tmp_path / "text.json").write_text("not json")
    with pytest.raises(OptionError, match="not a JSON vehicle file"):
        load_vehicle(str(tmp_path / "text.json"))
    with pytest.raises(OptionError, match="no such preset"):
        load_vehicle("no-such-drone")
    assert load_vehicle(None) is get_vehicle() and load_vehicle(v) is v
