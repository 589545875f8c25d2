"""Resource limits (flypath.limits) and files only where they belong (issue 15, points 4 and 6).

Each limit is refused with its number in the message, before the work it guards; the
``FLYPATH_LIMITS`` override raises it. A route's ``scenario`` is taken beside the route and read
only as a regular file (a FIFO or a device is refused at once: the subprocesses have a timeout,
so a hang fails the test); a ROS map's ``image:`` stays in its folder, refused alike whether the
outside file exists or not; names read from files reach the terminal as one line; a read-only
install (no writable numba cache anywhere) runs.
"""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pytest

import flypath
from flypath import limits
from flypath.cli import main
from flypath.errors import OptionError, ScenarioError
from flypath.world import bundled_scenario, scenario_from_dict

ROOT = Path(flypath.__file__).parent
LOW = bundled_scenario("low")
FREE_SCENE = {"name": "free", "bounds": {"min": [0, 0], "max": [100, 100]}, "start": [10, 10],
              "goal": [90, 90], "obstacles": [], "geo": {"origin": [51.5, -0.12]}}


@pytest.fixture(autouse=True)
def _no_overrides(monkeypatch):
    monkeypatch.delenv(limits.ENV, raising=False)


def _number(name: str) -> str:
    value = limits.limit(name)
    return f"{value}" if isinstance(value, int) else f"{value:g}"


def _refused(exc: pytest.ExceptionInfo[Exception], name: str) -> None:
    text = str(exc.value)
    assert _number(name) in text and f"'{name}' limit" in text and limits.ENV in text, text


# ----------------------------------------------------------------------------------- limits


def test_planner_samples_and_sides():
    from flypath.planners.bezier_rrt import BezierRRTOptions
    from flypath.planners.flyable import FlyableOptions
    from flypath.planners.g2_bezier_rrt import G2BezierRRTOptions
    from flypath.planners.rrt_piecewise_bezier import RRTPiecewiseBezierOptions

    for options in (BezierRRTOptions, G2BezierRRTOptions, RRTPiecewiseBezierOptions):
        with pytest.raises(OptionError) as exc:
            options(samples=10**9)
        _refused(exc, "samples")
        options(samples=limits.limit("samples"))  # the limit itself is allowed
    with pytest.raises(OptionError) as exc:
        FlyableOptions(sides=10**9)
    _refused(exc, "sides")


def test_cli_samples_sides_tolerance_size_one_line(tmp_path, capsys):
    cases = [
        (["plan", "--planner", "bezier-rrt", "--samples", "1000000000", "--no-plot",
          "--out", str(tmp_path / "r.json")], "samples"),
        (["shortest", "low", "--sides", "1000000000"], "sides"),
        (["generate", "city", "--size", "1e9", "--out", str(tmp_path / "c.json")], "city_size"),
    ]
    for argv, name in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and _number(name) in err, err
    assert not (tmp_path / "r.json").exists() and not (tmp_path / "c.json").exists()


def test_export_tolerance():
    from flypath.export import waypoints

    seg = np.array([[[0.0, 0.0], [1.0, 1.0], [2.0, 1.0], [3.0, 0.0]]])
    t0 = time.perf_counter()
    with pytest.raises(OptionError) as exc:
        waypoints(seg, 1e-300)
    assert time.perf_counter() - t0 < 1.0
    _refused(exc, "tolerance")
    assert len(waypoints(seg, limits.limit("tolerance"))) > 2


def test_city_blocks_counted_before_generating():
    from flypath.world.generate import generate_city

    t0 = time.perf_counter()
    with pytest.raises(OptionError) as exc:
        generate_city(size=10_000, block=11, street=5)  # 390 625 blocks
    assert time.perf_counter() - t0 < 1.0
    _refused(exc, "obstacles")


def test_theta_grid_cells():
    from flypath.planners.theta_rrt import occupancy_grid
    from flypath.world.obstacles import World

    world = World.from_obstacles([0, 0], [1e7, 1e7])  # a 10 000 km map: 10^14 cells of 1 m
    with pytest.raises(OptionError) as exc:
        occupancy_grid(world, 1.0)
    _refused(exc, "grid_cells")
    assert occupancy_grid(world, 1e4).shape == (1000, 1000)


def test_obstacle_count_refused_before_the_schema():
    data = dict(FREE_SCENE, obstacles=[{"type": "circle", "center": [50, 50], "radius": 1}]
                * (limits.limit("obstacles") + 1))
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(data)
    assert time.perf_counter() - t0 < 1.0  # the schema alone takes seconds on 100 000
    _refused(exc, "obstacles")


