"""Scenario generators: cities and random 100 m scenes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flypath.checking import points_collide
from flypath.cli import main
from flypath.errors import OptionError
from flypath.world import Circle, Polygon, Rect, load_scenario
from flypath.world.generate import DENSITY_COUNTS, GENERATORS, generate_city, generate_scene
from flypath.world.importers import DEFAULT_MARGIN_M
from flypath.world.shortest import lower_bound


def test_city_is_reproducible_and_seed_dependent():
    a, b, c = generate_city(400, seed=5), generate_city(400, seed=5), generate_city(400, seed=6)
    assert a.to_dict() == b.to_dict()
    assert a.to_dict() != c.to_dict()


@pytest.mark.parametrize("size, lo, hi", [(500, 80, 200), (1000, 450, 800), (2000, 2300, 3000)])
def test_city_obstacle_counts_grow_with_size(size, lo, hi):
    city = generate_city(size, 60, 12, seed=0)
    assert lo <= len(city.obstacles) <= hi
    kinds = {type(o) for o in city.obstacles}
    assert {Rect, Circle, Polygon} == kinds  # true footprints: polygons stay polygons
    assert city.safety_margin == DEFAULT_MARGIN_M
    paper = city.with_footprints("paper")
    assert {type(o) for o in paper.obstacles} == {Rect, Circle}
    assert sum(fp is not None for fp in paper.reduced_from) == \
        sum(isinstance(o, Polygon) for o in city.obstacles)


def test_city_footprints_are_varied():
    """Turned rectangles, pentagons, L shapes and courtyards all occur, each inside its lot."""
    city = generate_city(2000, 60, 12, seed=1)
    polys = [o for o in city.obstacles if isinstance(o, Polygon)]
    assert any(p.holes for p in polys)  # courtyards
    assert any(not p.holes and not p.convex for p in polys)  # L shapes
    assert any(p.convex and len(p.exterior) == 5 for p in polys)  # pentagons
    for p in polys:
        g = p.geometry()
        assert g.is_valid and g.area > 0


@pytest.mark.parametrize("angle", [15.0, 30.0, 45.0])
def test_turned_city_keeps_its_streets(angle):
    """The turned grid: every building a polygon inside the map, every street centre line free
    within the map, start and goal on crossings far apart, connected with the margin."""
    city = generate_city(600, 60, 12, seed=3, angle=angle)
    assert city.obstacles and all(isinstance(o, Polygon) for o in city.obstacles
                                  if not isinstance(o, Circle))
    w = city.world()
    for o in city.obstacles:
        b = o.bounds if isinstance(o, Polygon) else (*np.subtract(o.center, o.radius),
                                                     *np.add(o.center, o.radius))
        assert b[0] >= 0 and b[1] >= 0 and b[2] <= 600 and b[3] <= 600
    a = math.radians(angle)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    span = 600 * (abs(math.cos(a)) + abs(math.sin(a)))
    t = np.linspace(0, span, 6001)
    free = w.with_margin(0.0)
    for k in range(int((span - 12) // 72) + 1):
        c = 6.0 + k * 72.0
        for line in (np.column_stack([np.full_like(t, c), t]),
                     np.column_stack([t, np.full_like(t, c)])):
            pts = (line - span / 2) @ rot.T + 300
            pts = pts[np.all((pts > 0) & (pts < 600), axis=1)]
            assert not points_collide(free, pts).any()
    assert math.dist(city.start, city.goal) > 500
    assert math.isfinite(lower_bound(w.obstacles, city.start, city.goal, w.lo, w.hi,
                                     margin=w.margin)[0])
    assert generate_city(600, 60, 12, seed=3, angle=angle).to_dict() == city.to_dict()


def test_city_streets_are_clear_and_start_goal_far_apart():
    city = generate_city(1000, 60, 12, seed=2)
    w = city.world()
    period = 72.0
    # every street centre line is free along its whole length
    t = np.linspace(0, 1000, 4001)
    for k in range(14):
        c = 6.0 + k * period
        assert not points_collide(w, np.column_stack([np.full_like(t, c), t])).any()
        assert not points_collide(w, np.column_stack([t, np.full_like(t, c)])).any()
    assert math.dist(city.start, city.goal) > 0.7 * 1000 * math.sqrt(2) * 0.8
    # buildings sit inside blocks: none reaches into a street
    for o in w.obstacles:
        if isinstance(o, Polygon):
            lo, hi = np.array(o.bounds[:2]), np.array(o.bounds[2:])
        else:
            lo = np.array(o.min) if isinstance(o, Rect) else np.array(o.center) - o.radius
            hi = np.array(o.max) if isinstance(o, Rect) else np.array(o.center) + o.radius
        block = np.floor((lo - 12.0) / period)
        assert np.all(lo >= 12.0 + block * period - 1e-9)
        assert np.all(hi <= 12.0 + block * period + 60.0 + 1e-9)


def test_city_rejects_bad_sizes():
    with pytest.raises(OptionError, match="size"):
        generate_city(50, 60, 12)
    with pytest.raises(OptionError, match="street"):
        generate_city(500, 60, 0)
    with pytest.raises(OptionError, match="block"):
        generate_city(500, math.nan, 12)
    with pytest.raises(OptionError, match="angle"):
        generate_city(500, 60, 12, angle=math.inf)
    with pytest.raises(OptionError, match="safety-margin"):
        generate_city(500, 60, 12, safety_margin=6.0)  # half the street: no street left


@pytest.mark.parametrize("density", sorted(DENSITY_COUNTS))
def test_scene_has_the_paper_counts_and_a_route(density):
    s = generate_scene(density, seed=1)
    assert len(s.obstacles) == DENSITY_COUNTS[density]
    assert (s.lo, s.hi, s.start, s.goal) == ((0, 0), (100, 100), (10, 10), (90, 90))
    w = s.world()
    assert math.isfinite(lower_bound(w.obstacles, s.start, s.goal, w.lo, w.hi, margin=w.margin)[0])
    assert generate_scene(density, seed=1).to_dict() == s.to_dict()


def test_scene_rejects_an_unknown_density():
    with pytest.raises(OptionError, match="density"):
        generate_scene("extreme")
    assert set(GENERATORS) == {"city", "scene"}


def test_cli_generate_city_and_scene(tmp_path, capsys):
    out = tmp_path / "city.json"
    assert main(["generate", "city", "--size", "300", "--block", "60", "--street", "12",
                 "--seed", "4", "--out", str(out)]) == 0
    city = load_scenario(out)
    assert city.to_dict() == generate_city(300, 60, 12, seed=4).to_dict()
    assert "obstacles" in capsys.readouterr().out
    turned = tmp_path / "turned.json"
    assert main(["generate", "city", "--size", "300", "--seed", "4", "--angle", "30",
                 "--safety-margin", "1.5", "--out", str(turned)]) == 0
    assert load_scenario(turned).to_dict() == generate_city(300, seed=4, angle=30,
                                                            safety_margin=1.5).to_dict()
    out2 = tmp_path / "high.json"
    assert main(["generate", "--density", "high", "--seed", "2", "--out", str(out2)]) == 0
    assert len(json.loads(out2.read_text())["obstacles"]) == 44
    # and the generated city plans end to end
    route = tmp_path / "route.json"
    assert main(["plan", str(out), "--out", str(route), "--no-plot"]) == 0
    assert json.loads(route.read_text())["success"] is True


def test_cli_generate_bad_input(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["generate"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit):
        main(["generate", "city", "--density", "low"])
    assert main(["generate", "city", "--size", "20"]) == 2
    assert "size" in capsys.readouterr().err
