"""flypath.tour: the solver's sorties never worse than the nearest-neighbour baseline's on the
same costs, every stop once, every sortie within its range or battery, every leg re-planned and
verified; the energy model; the files; ``flypath tour`` and its exit statuses."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("pyvrp")

from flypath.city import City  # noqa: E402
from flypath.cli import main  # noqa: E402
from flypath.errors import OptionError  # noqa: E402
from flypath.geometry import bezier  # noqa: E402
from flypath.path import read_path  # noqa: E402
from flypath.tour import (  # noqa: E402
    POWER_MODELS,
    RHO_AIR,
    Costs,
    SortieLimit,
    TourError,
    battery_limit,
    check_points,
    nearest_neighbour,
    plan_legs,
    plan_tours,
    range_limit,
    schedule,
    sortie_use,
)
from flypath.vehicle import G, get_vehicle  # noqa: E402
from flypath.world import bundled_scenario  # noqa: E402

# the depot at the medium scene's start, seven stops in its streets
DEPOT = (10.0, 10.0)
STOPS = [(90, 90), (50, 25), (10, 90), (90, 10), (30, 60), (70, 45), (55, 85)]
ITER = 1500  # the solver's iterations: the same sorties on any machine


@pytest.fixture(scope="module")
def scenario():
    return bundled_scenario("medium")


@pytest.fixture(scope="module")
def city(scenario):
    return City(scenario, None)  # the point model: the fastest flight times


@pytest.fixture(scope="module")
def costs(city):
    pts = np.vstack([DEPOT, STOPS]).astype(float)
    m = city.matrix(pts, ["depot"] + [f"s{k + 1}" for k in range(len(STOPS))])
    return Costs.from_matrix(m)


def _euclid(n: int, seed: int) -> Costs:
    """Costs of ``n`` random stops in a 1 km square, straight lines at 5 m/s."""
    rng = np.random.default_rng(seed)
    pts = np.vstack([[500.0, 500.0], rng.uniform(0, 1000, (n, 2))])
    d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    return Costs(("depot", *(f"s{k}" for k in range(n))), pts, d, d / 5.0,
                 np.full(d.shape, "solved"))


def _check(plan, costs, limit, service_s):
    assert sorted(plan.visits()) == list(range(1, costs.n_stops + 1))  # every stop once
    use = limit.leg_use(costs.length_m, costs.time_s)
    for s in plan.sorties:
        assert s.use == pytest.approx(sortie_use(s.stops, use, limit, service_s))
        assert s.use <= limit.budget
        nodes = np.array(s.nodes)
        assert s.flight_s == pytest.approx(costs.time_s[nodes[:-1], nodes[1:]].sum())


@pytest.mark.parametrize("range_m", [260.0, 400.0, 1000.0])
def test_solver_never_worse_than_baseline_on_route_costs(costs, range_m):
    limit = range_limit(range_m)
    plan, base = plan_tours(costs, limit, drones=2, service_s=5.0, max_iterations=ITER)
    assert plan.method == "pyvrp" and base.method == "nearest-neighbour"
    assert plan.total_flight_s <= base.total_flight_s
    _check(plan, costs, limit, 5.0)
    _check(base, costs, limit, 5.0)
    assert {s.drone for s in plan.sorties} <= {0, 1}


def test_solver_beats_baseline_on_a_larger_instance():
    costs = _euclid(25, seed=1)
    limit = range_limit(2500.0)
    plan, base = plan_tours(costs, limit, drones=3, service_s=0.0, max_iterations=3000)
    _check(plan, costs, limit, 0.0)
    _check(base, costs, limit, 0.0)
    assert len(base.sorties) >= 3  # the range forces several sorties
    assert plan.total_flight_s < 0.97 * base.total_flight_s
    assert not plan.stats.get("kept_baseline")


def test_objective_length(costs):
    limit = range_limit(400.0)
    plan, base = plan_tours(costs, limit, drones=1, objective="length", max_iterations=ITER)
    assert plan.total() == plan.total_length_m <= base.total_length_m


def test_nearest_neighbour_splits_where_the_way_home_would_not_fit():
    # a at 100 m, b at 200 m east, c 150 m north: a, b, then c (250 m from b) and home (150 m):
    # 600 m in all
    pts = np.array([[0.0, 0], [100, 0], [200, 0], [0, 150]])
    d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    c = Costs(("depot", "a", "b", "c"), pts, d, d / 5, np.full(d.shape, "solved"))
    assert nearest_neighbour(c, range_limit(600.0)) == [[1, 2, 3]]
    assert nearest_neighbour(c, range_limit(599.0)) == [[1, 2], [3]]
    assert nearest_neighbour(c, range_limit(600.0), service_s=10.0) == [[1, 2, 3]]
    # 120 s of flight at 100 W and three 10 s hovers at 150 W
    energy = SortieLimit("energy", 600.0 / 5 * 100.0 + 3 * 10 * 150.0, flight_w=100.0,
                         hover_w=150.0)
    assert nearest_neighbour(c, energy, service_s=10.0) == [[1, 2, 3]]
    assert nearest_neighbour(c, energy, service_s=10.01) == [[1, 2], [3]]


def test_schedule_longest_first_to_the_first_free_drone():
    pts = np.array([[0.0, 0], [100, 0], [200, 0], [300, 0]])
    d = np.abs(pts[:, None, 0] - pts[None, :, 0])
    c = Costs(("depot", "a", "b", "c"), pts, d, d, np.full(d.shape, "solved"))
    out = schedule([[1], [2], [3]], c, range_limit(1e4), drones=2, swap_s=50.0)
    by = {s.stops: s for s in out}
    assert by[(3,)].drone == 0 and by[(3,)].start_s == 0 and by[(3,)].end_s == 600
    assert by[(2,)].drone == 1 and by[(2,)].end_s == 400
    # the shortest goes to drone 1 (free at 400 s), after a battery swap
    assert by[(1,)].drone == 1 and by[(1,)].index == 1
    assert by[(1,)].start_s == 450 and by[(1,)].end_s == 650


def test_legs_are_the_matrix_routes_verified(city, costs):
    plan, _ = plan_tours(costs, range_limit(400.0), drones=2, max_iterations=ITER)
    for s in plan.sorties:
        legs = plan_legs(city, costs, s)
        pairs = list(zip(s.nodes[:-1], s.nodes[1:], strict=True))
        assert [(leg.frm, leg.to) for leg in legs] == pairs
        for leg in legs:
            assert leg.verification.ok
            assert leg.length_m == costs.length_m[leg.frm, leg.to]  # the same route
            assert leg.time_s == costs.time_s[leg.frm, leg.to]
            assert np.array_equal(leg.segments[0, 0], costs.points[leg.frm])
            assert np.array_equal(leg.segments[-1, 3], costs.points[leg.to])
        segs = np.concatenate([leg.segments for leg in legs])
        assert float(bezier.arc_length(segs).sum()) == pytest.approx(s.length_m)


def test_unreachable_and_bad_stops(scenario, costs):
    world = scenario.world()
    with pytest.raises(TourError, match="stop 'x' at .* inside a building") as info:
        check_points(world, ["depot", "a", "x"], [DEPOT, (90, 90), (50, 10)])
    assert info.value.bad_input
    with pytest.raises(TourError, match="the depot"):
        check_points(world, ["depot", "a"], [(50, 10), (90, 90)])
    with pytest.raises(TourError, match="given twice"):
        check_points(world, ["depot", "a", "b"], [DEPOT, (90, 90), (90, 90)])
    # s1 at (90, 90) is 113 m from the depot: 226 m there and back
    with pytest.raises(TourError, match=r"stop 's1' .* round trip .* needs 2\d\d m, above the "
                                        r"200 m") as info:
        plan_tours(costs, range_limit(200.0), drones=1)
    assert not info.value.bad_input
    # a stop without a route from the depot
    cut = costs.length_m.copy()
    cut[0, 3] = math.inf
    broken = Costs(costs.ids, costs.points, cut, costs.time_s, costs.status)
    with pytest.raises(TourError, match="stop 's3' .* no flyable route"):
        nearest_neighbour(broken, range_limit(1e4))


def test_missing_edge_between_stops_is_avoided(costs):
    t = costs.time_s.copy()
    ln = costs.length_m.copy()
    plan, _ = plan_tours(costs, range_limit(1e4), drones=1, max_iterations=ITER)
    a, b = plan.sorties[0].stops[:2]  # forbid the solver's own first step
    t[a, b] = ln[a, b] = math.inf
    cut = Costs(costs.ids, costs.points, ln, t, costs.status)
    again, _ = plan_tours(cut, range_limit(1e4), drones=1, max_iterations=ITER)
    for s in again.sorties:
        nodes = np.array(s.nodes)
        assert np.isfinite(t[nodes[:-1], nodes[1:]]).all()


def test_energy_model_momentum_theory():
    pm = POWER_MODELS["delivery-quad"]
    w = pm.mass_kg * G
    ideal = w ** 1.5 / math.sqrt(2 * RHO_AIR * pm.disc_area_m2)
    assert pm.hover_w == pytest.approx(ideal / pm.figure_of_merit / pm.efficiency)
    assert 60 < pm.hover_w < 120  # a 1 kg quadrotor hovers on about 100 W
    assert pm.cruise_w(0.0) == pytest.approx(pm.hover_w)
    assert pm.cruise_w(5.0) < pm.hover_w  # induced power falls with speed
    v = get_vehicle("delivery-quad")
    lim = battery_limit(v, 20.0, reserve=0.25)
    assert lim.kind == "energy" and lim.budget == pytest.approx(20 * 3600 * 0.75)
    assert lim.flight_w == pytest.approx(max(pm.hover_w, pm.cruise_w(v.v_max)))
    assert lim.hover_w == pm.hover_w
    heavy = POWER_MODELS["heavy-lift"]
    assert 700 < heavy.hover_w < 1500
    with pytest.raises(OptionError, match="must hover"):
        battery_limit(get_vehicle("fixed-wing"), 20.0)
    with pytest.raises(OptionError, match="point model"):
        battery_limit(None, 20.0)
    with pytest.raises(OptionError):
        range_limit(-1.0)


@pytest.fixture(scope="module")
def stops_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("tour")
    (d / "stops.csv").write_text("id,x,y\n" + "".join(f"s{k + 1},{x},{y}\n"
                                                      for k, (x, y) in enumerate(STOPS)))
    return d


def test_cli_writes_routes_missions_summary_figure(stops_csv, capsys):
    out = stops_csv / "out"
    rc = main(["tour", "medium", "--depot", "10,10", "--stops", str(stops_csv / "stops.csv"),
               "--drones", "2", "--range-m", "300", "--vehicle", "point", "--service-s", "15",
               "--iterations", str(ITER), "--origin", "47.37,8.54", "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0, text
    first = text.splitlines()[0]
    assert first.startswith("tour: medium, 7 stops, 2 drones (point)") and "verified" in first
    assert "| d1 | d1-s1 |" in text
    routes = sorted(out.glob("d?.json"))
    seen = []
    for f in routes:
        pf = read_path(f)  # the route file's schema and chain
        tour = pf.record["tour"]
        assert pf.record["verification"]["collides"] is False
        for s in tour["sorties"]:
            a, b = s["segments"]
            assert np.allclose(pf.segments[a, 0], DEPOT) and np.allclose(pf.segments[b - 1, 3],
                                                                         DEPOT)
            assert s["length_m"] <= 300
            for stop in s["stops"]:
                assert np.array_equal(pf.segments[stop["segment"], 0], stop["xy"])
                seen.append(stop["id"])
            plan = json.loads((out / f"{s['sortie']}.plan").read_text())
            items = plan["mission"]["items"]
            holds = [it for it in items if it["command"] == 16 and it["params"][0] == 15.0]
            assert len(holds) == len(s["stops"])
            assert items[-1]["command"] == 21  # lands at the depot
    assert sorted(seen) == sorted(f"s{k + 1}" for k in range(len(STOPS)))
    assert (out / "summary.md").read_text().startswith("# Tour: medium")
    assert (out / "summary.csv").read_text().startswith("drone,sortie,stops")
    assert (out / "tour.png").stat().st_size > 10_000
    # the map page draws a drone per route file
    from flypath.plotting.html import load_view

    view = load_view([f"{f.stem}={f}" for f in routes])
    assert [r.label for r in view.routes] == [f.stem for f in routes]
    assert len({r.color for r in view.routes}) == len(routes)


def test_cli_exit_statuses(stops_csv, tmp_path, capsys):
    base = ["tour", "medium", "--depot", "10,10", "--drones", "1", "--vehicle", "point",
            "--iterations", "200", "--plot", "none", "--format", "none",
            "--out", str(tmp_path / "o")]
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n90,90\n50,10\n")
    assert main([*base, "--stops", str(bad), "--range-m", "500"]) == 2
    assert "stop 's2' at (50.0, 10.0) is inside a building" in capsys.readouterr().err
    ok = str(stops_csv / "stops.csv")
    assert main([*base, "--stops", ok, "--range-m", "150"]) == 1
    err = capsys.readouterr().err
    assert "round trip" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
    assert main([*base, "--stops", ok, "--battery", "20"]) == 2
    assert "point model" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main([*base, "--stops", ok])  # neither --range-m nor --battery
    assert info.value.code == 2
