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

The clone holds committed work only (``--rev`` measures another commit, e.g. the one before a
change, on the same machine). Timings depend on the machine and its load: the script
prints the load average beside them.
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--warm", type=int, default=5, help="warm runs (default 5)")
    ap.add_argument("--out", default=None, help="also write the results as Markdown here")
    ap.add_argument("--keep", default=None, help="work in this folder and keep it")
    ap.add_argument("--rev", default="HEAD",
                    help="the commit to measure (default HEAD), e.g. one before a change")
    ap.add_argument("--source", default=str(REPO),
                    help="the repository to clone (default: this one)")
    args = ap.parse_args(argv)

    work = Path(args.keep or tempfile.mkdtemp(prefix="flypath-first-run-"))
    clone = work / "flypath"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "VIRTUAL_ENV"))}
    subprocess.run(["git", "clone", "-q", args.source, str(clone)], check=True)
    subprocess.run(["git", "checkout", "-q", "--detach", args.rev], cwd=clone, check=True)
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

    load_before = os.getloadavg()
    first_wall, first_cpu, first_out = timed([flypath, "plan"], clone, env)
    warm = [timed([flypath, "plan", "--no-plot"], clone, env) for _ in range(args.warm)]
    imp = [timed([str(bin_dir / "python"), "-c", "import flypath"], clone, env)
           for _ in range(args.warm)]
    warm_wall = statistics.median(w for w, _, _ in warm)
    warm_cpu = statistics.median(c for _, c, _ in warm)
    imp_wall = statistics.median(w for w, _, _ in imp)
    load = os.getloadavg()

    rows = [("first `flypath plan` (empty kernel cache)", first_wall, first_cpu),
            (f"warm `flypath plan --no-plot` (median of {args.warm})", warm_wall, warm_cpu),
            (f"`python -c 'import flypath'` (median of {args.warm})", imp_wall,
             statistics.median(c for _, c, _ in imp))]
    table = ["| run | wall (s) | CPU (s) |", "|---|---:|---:|"]
    table += [f"| {name} | {w:.2f} | {c:.2f} |" for name, w, c in rows]
    machine = (f"{platform.machine()}, {os.cpu_count()} cores, Python "
               f"{platform.python_version()}, load average (1 / 5 / 15 min) "
               f"{load_before[0]:.2f} / {load_before[1]:.2f} / {load_before[2]:.2f} before the "
               f"first run, {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} at the end")
    text = "\n".join([
        "# First run on a fresh install", "",
        f"`python benchmarks/first_run.py` on commit `{head}`: a fresh clone, the README's "
        f"set-up (`pip install -e .`, {install_s:.0f} s here), then each command as its own "
        "process. CPU is user + system time of the process tree.", "",
        *table, "",
        f"Machine: {machine}.", "",
        "The first line `flypath plan` printed:", "",
        "```", first_out.strip().splitlines()[-1], "```", ""])
    print("\n".join(table))
    print(f"machine: {machine}")
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
