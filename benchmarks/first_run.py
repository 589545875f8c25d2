"""A newcomer's first minute: the README's first command on a fresh clone, timed.

Clones the repository's committed HEAD into a temporary folder, runs the README's set-up there
(``python3 -m venv .venv``, ``pip install -e .``) and then times, as separate processes (CPU is
user + system of the process and the children it waits for):

- the first ``flypath plan`` (empty kernel cache). Since the command line chooses its kernels
  (``flypath._warm``), this runs on the plain ones and starts the background warm-up, which is
  not waited for: the script waits for it to end before going on, and times the same warm-up
  again, in the foreground, in a cache folder of its own (the CPU the first run leaves behind);
- the first ``FLYPATH_JIT=on flypath plan`` in an empty cache of its own (compiling in the run,
  as every first run did before);
- warm runs, the median of ``--warm``: ``flypath plan --no-plot`` (the plain kernels: the scene
  is small), the same with ``FLYPATH_JIT=on`` (the compiled kernels, from the cache), and
  ``flypath plan high --no-plot`` (compiled, from the cache the warm-up filled);
- ``import flypath`` alone, for comparison.

A commit older than the choice (no ``flypath/_warm.py``) gets the rows that apply to it.

Run from the repository root (network access to the package index the machine uses)::

    python benchmarks/first_run.py --out docs/results/first-run.md

The clone holds committed work only. ``--rev`` measures another commit; ``--baseline REV``
measures that one too, first, each in a clone and venv of its own, and puts both in one table
(a before and after on the same machine, minutes apart)::

    python benchmarks/first_run.py --baseline 735f0ea --out docs/results/first-run.md

Timings depend on the machine and its load: the script prints the load average beside them.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


def timed(cmd: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float, str]:
    """(wall s, CPU s of the process tree, stdout+stderr) of one command; fails loudly."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {proc.returncode}:\n{proc.stdout}{proc.stderr}")
    return wall, cpu, proc.stdout + proc.stderr


