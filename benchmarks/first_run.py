"""A newcomer's first minute: the README's first command on a fresh clone, timed.

Clones the repository's committed HEAD into a temporary folder, runs the README's set-up there
(``python3 -m venv .venv``, ``pip install -e .``) and then times, as separate processes:

- the first ``flypath plan`` (empty kernel cache: numba compiles what the command needs), CPU
  (user + system of the process and its children) and wall time;
- a warm ``flypath plan --no-plot`` (kernels loaded from the cache), the median of ``--warm``
  runs;
- ``import flypath`` alone, for comparison.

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
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "VIRTUAL_ENV"))}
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
    first_wall, first_cpu, first_out = timed([flypath, "plan"], clone, env)
    warm = [timed([flypath, "plan", "--no-plot"], clone, env) for _ in range(warm_runs)]
    imp = [timed([str(bin_dir / "python"), "-c", "import flypath"], clone, env)
           for _ in range(warm_runs)]
    rows = [("first `flypath plan` (empty kernel cache)", first_wall, first_cpu),
            (f"warm `flypath plan --no-plot` (median of {warm_runs})",
             statistics.median(w for w, _, _ in warm), statistics.median(c for _, c, _ in warm)),
            (f"`python -c 'import flypath'` (median of {warm_runs})",
             statistics.median(w for w, _, _ in imp), statistics.median(c for _, c, _ in imp))]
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
    for k, (name, _, _) in enumerate(runs[-1]["rows"]):
        cells = " | ".join(f"{r['rows'][k][1]:.2f} | {r['rows'][k][2]:.2f}" for r in runs)
        table.append(f"| {name} | {cells} |")
    loads = "; ".join(f"{r['load'][0]:.2f} / {r['load'][1]:.2f} / {r['load'][2]:.2f} before "
                      f"`{r['head']}`'s first run" for r in runs)
    machine = (f"{platform.machine()}, {os.cpu_count()} cores, Python "
               f"{platform.python_version()}, load average (1 / 5 / 15 min) {loads}; "
               f"{load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} at the end")
    names = " and ".join(f"`{r['head']}`" for r in runs)
    installs = ", ".join(f"{r['install_s']:.0f} s" for r in runs)
    text = "\n".join([
        "# First run on a fresh install", "",
        f"`python benchmarks/first_run.py` on {names}: for each, a fresh clone, the README's "
        f"set-up (`pip install -e .`, {installs} here), then each command as its own process. "
        "CPU is user + system time of the process tree.", "",
        *table, "",
        f"Machine: {machine}.", "",
        f"What the first `flypath plan` of `{runs[-1]['head']}` printed (to a pipe: the "
        "one-line compile notice appears on a terminal only):", "",
        "```", runs[-1]["out"], "```", ""])
    print("\n".join(table))
    print(f"machine: {machine}")
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