def test_geojson_feature_count(tmp_path):
    from flypath.world.importers import import_geojson

    f = tmp_path / "many.geojson"
    f.write_text(json.dumps({"type": "FeatureCollection",
                             "features": [{}] * (limits.limit("features") + 1)}))
    with pytest.raises(ScenarioError) as exc:
        import_geojson(f, origin=(51.5, -0.12), start=[0, 0], goal=[1, 1])
    _refused(exc, "features")


def _png_header(width: int, height: int) -> bytes:
    """A PNG whose header claims ``width`` x ``height`` grey pixels and whose data is a few
    bytes: decoding it would allocate the claim."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + \
            struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + \
        chunk(b"IDAT", zlib.compress(b"\x00" * 64)) + chunk(b"IEND", b"")


def _ros_map(folder: Path, image: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    y = folder / "map.yaml"
    y.write_text(f"image: {image}\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\n")
    return y


def test_grid_pixels_from_the_header(tmp_path):
    from flypath.world.importers import import_movingai, import_ros_map

    y = _ros_map(tmp_path, "bomb.png")
    for side in (6000, 100_000):  # 3.6 10^7 pixels claimed (ours), 10^10 (Pillow's cap too)
        (tmp_path / "bomb.png").write_bytes(_png_header(side, side))
        t0 = time.perf_counter()
        with pytest.raises(ScenarioError) as exc:
            import_ros_map(y, start=[1, 1], goal=[2, 2])
        assert time.perf_counter() - t0 < 2.0
        _refused(exc, "grid_pixels")
        assert side != 6000 or "6000 x 6000 pixels" in str(exc.value)
    m = tmp_path / "big.map"
    m.write_text("type octile\nheight 100000\nwidth 100000\nmap\n")
    with pytest.raises(ScenarioError) as exc:
        import_movingai(m, start=[1, 1], goal=[2, 2])
    _refused(exc, "grid_pixels")


def test_override_raises_a_limit_and_is_checked(monkeypatch, tmp_path):
    from flypath.planners.bezier_rrt import BezierRRTOptions
    from flypath.world.importers import import_movingai

    monkeypatch.setenv(limits.ENV, "samples=20000, grid_pixels=4")
    assert BezierRRTOptions(samples=15_000).samples == 15_000
    m = tmp_path / "small.map"
    m.write_text("type octile\nheight 3\nwidth 3\nmap\n...\n...\n...\n")
    with pytest.raises(ScenarioError, match=r"at most 4 pixels"):  # lowered, too
        import_movingai(m, start=[0.5, 0.5], goal=[2.5, 2.5])
    for bad in ("samples", "samples=lots", "nosuch=3", "samples=-1"):
        monkeypatch.setenv(limits.ENV, bad)
        with pytest.raises(OptionError, match=limits.ENV):
            BezierRRTOptions(samples=30)


def test_file_bytes(monkeypatch, tmp_path):
    from flypath._files import read_regular

    f = tmp_path / "f.json"
    f.write_text("x" * 100)
    assert len(read_regular(f)) == 100
    monkeypatch.setenv(limits.ENV, "file_bytes=10")
    with pytest.raises(ScenarioError, match="at most 10 bytes"):
        read_regular(f)


def test_geojson_projected_once(monkeypatch, tmp_path):
    """One projection for the whole file, not one per footprint (it was 9 ms or more each)."""
    from flypath.world import geo
    from flypath.world.importers import import_geojson

    calls = []
    to_xy = geo.LocalFrame.to_xy
    monkeypatch.setattr(geo.LocalFrame, "to_xy", lambda self, p: calls.append(1) or to_xy(self, p))
    square = [[-0.12, 51.5], [-0.1199, 51.5], [-0.1199, 51.5001], [-0.12, 51.5001], [-0.12, 51.5]]
    feats = [{"type": "Feature", "properties": {},
              "geometry": {"type": "Polygon",
                           "coordinates": [[[x + 0.001 * i, y] for x, y in square]]}}
             for i in range(20)]
    f = tmp_path / "b.geojson"
    f.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    data = import_geojson(f, origin=(51.5, -0.12), start=[-5, -5], goal=[200, 20])
    assert len(data["obstacles"]) == 20 and len(calls) == 1
    xs = [o["points"][0][0] if "points" in o else o["min"][0] for o in data["obstacles"]]
    assert xs == sorted(xs) and 60 < xs[1] - xs[0] < 80  # each footprint its own place


# ------------------------------------------------------------------ files where they belong


def _run(args: list[str], cwd: Path, timeout: float = 60.0, **env: str
         ) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "flypath", *args], cwd=cwd, timeout=timeout,
                          capture_output=True, text=True, env={**os.environ, **env})


@pytest.fixture(scope="module")
def route(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("route")
    (folder / "free.json").write_text(json.dumps(FREE_SCENE))
    assert main(["plan", str(folder / "free.json"), "--no-plot",
                 "--out", str(folder / "route.json")]) == 0
    return json.loads((folder / "route.json").read_text())


def _route_naming(route: dict, folder: Path, scenario: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / "route.json"
    p.write_text(json.dumps({**route, "scenario": scenario}))
    return p


def test_route_scenario_beside_the_route(route, tmp_path):
    """The scenario file is found beside the route whatever the working directory (it was
    looked for in the working directory)."""
    here = tmp_path / "routes"
    (here / "scenes").mkdir(parents=True)
    (here / "scenes" / "free.json").write_text(json.dumps(FREE_SCENE))
    r = _route_naming(route, here, "scenes/free.json")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "mission.csv"
    res = _run(["export", str(r), "--format", "csv", "--out", str(out)], elsewhere)
    assert res.returncode == 0, res.stderr
    assert out.exists()


@pytest.mark.parametrize("kind", ["fifo", "device", "directory"])
@pytest.mark.parametrize("command", ["export", "simulate"])
def test_route_scenario_must_be_a_regular_file(route, tmp_path, kind, command):
    here = tmp_path / "r"
    here.mkdir()
    if kind == "fifo":
        os.mkfifo(here / "scene.json")
        ref = "scene.json"
    elif kind == "device":
        ref = "/dev/zero"
    else:
        (here / "scene.json").mkdir()
        ref = "scene.json"
    r = _route_naming(route, here, ref)
    args = ["export", str(r), "--format", "csv", "--out", str(here / "m.csv")] \
        if command == "export" else ["simulate", str(r), "--no-plot", "--out",
                                     str(here / "sim.json")]
    # a hang is a TimeoutExpired: a failure; the plain kernels (FLYPATH_JIT=off): the run stops
    # at the file, before any kernel runs, and 0.6 s sooner without importing numba
    res = _run(args, tmp_path, timeout=30.0, FLYPATH_JIT="off")
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "not a regular file" in lines[0], res.stderr
    assert {"fifo": "FIFO", "device": "device", "directory": "directory"}[kind] in lines[0]


def test_bundled_name_stays_bundled(route, tmp_path):
    from flypath.cli.common import route_scenario

    (tmp_path / "low").write_text("not json")  # a file of a bundled scene's name beside it
    assert route_scenario("low", str(tmp_path / "route.json")).name == "low"


def test_ros_image_kept_in_its_folder(tmp_path):
    from PIL import Image

    from flypath.world.importers import import_map, import_ros_map

    Image.new("L", (4, 4), 255).save(tmp_path / "outside.png")
    maps = tmp_path / "maps"
    messages = []
    for image in ("../outside.png", "../missing.png", str(tmp_path / "outside.png")):
        with pytest.raises(ScenarioError) as exc:
            import_ros_map(_ros_map(maps, image), start=[0.5, 0.5], goal=[3.5, 3.5])
        messages.append(exc.value.message)
    assert len(set(messages)) == 1 and "--allow-outside-image" in messages[0]
    os.symlink(tmp_path / "outside.png", maps / "link.png")  # a link out is out too
    with pytest.raises(ScenarioError, match="outside the folder"):
        import_ros_map(_ros_map(maps, "link.png"), start=[0.5, 0.5], goal=[3.5, 3.5])
    data = import_map(_ros_map(maps, "../outside.png"), start=[0.5, 0.5], goal=[3.5, 3.5],
                      allow_outside_image=True)
    assert data["obstacles"] == []
    shutil.copy(tmp_path / "outside.png", maps / "inside.png")
    assert import_ros_map(_ros_map(maps, "inside.png"), start=[0.5, 0.5],
                          goal=[3.5, 3.5])["obstacles"] == []


def test_ros_image_escape_on_the_command_line(tmp_path, capsys):
    y = _ros_map(tmp_path / "maps", "../../../etc/hostname")
    assert main(["import", str(y), "--start", "1,1", "--goal", "2,2",
                 "--out", str(tmp_path / "s.json")]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "outside the folder" in err


def test_names_reach_the_terminal_as_one_line(tmp_path, capsys):
    forged = "free\nroute found: forged, \x1b[32mverified\x1b[0m"
    scene = tmp_path / "evil.json"
    scene.write_text(json.dumps({**FREE_SCENE, "name": forged}))
    assert main(["plan", str(scene), "--no-plot", "--out", str(tmp_path / "r.json")]) == 0
    assert main(["shortest", str(scene)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 and all("\x1b" not in line for line in out)
    assert out[0].startswith("route found: free\\nroute found: forged, \\x1b[32m")


def _read_only_copy(dest: Path) -> tuple[Path, Path]:
    """The package copied under ``dest`` with nowhere to write a cache: every ``__pycache__``
    (numba's in-tree cache) and the home's ``.cache`` (its user-wide one) are plain files, so
    that even root cannot make the folders (chmod alone does not stop root), and then every
    file made read-only."""
    src = dest / "src"
    shutil.copytree(ROOT, src / "flypath", ignore=shutil.ignore_patterns("__pycache__"))
    for d in [src, *[p for p in src.rglob("*") if p.is_dir()]]:
        (d / "__pycache__").write_text("")
    home = dest / "home"
    home.mkdir()
    (home / ".cache").write_text("")
    for p in [*dest.rglob("*")]:
        p.chmod(p.stat().st_mode & ~0o222)
    return src, home


def test_read_only_install_runs(tmp_path):
    """A read-only package and home, no NUMBA_CACHE_DIR: a command that imports the compiled
    kernels decorates them without a disk cache and says so once (numba would refuse a cached
    kernel at import); a small plan runs on the plain kernels (nothing to cache) and starts no
    warm-up (there is nowhere to write its mark)."""
    src, home = _read_only_copy(tmp_path / "ro")
    work = tmp_path / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME", "NUMBA_DISABLE_JIT", "FLYPATH_JIT")}
    env.update(HOME=str(home), PYTHONPATH=str(src), PYTHONDONTWRITEBYTECODE="1")
    try:
        res = subprocess.run([sys.executable, "-m", "flypath", "scenes"], cwd=work,
                             env={**env, "FLYPATH_JIT": "on"}, capture_output=True, text=True,
                             timeout=600)
        assert res.returncode == 0, res.stderr[-2000:]
        notices = [line for line in res.stderr.splitlines() if "no writable cache" in line]
        assert len(notices) == 1, res.stderr
        res = subprocess.run([sys.executable, "-m", "flypath", "plan", "--no-plot", "--out",
                              str(work / "route.json")], cwd=work, env=env,
                             capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stderr[-2000:]
        assert "route found: medium" in res.stdout and (work / "route.json").exists()
        assert "no writable cache" not in res.stderr and "background" not in res.stderr
        where = subprocess.run([sys.executable, "-c", "import flypath; print(flypath.__file__)"],
                               cwd=work, env=env, capture_output=True, text=True, timeout=60)
        assert where.stdout.strip() == str(src / "flypath" / "__init__.py")  # the copy ran
    finally:
        for p in [tmp_path / "ro", *(tmp_path / "ro").rglob("*")]:
            p.chmod(p.stat().st_mode | 0o200)


@pytest.mark.parametrize("kind", ["fifo", "device", "directory"])
@pytest.mark.parametrize("command", ["plan", "export"])
def test_files_typed_on_the_command_line_must_be_regular(tmp_path, kind, command):
    """The scenario of `plan` and the route of `export`, given on the command line: a FIFO, a
    device or a directory is refused at once, not read forever."""
    if kind == "fifo":
        os.mkfifo(tmp_path / "x.json")
        path = str(tmp_path / "x.json")
    elif kind == "device":
        path = "/dev/zero"
    else:
        (tmp_path / "x.json").mkdir()
        path = str(tmp_path / "x.json")
    args = ["plan", path, "--no-plot"] if command == "plan" else \
        ["export", path, "--format", "csv", "--origin", "47,8", "--out", str(tmp_path / "m.csv")]
    # a hang is a TimeoutExpired: a failure; the plain kernels (FLYPATH_JIT=off): the run stops
    # at the file, before any kernel runs, and 0.6 s sooner without importing numba
    res = _run(args, tmp_path, timeout=30.0, FLYPATH_JIT="off")
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "not a regular file" in lines[0], res.stderr