def measure(source: str, rev: str, work: Path, warm_runs: int) -> dict[str, Any]:
    """Clone ``rev`` of ``source`` into ``work``, install it as the README says and time the
    first ``flypath plan``, the warm ``flypath plan --no-plot`` and ``import flypath``."""
    clone = work / "flypath"
    # a user's environment: no numba or flypath settings, and Python writes its bytecode cache
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("NUMBA_", "VIRTUAL_ENV", "FLYPATH_"))
           and k != "PYTHONDONTWRITEBYTECODE"}
    subprocess.run(["git", "clone", "-q", source, str(clone)], check=True)
    subprocess.run(["git", "checkout", "-q", "--detach", rev], cwd=clone, check=True)
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=clone, check=True,
                          capture_output=True, text=True).stdout.strip()
    print(f"fresh clone of {head} in {clone}", flush=True)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "venv", ".venv"], cwd=clone, check=True)
    bin_dir = clone / ".venv" / "bin"
    subprocess.run([str(bin_dir / "pip"), "install", "-q", "-e", "."], cwd=clone, check=True)
    install_s = time.perf_counter() - t0
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    flypath = str(bin_dir / "flypath")
    print(f"installed in {install_s:.0f} s; first flypath plan (empty kernel cache)...",
          flush=True)
    load = os.getloadavg()
    py = str(bin_dir / "python")
    has_choice = (clone / "src" / "flypath" / "_warm.py").is_file()
    rows: list[tuple[str, float | None, float | None]] = []
    first_wall, first_cpu, first_out = timed([flypath, "plan"], clone, env)
    rows.append(("first `flypath plan` (empty kernel cache)", first_wall, first_cpu))
    if has_choice:
        lock = Path(subprocess.run([py, "-c", "from flypath import _warm; "
                                    "print(_warm.mark_path().with_suffix('.warming'))"],
                                   cwd=clone, env=env, check=True, capture_output=True,
                                   text=True).stdout.strip())
        t0 = time.perf_counter()
        while lock.exists() and time.perf_counter() - t0 < 900:
            time.sleep(0.5)
        print(f"background warm-up ended {time.perf_counter() - t0:.0f} s after the first "
              "run; timing it again in the foreground...", flush=True)
        with tempfile.TemporaryDirectory() as cache:
            w, c, _ = timed([py, "-m", "flypath.cli.warmup"], clone,
                            {**env, "NUMBA_CACHE_DIR": cache})
        rows.append(("the warm-up the first run starts (background; here in the foreground)",
                     w, c))
    with tempfile.TemporaryDirectory() as cache:
        w, c, _ = timed([flypath, "plan", "--no-plot"], clone,
                        {**env, "NUMBA_CACHE_DIR": cache, "FLYPATH_JIT": "on"})
    rows.append(("first `FLYPATH_JIT=on flypath plan --no-plot` (compiles in the run)", w, c))
    med = warm_runs

    def median_of(cmd: list[str], extra: dict[str, str] | None = None) -> tuple[float, float]:
        runs = [timed(cmd, clone, {**env, **(extra or {})}) for _ in range(med)]
        return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)

    rows.append((f"warm `flypath plan --no-plot` (median of {med})",
                 *median_of([flypath, "plan", "--no-plot"])))
    if has_choice:
        rows.append((f"warm `FLYPATH_JIT=on flypath plan --no-plot` (median of {med})",
                     *median_of([flypath, "plan", "--no-plot"], {"FLYPATH_JIT": "on"})))
        rows.append((f"warm `flypath plan high --no-plot` (compiled; median of {med})",
                     *median_of([flypath, "plan", "high", "--no-plot"])))
    rows.append((f"`python -c 'import flypath'` (median of {med})",
                 *median_of([py, "-c", "import flypath"])))
    return {"head": head, "install_s": install_s, "rows": rows, "load": load,
            "out": first_out.strip()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--warm", type=int, default=5, help="warm runs (default 5)")
    ap.add_argument("--out", default=None, help="also write the results as Markdown here")
    ap.add_argument("--keep", default=None, help="work in this folder and keep it")
    ap.add_argument("--rev", default="HEAD", help="the commit to measure (default HEAD)")
    ap.add_argument("--baseline", default=None, metavar="REV",
                    help="also measure this commit (e.g. the one before a change), first, in "
                         "a clone of its own, and put it beside")
    ap.add_argument("--source", default=str(REPO),
                    help="the repository to clone (default: this one)")
    args = ap.parse_args(argv)

    work = Path(args.keep or tempfile.mkdtemp(prefix="flypath-first-run-"))
    runs = []
    for i, rev in enumerate(([args.baseline] if args.baseline else []) + [args.rev]):
        runs.append(measure(args.source, rev, work / f"run{i}", args.warm))
    load = os.getloadavg()
    cols = " | ".join(f"`{r['head']}` wall (s) | `{r['head']}` CPU (s)" for r in runs)
    table = [f"| run | {cols} |", "|---|" + "---:|---:|" * len(runs)]
    names = list(dict.fromkeys(name for r in runs for name, _, _ in r["rows"]))
    for name in names:
        cells = []
        for r in runs:
            found = {n: (w, c) for n, w, c in r["rows"]}.get(name)
            cells.append("- | -" if found is None else f"{found[0]:.2f} | {found[1]:.2f}")
        table.append(f"| {name} | {' | '.join(cells)} |")
    loads = "; ".join(f"{r['load'][0]:.2f} / {r['load'][1]:.2f} / {r['load'][2]:.2f} before "
                      f"`{r['head']}`'s first run" for r in runs)
    machine = (f"{platform.machine()}, {os.cpu_count()} cores, Python "
               f"{platform.python_version()}, load average (1 / 5 / 15 min) {loads}; "
               f"{load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} at the end")
    heads = " and ".join(f"`{r['head']}`" for r in runs)
    installs = ", ".join(f"{r['install_s']:.0f} s" for r in runs)
    text = "\n".join([
        "# First run on a fresh install", "",
        f"`python benchmarks/first_run.py` on {heads}: for each, a fresh clone, the README's "
        f"set-up (`pip install -e .`, {installs} here), then each command as its own process. "
        "CPU is user + system time of the process and the children it waits for (the "
        "first run's background warm-up is not one of them: its row times it again).", "",
        *table, "",
        f"Machine: {machine}.", "",
        f"What the first `flypath plan` of `{runs[-1]['head']}` printed:", "",
        "```", runs[-1]["out"], "```", ""])
    print("\n".join(table))
    print(f"machine: {machine}")
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
