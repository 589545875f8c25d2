"""What the command line promises a user: each defect a new user met, as a test.

Exit status 0 only for a verified result; bad input is one line and status 2; a failure never
takes the place of a good output file; headings in degrees unless said otherwise; the listings
say what each planner and scene is.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import stat

import pytest

from flypath import __version__
from flypath._files import atomic_open, atomic_savefig, failed_name
from flypath.cli import build_parser, main
from flypath.cli.common import FIGURE_FORMATS
from flypath.planners import PLANNERS
from flypath.planners.options import format_value
from flypath.world import bundled_scenario, bundled_scenario_names


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path



def _one_line_error(capsys, *needles):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in err, err
    return err


@pytest.mark.parametrize("argv", [
    ["plan", "--seed", "-1", "--no-plot"],
    ["plan", "--planner", "rrt", "--seed", "-7", "--no-plot"],
    ["fly", "popup", "--seed", "-1", "--no-plot"],
    ["generate", "--density", "low", "--seed", "-1"],
    ["generate", "city", "--size", "200", "--seed", "-3"],
])
def test_negative_seed_is_bad_input(exit_status, in_tmp, capsys, argv):
    assert exit_status(argv) == 2
    _one_line_error(capsys, "--seed", ">= 0")
    assert list(in_tmp.iterdir()) == []


def test_failed_plan_keeps_the_previous_route(in_tmp, capsys):
    assert main(["plan"]) == 0
    good_json, good_png = (in_tmp / "route.json").read_bytes(), (in_tmp / "route.png").read_bytes()
    capsys.readouterr()
    assert main(["plan", "--planner", "bezier-rrt", "--max-iter", "50"]) == 1  # no route
    out = capsys.readouterr().out
    assert out.startswith("no route") and "wrote route.failed.json, route.failed.png" in out
    assert (in_tmp / "route.json").read_bytes() == good_json
    assert (in_tmp / "route.png").read_bytes() == good_png
    assert json.loads((in_tmp / "route.failed.json").read_text())["success"] is False


def test_a_route_the_exact_check_rejects_is_not_a_success(in_tmp, capsys):
    """The smoothing baseline is not re-checked by design; a route of it that cuts an obstacle
    exits 1, says REJECTED, and is written as a failure."""
    code = main(["plan", "--planner", "rrt-global-bezier", "--seed", "673228719", "--no-plot"])
    out = capsys.readouterr().out
    assert code == 1
    assert out.startswith("route REJECTED") and "COLLIDES" in out
    assert "wrote route.failed.json" in out and not (in_tmp / "route.json").exists()
    record = json.loads((in_tmp / "route.failed.json").read_text())
    assert record["verification"]["collides"] is True


@pytest.mark.parametrize("word", ["none", "None", "off"])
def test_plot_none_writes_no_figure(in_tmp, word):
    assert main(["plan", "--plot", word]) == 0
    assert sorted(p.name for p in in_tmp.iterdir()) == ["route.json"]


@pytest.mark.parametrize("argv", [["plan", "--plot", "x.xyz"], ["plan", "--plot", "figure"],
                                  ["fly", "popup", "--plot", "f.docx"]])
def test_plot_with_an_unknown_format_is_refused_before_planning(exit_status, in_tmp, capsys,
                                                                argv):
    assert exit_status(argv) == 2
    _one_line_error(capsys, "--plot", "png")
    assert list(in_tmp.iterdir()) == []


def test_figure_formats_are_formats_matplotlib_writes(in_tmp):
    from matplotlib.backend_bases import FigureCanvasBase

    assert set(FIGURE_FORMATS) <= set(FigureCanvasBase.get_supported_filetypes())
    assert main(["plan", "--plot", "r.svg"]) == 0
    assert (in_tmp / "r.svg").read_text().lstrip().startswith("<?xml")


def test_mistyped_scene_lists_the_bundled_ones(in_tmp, capsys):
    assert main(["plan", "meduim"]) == 2
    err = _one_line_error(capsys, "meduim", "did you mean 'medium'")
    for name in bundled_scenario_names():
        assert name in err


def test_negative_coordinates_need_no_equals_sign():
    args = build_parser().parse_args(["import", "map.geojson", "--start", "-3,4", "--goal",
                                      "-1.5e2,-0.5", "--origin", "-33.9,151.2"])
    assert (args.start, args.goal, args.origin) == ("-3,4", "-1.5e2,-0.5", "-33.9,151.2")


def test_an_option_is_never_an_abbreviation_of_another(exit_status, in_tmp, capsys):
    # `plan` has no --start: it must not be taken for --start-heading
    assert exit_status(["plan", "--start", "10", "--no-plot"]) == 2
    _one_line_error(capsys, "--start")


@pytest.mark.parametrize("text, rad", [("90", math.pi / 2), ("-45deg", -math.pi / 4),
                                       ("1.5rad", 1.5), ("360", 2 * math.pi), ("0", 0.0)])
def test_headings_are_degrees_unless_said(in_tmp, text, rad):
    assert main(["plan", "--planner", "g2-bezier-rrt", "--start-heading", text,
                 "--no-plot"]) == 0
    params = json.loads((in_tmp / "route.json").read_text())["params"]
    assert params["start_heading"] == pytest.approx(rad, abs=1e-12)


@pytest.mark.parametrize("text", ["400", "-361", "7rad", "north", "nan", "1e400"])
def test_implausible_headings_are_refused(exit_status, in_tmp, capsys, text):
    assert exit_status(["plan", "--start-heading", text, "--no-plot"]) == 2
    _one_line_error(capsys, "--start-heading")


def test_version(exit_status, capsys):
    assert exit_status(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"flypath {__version__}"


def test_bare_flypath_prints_help(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: flypath")
    for command in ("plan", "fly", "simulate", "export", "planners", "scenes"):
        assert command in out


def test_planners_list_options_defaults_and_capabilities(capsys):
    assert main(["planners"]) == 0
    blocks = {b.split()[0]: b for b in capsys.readouterr().out.split("\n\n") if b.strip()}
    assert set(blocks) == set(PLANNERS)
    for name, info in PLANNERS.items():
        block = blocks[name]
        assert info.summary in block and "can: " in block
        caps = info.capabilities()
        assert ("deterministic" in block) == caps.deterministic
        assert ("G2 joints" in block) == (caps.joints == "g2")
        opts = info.options_type()
        for f in dataclasses.fields(opts):
            line = next(x for x in block.splitlines() if x.strip().startswith(f"{f.name}="))
            assert line.strip().startswith(f"{f.name}={format_value(getattr(opts, f.name))} ")
            assert len(line.split(maxsplit=1)) == 2  # a description beside it


def test_planners_by_name_and_short(capsys):
    assert main(["planners", "flyable", "--short"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and out.startswith("flyable ")
    assert main(["planners", "nope"]) == 2
    _one_line_error(capsys, "nope")


def test_scenes_say_size_obstacles_and_description(capsys):
    assert main(["scenes"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(bundled_scenario_names())
    for line, name in zip(lines, bundled_scenario_names(), strict=True):
        sc = bundled_scenario(name)
        assert line.startswith(name) and f"{len(sc.obstacles)} obstacles" in line
        assert "100 m x 100 m" in line and sc.description in line


# -- writing whole files or none ---------------------------------------------------------------


def test_atomic_open_leaves_the_old_file_on_failure(tmp_path):
    target = tmp_path / "route.json"
    target.write_text("good")
    with pytest.raises(RuntimeError), atomic_open(target) as fh:
        fh.write("half a fi")
        raise RuntimeError("disk full")
    assert target.read_text() == "good"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["route.json"]  # no temporary left
    with atomic_open(target) as fh:
        fh.write("new")
    assert target.read_text() == "new"


def test_atomic_open_keeps_permissions(tmp_path):
    target = tmp_path / "r.csv"
    with atomic_open(target, newline="") as fh:
        fh.write("a,b\r\n")
    assert target.read_bytes() == b"a,b\r\n"
    mode = stat.S_IMODE(target.stat().st_mode)
    umask = os.umask(0o022)
    os.umask(umask)
    assert mode == 0o666 & ~umask  # as open(..., "w") would make it, not mkstemp's 0600
    target.chmod(0o640)
    with atomic_open(target) as fh:
        fh.write("x")
    assert stat.S_IMODE(target.stat().st_mode) == 0o640


def test_atomic_savefig_writes_the_format_of_the_suffix(tmp_path):
    import matplotlib.figure

    fig = matplotlib.figure.Figure()
    fig.add_subplot().plot([0, 1], [0, 1])
    atomic_savefig(fig, tmp_path / "f.pdf")
    atomic_savefig(fig, tmp_path / "f.png", dpi=50)
    assert (tmp_path / "f.pdf").read_bytes()[:4] == b"%PDF"
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"


def test_failed_name():
    assert failed_name("route.json") == "route.failed.json"
    assert failed_name("out/r.png") == os.path.join("out", "r.failed.png")


def test_compile_notice_once_on_a_terminal_only():
    import io

    import numba

    from flypath.cli import COMPILE_NOTICE, compile_notice
    from flypath.spatial.grid import seg_dist2

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    def compile_one():  # a fresh dispatcher of a flypath kernel: a cache miss, so it compiles
        return numba.njit(cache=False)(seg_dist2.py_func)(0.0, 0.0, 1.0, 1.0, 2.0, 0.0)

    tty, pipe = Terminal(), io.StringIO()
    with compile_notice(tty):
        compile_one()
        compile_one()
    with compile_notice(pipe):
        compile_one()
    assert tty.getvalue() == COMPILE_NOTICE + "\n"
    assert pipe.getvalue() == ""
    seg_dist2(0.0, 0.0, 1.0, 1.0, 2.0, 0.0)
    quiet = Terminal()
    with compile_notice(quiet):
        seg_dist2(0.0, 0.0, 1.0, 1.0, 2.0, 0.0)  # compiled (or cached) already: nothing to say
    assert quiet.getvalue() == ""
