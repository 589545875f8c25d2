"""``flypath view`` and the map page (flypath.plotting.html, viewer.js): what the page holds,
its one-line errors, and the page itself in a real headless browser (Debian's chromium driven
by playwright; skipped only where either is not installed)."""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from flypath.cli import main
from flypath.errors import FlypathError
from flypath.geometry import bezier
from flypath.path import read_path
from flypath.plotting.html import (
    geo_fit,
    load_view,
    read_view_file,
    view_html,
    write_view,
)
from flypath.world import bundled_scenario, load_scenario

ROOT = Path(__file__).resolve().parents[1]
DATA = re.compile(r'<script type="application/json" id="flypath-data">(.*?)</script>', re.S)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A route planned on ``medium`` and a flight on ``popup`` (two detections, one re-plan),
    written as ``flypath plan`` and ``flypath fly`` write them."""
    d = tmp_path_factory.mktemp("view")
    route, flight = d / "route.json", d / "flight.json"
    assert main(["plan", "medium", "--seed", "0", "--out", str(route), "--no-plot"]) == 0
    assert main(["fly", "popup", "--seed", "0", "--out", str(flight), "--no-plot"]) == 0
    return {"dir": d, "route": str(route), "flight": str(flight)}


@pytest.fixture
def geo_scene(tmp_path):
    """A 1 km map with a geographic origin (Oslo)."""
    data = {"name": "oslo-km", "bounds": {"min": [0, 0], "max": [1000, 800]},
            "start": [20, 20], "goal": [980, 780], "geo": {"origin": [59.91, 10.75]},
            "obstacles": [{"type": "rect", "min": [300, 200], "max": [500, 600]},
                          {"type": "circle", "center": [750, 400], "radius": 60}]}
    path = tmp_path / "oslo.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return str(path)


def _data(page: str):
    return json.loads(DATA.search(page).group(1))


# --- what a file is ----------------------------------------------------------------------------

def test_kinds(files, tmp_path):
    assert read_view_file("medium").kind == "scenario"
    scene = tmp_path / "scene.json"
    scene.write_text((resources.files("flypath") / "data" / "scenarios" / "medium.json")
                     .read_text(encoding="utf-8"), encoding="utf-8")
    assert read_view_file(str(scene)).kind == "scenario"
    route = read_view_file(files["route"])
    assert (route.kind, route.drone) == ("route", None)
    assert route.segments.shape == read_path(files["route"]).segments.shape
    flight = read_view_file("d7=" + files["flight"])
    assert (flight.kind, flight.drone) == ("flight", "d7")
    # a route written before the files carried their format: told by its keys
    old = json.loads(Path(files["route"]).read_text(encoding="utf-8"))
    del old["format"]
    legacy = tmp_path / "old.json"
    legacy.write_text(json.dumps(old), encoding="utf-8")
    assert read_view_file(str(legacy)).kind == "route"


@pytest.mark.parametrize("args, needle", [
    (["nope.json"], "nope.json: no such file"),
    (["medium", "popup"], "popup: a second scenario"),
    (["=ROUTE"], "expected DRONE=FILE"),
    (["d1=medium"], "a scenario takes no drone id"),
    (["SIM"], "a flypath simulation file"),
    (["LIST"], "expected a JSON object"),
    (["NOTJSON"], "not valid JSON"),
    (["ROUTE", "FLIGHT"], "on scenario 'popup'"),
    (["BARE"], "bare.json: scenario: missing required key"),
])
def test_bad_input_is_one_line_and_exit_2(files, tmp_path, monkeypatch, capsys, args, needle):
    (tmp_path / "sim.json").write_text('{"format": "flypath-simulation/1"}', encoding="utf-8")
    (tmp_path / "list.json").write_text("[1, 2]", encoding="utf-8")
    (tmp_path / "bad.json").write_text("{nope", encoding="utf-8")
    bare = json.loads(Path(files["route"]).read_text(encoding="utf-8"))
    del bare["scenario"]
    (tmp_path / "bare.json").write_text(json.dumps(bare), encoding="utf-8")
    names = {"ROUTE": files["route"], "FLIGHT": files["flight"], "SIM": "sim.json",
             "LIST": "list.json", "NOTJSON": "bad.json", "BARE": "bare.json"}
    argv = [re.sub(r"[A-Z]+$", lambda m: names.get(m.group(0), m.group(0)), a) for a in args]
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FlypathError):  # ViewError, or the route reader's own
        load_view(argv)
    capsys.readouterr()
    assert main(["view", *argv, "--html", "out.html"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and needle in err, err
    assert not (tmp_path / "out.html").exists()


# --- what the page holds -----------------------------------------------------------------------

def test_svg_holds_the_obstacles_and_each_segment_as_a_cubic(files):
    view = load_view(["medium", files["route"]])
    page = view_html(view)
    shapes = re.search(r'<g id="obstacle-shapes">(.*?)</g>', page).group(1)
    assert len(re.findall(r"<(rect|circle|path) ", shapes)) == len(bundled_scenario("medium")
                                                                  .obstacles)
    segs = read_path(files["route"]).segments
    ds = re.findall(r'<path class="seg" data-r="0" data-s="(\d+)" d="([^"]+)"', page)
    assert [int(s) for s, _ in ds] == list(range(len(segs)))
    for (_, d), seg in zip(ds, segs, strict=True):
        m = re.fullmatch(r"M(\S+) (\S+)C(\S+) (\S+) (\S+) (\S+) (\S+) (\S+)", d)
        assert m, d
        np.testing.assert_allclose(np.array(m.groups(), float).reshape(4, 2), seg, atol=0.006)
    data = _data(page)
    (r,) = data["routes"]
    np.testing.assert_allclose(r["len"], bezier.arc_length(segs), atol=1e-3)
    rec = read_path(files["route"]).record
    assert r["min_clearance_m"] == rec["verification"]["min_clearance_m"]
    assert r["flight_time_s"] == rec["flyability"]["flight_time_s"]
    # sampled clearance is never below the exact one (it is a minimum over fewer points)
    assert min(r["clear"]) >= r["min_clearance_m"] - 1e-6
    assert data["geo"] is None  # the bundled scenes have no geographic origin


def test_script_data_cannot_close_its_element(files):
    evil = "</script><script>alert(1)</script><!--"
    page = view_html(load_view([f"{evil}={files['route']}"]))
    assert page.count("</script>") == 2  # the data's and the viewer's, nothing else
    assert "<script>alert(1)" not in page
    assert _data(page)["routes"][0]["label"] == evil  # and the label reads back as it was
    assert "&lt;/script&gt;&lt;script&gt;alert(1)" in page  # the legend: escaped text


def test_flight_draws_its_plans_and_detections(files):
    rec = json.loads(Path(files["flight"]).read_text(encoding="utf-8"))
    view = load_view([files["flight"]])
    assert view.scenario.name == "popup"
    kinds = [r.kind for r in view.routes]
    assert kinds.count("flight") == 1 and kinds.count("plan") == len(rec["plans"]) - 1 >= 1
    assert kinds.index("flight") > max(i for i, k in enumerate(kinds) if k == "plan")
    np.testing.assert_allclose(view.detections, [e["position"] for e in rec["events"]])
    page = view_html(view)
    assert page.count('class="marker detection"') == len(rec["events"]) == 2
    popups = re.search(r'<g class="popup">(.*?)</g>', page).group(1)
    assert len(re.findall(r"<(rect|circle|path) ", popups)) == len(view.scenario.events)
    flown = next(r for r in _data(page)["routes"] if r["kind"] == "flight")
    assert flown["min_clearance_m"] == rec["verification"]["min_clearance_m"]
    # the flight is measured to its pop-ups too: never clearer than the exact check says
    assert min(flown["clear"]) >= flown["min_clearance_m"] - 1e-6


def test_geo_fit_is_centimetre_exact_on_a_city(geo_scene):
    pytest.importorskip("pyproj")
    from flypath.world.geo import LocalFrame

    scene = load_scenario(geo_scene)
    fit = geo_fit(scene)
    assert fit is not None and fit["max_error_m"] < 0.01
    # independently of the fit's own grid: random points against the projection
    pts = np.random.default_rng(1).uniform(scene.lo, scene.hi, (200, 2))
    u = (pts - fit["mid"]) / np.asarray(fit["half"])
    basis = np.stack([u[:, 0] ** i * u[:, 1] ** j for i, j in fit["powers"]], axis=1)
    got = np.column_stack([basis @ fit["lon"], basis @ fit["lat"]])
    truth = LocalFrame(59.91, 10.75).to_lonlat(pts)
    err_m = np.abs(got - truth) * [111_320 * np.cos(np.radians(59.91)), 111_320]
    assert err_m.max() < 0.01
    assert geo_fit(bundled_scenario("medium")) is None


def test_without_pyproj_the_page_reads_out_metres_only(geo_scene, tmp_path, monkeypatch):
    from flypath.world import geo

    def missing(self, xy):
        raise FlypathError("geographic coordinates need pyproj: pip install 'flypath[geo]'")

    monkeypatch.setattr(geo.LocalFrame, "to_lonlat", missing)
    page = write_view(tmp_path / "g.html", load_view([geo_scene]))
    assert page.geographic is False
    assert "pyproj" in _data((tmp_path / "g.html").read_text(encoding="utf-8"))["geo"]["error"]
    monkeypatch.undo()
    if importlib.util.find_spec("pyproj") is not None:
        assert write_view(tmp_path / "g.html", load_view([geo_scene])).geographic is True


# --- the command and the package --------------------------------------------------------------

def test_cli_writes_view_html_by_default(files, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["view", "popup", files["route"], f"d2={files['flight']}"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and out.startswith("wrote view.html: popup, 14 obstacles, "
                                                   "2 routes"), out
    page = (tmp_path / "view.html").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and "flypathView" in page
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", page)  # nothing fetched
    assert main(["view", "medium", "--html", "sub.html", "--title", "T"]) == 0
    assert "<title>T</title>" in (tmp_path / "sub.html").read_text(encoding="utf-8")


def test_assets_are_package_data():
    for name in ("viewer.js", "viewer.css"):
        assert (resources.files("flypath") / "plotting" / name).is_file()
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"]["package-data"]["flypath"]
    assert "plotting/*.js" in patterns and "plotting/*.css" in patterns


@pytest.fixture(scope="module")
def route3d_file(tmp_path_factory):
    """A 3-D route (``flypath plan3d``) on a 400 m city with 5-100 m buildings, cruise 60 m."""
    from flypath.world.generate import generate_city

    d = tmp_path_factory.mktemp("view3d")
    scene = generate_city(400, seed=0, heights=(5.0, 100.0)).to_dict()
    scene["altitude"] = {"min": 30, "max": 90}
    path = d / scene["name"]  # the route file names its scene; the page loads it from there
    path.write_text(json.dumps(scene), encoding="utf-8")
    out = d / "r3d.json"
    assert main(["plan3d", str(path), "--altitudes", "60", "--out", str(out), "--no-plot"]) == 0
    return str(out)


def test_a_3d_route_carries_its_altitudes_per_segment(route3d_file, files):
    from flypath.plan3d import route_of

    pf = read_path(route3d_file)
    route = route_of(pf.record, pf.segments)
    page = view_html(load_view([route3d_file]))
    r = _data(page)["routes"][0]
    alt = np.array(r["alt"])
    assert alt.shape == (len(pf.segments), 2) and (alt[:, 0] <= alt[:, 1]).all()
    assert alt[0, 0] == pytest.approx(route.profile.z[0], abs=0.01)  # the climb starts there
    assert alt[-1, 0] == pytest.approx(route.profile.z[-1], abs=0.01)
    assert alt.max() == pytest.approx(route.profile.z.max(), abs=0.01) and alt.max() <= 60.0
    assert (np.ptp(alt, axis=1) > 1).any()
    # against dense samples of the profile along each segment
    s = np.concatenate([[0.0], np.cumsum(bezier.arc_length(pf.segments))])
    for i in range(len(pf.segments)):
        z = route.profile.at(np.linspace(s[i], s[i + 1], 2001))
        assert alt[i, 0] == pytest.approx(z.min(), abs=0.01)
        assert alt[i, 1] == pytest.approx(z.max(), abs=0.01)
    assert "3-D: take-off 0 to" in r["summary3d"] and "certified" in r["summary3d"]
    assert "cruise 60 m" in page  # in the legend
    # a level route has none
    level = _data(view_html(load_view([files["route"]])))["routes"][0]
    assert level["alt"] is None and level["summary3d"] == ""


def _strip_points(page: str, element: str) -> np.ndarray:
    m = re.search(rf'<{element} class="{"alt" if element == "polyline" else "roofs"}" '
                  r'points="([^"]+)"', page)
    assert m, element
    return np.array([[float(v) for v in p.split(",")] for p in m.group(1).split()])


def test_a_3d_route_draws_its_altitude_along_it_under_the_map(route3d_file, files):
    """The profile strip: the route's altitude against the distance along it (drawing units
    back to metres) is the profile's, from the take-off to the landing, above the roofs it
    passes over; a level route's page has none."""
    from flypath.plan3d import route_of
    from flypath.plotting.html import STRIP_H, STRIP_W

    pf = read_path(route3d_file)
    route = route_of(pf.record, pf.segments)
    page = view_html(load_view([route3d_file]))
    data = _data(page)
    assert '<body class="with-strip">' in page and data["routes"][0]["strip"]
    smax = data["strip"]["smax"]
    length = float(bezier.arc_length(pf.segments).sum())
    assert smax == pytest.approx(length, rel=1e-5)  # sampled distances
    ticks = [float(t) for t in re.findall(r'<span class="tick y"[^>]*>([\d.]+)</span>', page)]
    zmax = 1.08 * 90.0  # the band's ceiling is above the route
    assert ticks[0] == 0 and max(ticks) < zmax
    alt = _strip_points(page, "polyline")
    s = alt[:, 0] / STRIP_W * smax
    z = (1.0 - alt[:, 1] / STRIP_H) * zmax
    assert s[0] == pytest.approx(0.0, abs=0.01) and s[-1] == pytest.approx(length, abs=0.01)
    assert np.all(np.diff(s) >= -1e-6)
    np.testing.assert_allclose(z, route.profile.at(s), atol=0.01 * zmax / STRIP_H + 1e-3)
    roofs = _strip_points(page, "polygon")[1:-1]
    top = (1.0 - roofs[:, 1] / STRIP_H) * zmax
    assert top.max() > 5.0  # it passes over roofs (the scene's are 5-100 m)
    assert np.all(z >= top - 0.02)  # and stays above them plus the margin
    level = view_html(load_view([files["route"]]))
    assert 'id="profile"' not in level and _data(level)["strip"] is None


