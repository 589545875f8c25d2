"""Repeatable flights: ``flypath fly popup --planner g2-bezier-rrt --seed S``, twice per seed.

    python benchmarks/repeatable_flights.py --seeds 10

Runs the CLI in a fresh process each time (so nothing is shared between the two runs, not even
the hash seed), compares the two flight files byte for byte and prints a Markdown table: seed,
flown length, reached goal, re-plans, identical, and the SHA-256 of the file (its first 12 hex
digits, to compare with another run of this script). Exit status 1 if any pair differs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path


def fly(seed: int, out: Path, planner: str, extra: list[str]) -> bytes:
    cmd = [sys.executable, "-m", "flypath", "fly", "popup", "--planner", planner,
           "--seed", str(seed), "--no-plot", "--out", str(out), *extra]
    done = subprocess.run(cmd, check=False, capture_output=True, text=True)
    if not out.exists():  # exit 1 (no route, held) still writes the file
        raise SystemExit(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr.strip()}")
    return out.read_bytes()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 (default 10)")
    ap.add_argument("--planner", default="g2-bezier-rrt")
    ap.add_argument("extra", nargs="*", help="more `flypath fly` options (after --)")
    args = ap.parse_args(argv)
    lines = ["| seed | flown length (m) | reached goal | re-plans | identical | sha256 |",
             "|---|---|---|---|---|---|"]
    differ = 0
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            a = fly(seed, Path(tmp) / f"a{seed}.json", args.planner, args.extra)
            b = fly(seed, Path(tmp) / f"b{seed}.json", args.planner, args.extra)
            rec = json.loads(a)
            same = a == b
            differ += not same
            length = rec["metrics"]["length_m"] if rec["metrics"] else float("nan")
            lines.append(f"| {seed} | {length:.1f} | "
                         f"{'yes' if rec['status'] == 'reached_goal' else rec['status']} | "
                         f"{len(rec['joins'])} | {'yes' if same else 'NO'} "
                         f"| {hashlib.sha256(a).hexdigest()[:12]} |")
    lines += ["", f"{args.seeds - differ}/{args.seeds} seeds give byte-identical flight files "
                  f"(re-plan budget {rec['replan_budget']}, repeatable: {rec['repeatable']})."]
    print("\n".join(lines))
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
