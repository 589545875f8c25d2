"""MAVLink mission upload against the lossy loopback vehicle: how many complete, and how long.

The default route on ``medium`` becomes the mission ``flypath upload`` sends (PX4 conventions,
``flypath.export.build_mission``); it is uploaded ``--runs`` times to a
:class:`flypath.mavlink.LoopbackVehicle` that drops 20 % of the packets both ways, delivers
10 % twice and holds 10 % back (up to 20 ms, so that later ones overtake them), with the
protocol's timers (1.5 s for MISSION_COUNT, 250 ms for items) and the client's default
retries (``flypath.mavlink.RETRIES``: 10 re-sends with nothing heard since the vehicle's last
answer). Each upload is downloaded back (over the same lossy link) and compared item for item
on the wire. A lossless vehicle gives the baseline, and a vehicle that never answers the
bound.

    python benchmarks/mavlink_upload.py                 # 100 uploads, docs/results/mavlink.md
    python benchmarks/mavlink_upload.py --runs 10 --out /tmp/mavlink.md
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from flypath.cli import main as flypath_main
from flypath.export import build_mission
from flypath.mavlink import (
    RETRIES,
    Faults,
    LoopbackVehicle,
    MavlinkError,
    download_mission,
    same_mission,
    upload_items,
    upload_mission,
)
from flypath.path import read_path
from flypath.world.geo import LocalFrame

LOSSY = Faults(drop=0.2, duplicate=0.1, reorder=0.1, max_delay_s=0.02)
ORIGIN = LocalFrame(47.3769, 8.5417)


def mission() -> list:
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "route.json")
        if flypath_main(["plan", "medium", "--out", out, "--no-plot"]) != 0:
            sys.exit("flypath plan medium failed")
        pf = read_path(out)
    m = build_mission(pf.segments, ORIGIN, alt=30.0, tolerance=0.05)
    return upload_items(m.items, "px4")


def runs(items: list, n: int, faults: Faults, seed: int) -> dict:
    rows, failures = [], []
    with LoopbackVehicle(faults=faults, rng=np.random.default_rng(seed)) as v:
        for k in range(n):
            try:
                rep = upload_mission(items, v.address)
                t0 = time.monotonic()
                back = download_mission(v.address)
                rows.append((rep, time.monotonic() - t0, same_mission(back, items)))
            except MavlinkError as exc:
                failures.append(f"run {k}: {exc}")
        stats = dict(v.stats)
    return {"rows": rows, "failures": failures, "stats": stats}


def silent(items: list) -> tuple[float, str]:
    with LoopbackVehicle(faults=Faults(silent=True)) as v:
        t0 = time.monotonic()
        try:
            upload_mission(items, v.address)
        except MavlinkError as exc:
            return time.monotonic() - t0, str(exc)
    return time.monotonic() - t0, "(completed?)"


def _commit() -> str:
    """The last commit of the MAVLink code, and whether the code measured differs from it."""
    try:
        head = subprocess.run(["git", "log", "-1", "--format=%h", "--",
                               "src/flypath/mavlink.py"], capture_output=True, text=True,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "diff", "--quiet", "HEAD", "--", "src/flypath/mavlink.py"],
                               check=False).returncode != 0
    except (OSError, subprocess.CalledProcessError):
        return "an unknown commit (no git)"
    return (f"src/flypath/mavlink.py of commit {head}"
            + (", changed since (uncommitted)" if dirty else ""))


def _q(xs: list[float], q: float) -> float:
    return float(np.quantile(xs, q)) if xs else float("nan")


def report(items: list, lossy: dict, clean: dict, quiet: tuple[float, str], args) -> str:
    def line(name: str, r: dict) -> str:
        up = [row[0].seconds for row in r["rows"]]
        down = [row[1] for row in r["rows"]]
        same = sum(row[2] for row in r["rows"])
        sends = [row[0].item_sends for row in r["rows"]]
        return (f"| {name} | {len(r['rows']) + len(r['failures'])} | {len(r['rows'])} | "
                f"{same} | {statistics.median(up):.2f} | {_q(up, 0.9):.2f} | {max(up):.2f} | "
                f"{statistics.median(down):.2f} | {statistics.median(sends):.0f} |")

    s = lossy["stats"]
    text = [
        "# MAVLink mission upload against the lossy loopback vehicle",
        "",
        f"Written by `python benchmarks/mavlink_upload.py --runs {args.runs} --seed "
        f"{args.seed}`: the default route on `medium` as the PX4 mission `flypath upload` sends "
        f"({len(items)} items), uploaded to `flypath.mavlink.LoopbackVehicle` on UDP 127.0.0.1 "
        "with the protocol's timers (MISSION_COUNT re-sent after 1.5 s, items after 250 ms) and "
        f"the client's default retries ({RETRIES} re-sends with nothing heard since the "
        "vehicle's last answer, 30 s in all), each upload downloaded back over the same link "
        "and compared item for item on the wire (`same_mission`). Times in seconds, on a 2-core "
        "machine shared with other work.",
        "",
        "| link | uploads | acknowledged | read back identical | median | p90 | max | "
        "download median | items sent (median) |",
        "|---|---|---|---|---|---|---|---|---|",
        line("lossy: 20 % dropped both ways, 10 % duplicated, 10 % reordered", lossy),
        line("lossless", clean),
        "",
        f"Lossy link, packets through the vehicle's side (both directions, uploads and "
        f"downloads): {s['dropped']} dropped, {s['duplicated']} duplicated, {s['delayed']} held "
        f"back; {s['accepted']} uploads accepted by the vehicle.",
        "",
        f"Failures: {len(lossy['failures'])} lossy, {len(clean['failures'])} lossless.",
        *(f"- {f}" for f in lossy["failures"] + clean["failures"]),
        "",
        "A vehicle that never answers (`Faults(silent=True)`), with the same defaults: the "
        f"upload ends after {quiet[0]:.1f} s ({RETRIES + 1} MISSION_COUNT, 1.5 s apart) with",
        "",
        f"    flypath: error: {quiet[1]}",
        "",
        "The upload time is mostly the protocol's own timers: a lost item or request costs one "
        "250 ms wait, so with 20 % loss each way about a third of the exchanges wait once.",
        "",
        f"Measured at {_commit()}.",
        "",
    ]
    return "\n".join(text)


def cli() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="docs/results/mavlink.md")
    args = ap.parse_args()
    items = mission()
    lossy = runs(items, args.runs, LOSSY, args.seed)
    clean = runs(items, max(1, args.runs // 10), Faults(), args.seed)
    quiet = silent(items)
    text = report(items, lossy, clean, quiet, args)
    with open(args.out, "w", encoding="utf-8") as fh:
        fh.write(text)
    print(text)


if __name__ == "__main__":
    cli()