# --- in a real browser -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    exe = shutil.which("chromium")
    if exe is None:
        pytest.skip("no chromium on PATH (apt-get install chromium)")
    with sync_api.sync_playwright() as p:
        # --no-sandbox: chromium's sandbox refuses to start as root (CI containers); playwright
        # passes it by default too (chromium_sandbox=False), said here so as not to rely on that
        b = p.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-gpu"])
        yield b
        b.close()


def _open(browser, path):
    page = browser.new_page(viewport={"width": 1000, "height": 700})
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type in ("error", "warning")
            else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: errors.append(f"request {r.url}")
            if not r.url.startswith("file:") else None)
    page.goto(Path(path).resolve().as_uri())
    return page, errors


def _screen_point(page, selector, fraction=0.5):
    """Where on the screen the point ``fraction`` along the path ``selector`` is."""
    return page.evaluate("""([sel, f]) => {
        const el = document.querySelector(sel);
        const q = el.getPointAtLength(el.getTotalLength() * f);
        const pt = document.getElementById('map').createSVGPoint();
        pt.x = q.x; pt.y = q.y;
        const s = pt.matrixTransform(el.getScreenCTM());
        return [s.x, s.y]; }""", [selector, fraction])


def test_page_in_a_browser(browser, files, tmp_path):
    out = tmp_path / "page.html"
    assert main(["view", "popup", files["route"], f"d2={files['flight']}",
                 "--html", str(out)]) == 0
    page, errors = _open(browser, out)
    assert errors == [], errors  # loaded and ran without an error
    route = page.locator('g.route.route[data-r="1"] path.seg')  # r 0: the flight's old plan
    assert route.count() == len(read_path(files["route"]).segments)
    for i in range(route.count()):
        box = route.nth(i).bounding_box()
        assert box is not None and box["width"] + box["height"] > 1, box
    # hover the middle of segment 2: the readout names it and gives its length
    seg = read_path(files["route"]).segments[2:3]
    page.mouse.move(*_screen_point(page, 'g.route.route .seg[data-s="2"]'))
    text = page.inner_text("#readout")
    assert "segment 2 of" in text and f"{bezier.arc_length(seg)[0]:.2f} m" in text, text
    assert "flight time" in text and "(exact)" in text, text
    assert page.locator("#highlight").get_attribute("d").startswith("M")
    assert re.match(r"x \d+\.\d\d m, y \d+\.\d\d m$", page.inner_text("#pointer"))
    # the pixels: the route's colour is on the screen
    shot = tmp_path / "page.png"
    page.screenshot(path=str(shot))
    import matplotlib.image as mpimg

    rgb = (mpimg.imread(str(shot))[..., :3] * 255).round()
    assert (np.abs(rgb - [0x1F, 0x77, 0xB4]).sum(axis=-1) < 30).sum() > 200
    # zoom about the pointer, pan, fit, legend toggle
    home = page.get_attribute("#map", "viewBox")
    w0 = float(home.split()[2])
    page.mouse.wheel(0, -300)
    assert float(page.get_attribute("#map", "viewBox").split()[2]) < 0.8 * w0
    page.mouse.move(500, 400)
    page.mouse.down()
    page.mouse.move(600, 450, steps=4)
    page.mouse.up()
    page.click("#fit")
    assert page.get_attribute("#map", "viewBox") == home
    page.uncheck('#legend input[data-r="1"]')
    assert page.locator('g.route[data-r="1"]').is_hidden()
    assert errors == [], errors
    page.close()


