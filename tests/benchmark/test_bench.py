"""``flypath bench`` end to end on tiny runs: the CSV, summary.md against the CSV, figures,
row reproduction with ``flypath plan``, ``--jobs``, Dask, errors, sweeps."""

from __future__ import annotations

import csv
import json
import re
import shlex
import sys

import numpy as np
import pytest

from flypath.benchmark import (
    CSV_COLUMNS,
    RunRecord,
    bench,
    execute,
    make_tasks,
    read_runs_csv,
    run_tasks,
    same_outcome,
)
from flypath.benchmark.report import mean_std
from flypath.cli import main
from flypath.planners import PLANNERS, PlannerInfo, PlanStatus

PLANNER_SPECS = ["bezier-rrt:continuity=c1", "bezier-rrt:continuity=c2"]
RUNS = 3
REQUIRED = ["planner", "scenario", "seed", "status", "collided", "length", "kappa_max",
            "smoothness", "c1_jump", "c2_jump", "kappa_jump", "total_ms", "tree_ms", "bezier_ms",
            "iterations", "nodes"]
PNG = b"\x89PNG\r\n\x1a\n"



@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    code = main(["bench", "medium", "--planners", *PLANNER_SPECS, "--runs", str(RUNS),
                 "--seed", "0", "--out", str(out), "--no-progress"])
    assert code == 0
    with open(out / "runs.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return out, rows


def test_csv_has_every_column_and_row(tiny):
    out, rows = tiny
    assert len(rows) == RUNS * len(PLANNER_SPECS)
    assert set(REQUIRED) <= set(rows[0]) and list(rows[0]) == list(CSV_COLUMNS)
    assert {r["planner"] for r in rows} == set(PLANNER_SPECS)
    assert {r["scenario"] for r in rows} == {"medium"}
    for r in rows:
        assert r["status"] in {s.value for s in PlanStatus}
        solved = r["status"] == "solved"
        assert (r["collided"] in ("True", "False")) == solved
        assert (r["length"] != "") == solved
        assert float(r["total_ms"]) >= float(r["tree_ms"]) >= 0
        assert int(r["iterations"]) <= 5000 and int(r["nodes"]) >= 1
        assert r["command"].startswith("flypath plan medium --planner bezier-rrt")
    # same seed for run i whatever the planner (paired comparison)
    by_run = {}
    for r in rows:
        by_run.setdefault(r["run"], set()).add(r["seed"])
    assert all(len(s) == 1 for s in by_run.values())
    assert any(r["status"] == "solved" for r in rows)
    # read back
    recs = read_runs_csv(out / "runs.csv")
    assert len(recs) == len(rows) and isinstance(recs[0], RunRecord)


def _fmt(stat, d):
    m, s = stat
    return f"{m:.{d}f} ± {s:.{d}f}"


def test_summary_numbers_agree_with_the_csv(tiny):
    out, rows = tiny
    md = (out / "summary.md").read_text()
    assert "## medium" in md
    lines = md.splitlines()
    for spec in PLANNER_SPECS:
        mine = [r for r in rows if r["planner"] == spec]
        line = next(ln for ln in lines if ln.startswith(f"| `{spec}` |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        solved = [r for r in mine if r["status"] == "solved"]
        assert cells[1] == f"{100 * len(solved) / len(mine):.0f} ({len(solved)}/{len(mine)})"
        collided = sum(r["collided"] == "True" for r in solved)
        assert cells[2] == (f"{100 * collided / len(solved):.0f} ({collided}/{len(solved)})"
                            if solved else "–")
        # independent recomputation: numpy mean and sample std of the CSV cells
        def stat(col, rows_, d):
            vals = np.array([float(r[col]) for r in rows_])
            if vals.size == 0:
                return "–"
            return _fmt((vals.mean(), vals.std(ddof=1) if vals.size > 1 else 0.0), d)

        assert cells[3] == stat("length", solved, 1)
        assert cells[4] == stat("length_ratio", solved, 3)
        assert cells[5] == stat("kappa_max", solved, 2)
        assert cells[6] == stat("total_ms", mine, 1)
        assert cells[7] == stat("tree_ms", mine, 1)
        assert cells[8] == stat("bezier_ms", mine, 1)
        assert cells[9] == stat("smoothness", solved, 2)
        assert cells[10] == stat("iterations", mine, 0)
        for r in solved:  # the ratio is the length over the scene's lower bound
            assert float(r["length_ratio"]) == pytest.approx(
                float(r["length"]) / float(r["lower_bound"]), rel=1e-6)
            assert float(r["lower_bound"]) == pytest.approx(116.246, abs=1e-3)
    # the paper's row beside "Our Algorithm" (c2), with the paper's printed values
    i = next(i for i, ln in enumerate(lines) if ln.startswith("| `bezier-rrt:continuity=c2` |"))
    assert "paper: Our Algorithm" in lines[i + 1] and "*157.8 ± 17.3*" in lines[i + 1]
    assert "*0.30 ± 0.10*" in lines[i + 1] and "*63.1 ± 63.6*" in lines[i + 1]
    assert "i7-14650HX" in md and "own medium" in md


def test_figures_exist_and_are_pngs(tiny):
    out, rows = tiny
    md = (out / "summary.md").read_text()
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    expected = {"routes_medium.png", "curvature_medium.png", "box_medium.png",
                "route_medium_bezier-rrt_continuity-c1.png"}
    assert expected <= set(linked)
    if not any(r["status"] == "solved" for r in rows if r["planner"].endswith("c2")):
        assert "route_medium_bezier-rrt_continuity-c2_no-route.png" in linked
    for name in linked:
        data = (out / name).read_bytes()
        assert data[:8] == PNG and len(data) > 10_000, name


def test_a_row_reproduces_alone_with_flypath_plan(tiny, tmp_path, monkeypatch):
    out, rows = tiny
    row = next(r for r in rows if r["status"] == "solved")
    argv = shlex.split(row["command"])
    assert argv[:2] == ["flypath", "plan"] and "--seed" in argv
    assert argv[argv.index("--seed") + 1] == row["seed"]
    monkeypatch.chdir(tmp_path)
    assert main(argv[1:] + ["--out", "row.json", "--no-plot"]) == 0
    record = json.loads((tmp_path / "row.json").read_text())
    assert record["seed"] == int(row["seed"])
    assert record["metrics"]["length_m"] == float(row["length"])
    assert record["metrics"]["kappa_max"] == float(row["kappa_max"])
    assert record["iterations"] == int(row["iterations"])
    # the very same segments as the benchmark's run
    task = next(t for t in make_tasks([row["planner"]], ["medium"], runs=RUNS, seed=0)
                if t.run == int(row["run"]))
    rec = execute(task)
    np.testing.assert_array_equal(np.array(record["segments"]), rec.route)


def _tasks():
    return make_tasks(["bezier-rrt:continuity=c1", "bezier-rrt:continuity=c2,samples=10"],
                      ["low"], runs=3, seed=7, max_iter=1500)


def test_jobs_2_equals_jobs_1():
    tasks = _tasks()
    serial = run_tasks(tasks, jobs=1)
    parallel = run_tasks(tasks, jobs=2)
    assert [r.seed for r in serial] == [t.seed for t in tasks]
    assert all(same_outcome(a, b) for a, b in zip(serial, parallel, strict=True))
    assert any(r.solved for r in serial)


def test_dask_local_cluster_equals_local_runs():
    distributed = pytest.importorskip("distributed")
    tasks = _tasks()
    serial = run_tasks(tasks, jobs=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        on_dask = run_tasks(tasks, scheduler=cluster.scheduler_address)
        res = bench(["low"], ["bezier-rrt:continuity=c1"], runs=2, seed=7, max_iter=1500,
                    scheduler=cluster.scheduler_address, figures=False,
                    out=_tmp_dir("dask"))
    assert all(same_outcome(a, b) for a, b in zip(serial, on_dask, strict=True))
    assert all(same_outcome(a, b) for a, b in zip(serial[:2], res.records, strict=True))
    assert "Dask scheduler" in (res.out / "summary.md").read_text()


def _tmp_dir(name):
    import tempfile
    from pathlib import Path

    return Path(tempfile.mkdtemp(prefix=f"flypath-{name}-"))


def test_scheduler_without_distributed_is_a_clear_error(exit_status, monkeypatch, tmp_path,
                                                         capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails
    code = exit_status(["bench", "low", "--planners", "bezier-rrt:continuity=c1", "--runs", "1",
                        "--out", str(tmp_path), "--scheduler", "tcp://127.0.0.1:1",
                        "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "distributed" in err and err.count("\n") == 1


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--planners", "nope"], "nope"),
        (["--planners", "bezier-rrt:colour=red"], "colour"),
        (["--planners", "bezier-rrt:samples=x"], "samples"),
        (["--runs", "0"], "runs"),
        (["--seed", "-1"], "seed"),
        (["--jobs", "0"], "jobs"),
        (["--sweep", "nope=1,2"], "nope"),
        (["--sweep", "samples"], "sweep"),
        (["--sweep", "samples=a,b"], "samples"),
        (["--sweep", "kappa_max=-1"], "kappa_max"),
    ],
)
def test_bad_input_exits_2_with_one_line(exit_status, argv, needle, tmp_path, capsys):
    code = exit_status(["bench", "low", "--out", str(tmp_path), "--no-progress", "--runs", "1",
                        *argv])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and err.count("\n") == 1 and "Traceback" not in err


def test_missing_scenario_exits_2(exit_status, tmp_path, capsys):
    assert exit_status(["bench", str(tmp_path / "none.json"), "--out", str(tmp_path)]) == 2
    assert "no such file" in capsys.readouterr().err


class _Broken:
    name = "broken"

    def __init__(self, options=None):
        self.options = options

    def solve(self, problem, *, budget=None, rng=None):
        raise RuntimeError("planner bug")


def test_a_planner_that_raises_is_recorded_not_fatal(monkeypatch, tmp_path, capsys):
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Opts:
        pass

    monkeypatch.setitem(PLANNERS._items, "broken",
                        PlannerInfo("broken", "raises", Opts, lambda **kw: _Broken()))
    code = main(["bench", "low", "--planners", "broken", "bezier-rrt:continuity=c1",
                 "--runs", "1", "--out", str(tmp_path), "--no-figures", "--no-progress"])
    assert code == 1
    recs = read_runs_csv(tmp_path / "runs.csv")
    assert recs[0].status == "error" and "planner bug" in recs[0].error
    assert recs[1].status in ("solved", "no_path")
    assert "raised an exception" in (tmp_path / "summary.md").read_text()


def test_sweep_samples_with_check_error(tmp_path):
    code = main(["bench", "low", "--sweep", "samples=10,30", "--planners",
                 "bezier-rrt:continuity=c1", "--runs", "2", "--check-segments", "300",
                 "--max-iter", "2000", "--out", str(tmp_path), "--no-progress"])
    assert code == 0
    with open(tmp_path / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["value"] for r in rows] == ["10", "30"]
    assert all(r["planner"] == "bezier-rrt:continuity=c1" and r["runs"] == "2" for r in rows)
    runs = read_runs_csv(tmp_path / "runs.csv")
    assert [r.planner for r in runs] == ["bezier-rrt:samples=10,continuity=c1"] * 2 + [
        "bezier-rrt:samples=30,continuity=c1"] * 2
    assert runs[0].seed == runs[2].seed  # same seeds at every value
    # the sweep table agrees with the runs
    for value, row in zip((10, 30), rows, strict=True):
        mine = [r for r in runs if f"samples={value}," in r.planner]
        assert int(row["solved"]) == sum(r.solved for r in mine)
        total = mean_std(r.total_ms for r in mine)
        assert float(row["total_ms_mean"]) == pytest.approx(total[0])
    with open(tmp_path / "check_error.csv", newline="") as fh:
        ce = list(csv.DictReader(fh))
    assert [int(r["n"]) for r in ce] == [10, 30, 200]
    for r in ce:
        assert int(r["segments"]) == 300
        assert 0 < int(r["colliding_exact"]) < 300
        if 200 % int(r["n"]) == 0:  # the N points are among the 201 dense ones
            assert int(r["false_rejects_dense"]) == 0
    n200 = ce[-1]
    assert int(n200["false_accepts_dense"]) == int(n200["false_rejects_dense"]) == 0
    md = (tmp_path / "sweep.md").read_text()
    assert "| `bezier-rrt:continuity=c1` | 10 |" in md and "false accepts" in md
    for name in ("sweep_samples.png", "check_error.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG
        assert f"({name})" in md


def test_sweep_kappa_max(tmp_path):
    code = main(["bench", "low", "--sweep", "kappa_max=0.3,0.8", "--planners",
                 "bezier-rrt:continuity=c1", "--runs", "1", "--max-iter", "1000",
                 "--out", str(tmp_path), "--no-progress", "--no-figures"])
    assert code == 0
    runs = read_runs_csv(tmp_path / "runs.csv")
    assert [r.kappa_limit for r in runs] == [0.3, 0.8]
    assert "--kappa-max 0.3" in runs[0].command
    assert (tmp_path / "sweep.md").exists() and not (tmp_path / "check_error.csv").exists()


@pytest.mark.parametrize("spec", [str(s) for s in __import__(
    "flypath.benchmark", fromlist=["all_planner_specs"]).all_planner_specs()])
def test_every_planner_row_reproduces_with_flypath_plan(spec, tmp_path, monkeypatch):
    """The recorded seed alone gives the same route through ``flypath plan`` (row's
    ``command``), for every planner ``--planners all`` runs."""
    task = make_tasks([spec], ["low"], runs=2, seed=3, max_iter=400)[1]
    rec = execute(task)
    monkeypatch.chdir(tmp_path)
    code = main(shlex.split(rec.command)[1:] + ["--out", "row.json", "--no-plot"])
    # a verified route is row.json (exit 0); no route or a colliding one is row.failed.json
    verified = rec.solved and not rec.collided
    record = json.loads((tmp_path / ("row.json" if verified else "row.failed.json")).read_text())
    same = (code == (0 if verified else 1) and record["status"] == rec.status
            and record["iterations"] == rec.iterations
            and (np.array(record["segments"]).reshape(-1, 4, 2).shape[0] == 0
                 if rec.route is None
                 else np.array_equal(np.array(record["segments"]), rec.route)))
    assert same


def test_dask_over_tls(tmp_path, capsys):
    """A cluster that takes TLS connections only: the bench runs on it with the CA, client
    certificate and key given as files (--tls-ca, --tls-cert, --tls-key), the same records as
    a local run; certificates with a plain tcp:// address are refused."""
    import distributed
    from distributed.security import Security

    sec = Security.temporary()  # a CA and certificates made for this test
    for name, attr in (("ca.pem", "tls_ca_file"), ("cert.pem", "tls_client_cert"),
                       ("key.pem", "tls_client_key")):
        (tmp_path / name).write_text(getattr(sec, attr))
    tls = ["--tls-ca", str(tmp_path / "ca.pem"), "--tls-cert", str(tmp_path / "cert.pem"),
           "--tls-key", str(tmp_path / "key.pem")]
    local = bench(["low"], ["flyable"], runs=2, seed=3, figures=False, out=tmp_path / "local")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tls://", security=sec,
                                  dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tls://")
        assert main(["bench", "low", "--planners", "flyable", "--runs", "2", "--seed", "3",
                     "--no-figures", "--no-progress", "--out", str(tmp_path / "tls"),
                     "--scheduler", addr, *tls]) == 0
        assert main(["bench", "low", "--planners", "flyable", "--runs", "1", "--no-progress",
                     "--no-figures", "--out", str(tmp_path / "x"), "--scheduler",
                     addr.replace("tls://", "tcp://"), *tls]) == 2
        assert "tls://" in capsys.readouterr().err
    remote = read_runs_csv(tmp_path / "tls" / "runs.csv")  # (the CSV holds no routes)
    assert [(r.seed, r.status, r.length, r.iterations) for r in remote] == \
        [(r.seed, r.status, r.length, r.iterations) for r in local.records]