def test_3d_route_readout_in_a_browser(browser, route3d_file, tmp_path):
    out = tmp_path / "page3d.html"
    assert main(["view", route3d_file, "--html", str(out)]) == 0
    page, errors = _open(browser, out)
    page.mouse.move(*_screen_point(page, 'g.route .seg[data-s="0"]', 0.3))
    text = page.inner_text("#readout")
    assert re.search(r"altitude \d+\.\d\u2013\d+\.\d m above the ground", text), text
    assert "cruise 60 m" in text and "certified" in text, text
    hl = page.locator("#strip-hl")  # the segment's stretch shaded on the profile strip
    assert hl.is_visible() and float(hl.get_attribute("x")) == pytest.approx(0.0, abs=1e-6)
    # hover the strip 40 % along: the segment there is read out and shaded
    data = page.evaluate("window.flypathView.data")
    r = data["routes"][0]
    box = page.locator("#strip").bounding_box()
    page.mouse.move(box["x"] + 0.4 * box["width"], box["y"] + 0.5 * box["height"])
    at = 0.4 * data["strip"]["smax"]
    s = next(i for i in range(len(r["len"])) if at < r["s0"][i] + r["len"][i])
    assert f"segment {s} of {len(r['len'])}" in page.inner_text("#readout")
    k = data["strip"]["width"] / data["strip"]["smax"]
    assert float(hl.get_attribute("x")) == pytest.approx(r["s0"][s] * k, rel=1e-6)
    page.mouse.move(box["x"] + 0.5 * box["width"], box["y"] - 200)  # off the strip, the map
    page.uncheck('#legend input[data-r="0"]')
    assert page.locator("g.strip-route").is_hidden() and hl.is_hidden()
    assert errors == [], errors
    page.close()


def test_lat_lon_readout_in_a_browser(browser, geo_scene, tmp_path):
    pytest.importorskip("pyproj")
    from flypath.world.geo import LocalFrame

    out = tmp_path / "geo.html"
    write_view(out, load_view([geo_scene]))
    page, errors = _open(browser, out)
    x, y = _screen_point(page, "rect.bounds", 0.1)  # on the bottom edge, 10 % of the way round
    page.mouse.move(x, y)
    text = page.inner_text("#pointer")
    m = re.search(r"x (\S+) m, y (\S+) m \u00b7 lat (\S+), lon (\S+)", text)
    assert m, text
    xy = [float(m.group(1)), float(m.group(2))]
    lon, lat = LocalFrame(59.91, 10.75).to_lonlat(xy)[0]
    assert abs(float(m.group(3)) - lat) < 2e-7 and abs(float(m.group(4)) - lon) < 2e-7
    assert errors == [], errors
    page.close()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))


def test_the_altitude_strip_of_a_long_route_stays_near_its_sample_budget():
    """A 3-D route of 1 000 segments: the strip keeps about STRIP_POINTS samples (every k-th
    of the route's own, the last kept), from the take-off to the landing."""
    from flypath.geometry.bezier import straight
    from flypath.plotting.html import STRIP_POINTS, _strip
    from flypath.route3d import Profile, Route3D
    from flypath.world.generate import generate_city

    x = np.linspace(10.0, 390.0, 1001)
    segs = straight(np.column_stack([x[:-1], np.full(1000, 200.0)]),
                    np.column_stack([x[1:], np.full(1000, 200.0)]))
    length = float(bezier.arc_length(segs).sum())
    route = Route3D(segs, Profile(np.array([0.0, 100.0, length]), np.array([5.0, 40.0, 40.0])),
                    0.0, 0.0, 40.0)
    st = _strip(route, generate_city(400, seed=0, heights=(5.0, 100.0)))
    assert STRIP_POINTS <= st.s.shape[0] <= 2 * STRIP_POINTS
    assert st.s[0] == 0.0 and st.s[-1] == pytest.approx(length)
    np.testing.assert_allclose(st.z, route.profile.at(st.s), atol=1e-9)
    assert st.roofs.shape == st.s.shape and (st.roofs >= 0).all()
