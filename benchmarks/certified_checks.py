"""The certified segment checks against a dense reference: false accepts, false rejects, µs.

    python benchmarks/certified_checks.py --segments 4000 --random-scenes 8

writes ``docs/results/certified-checks.md``.

Segments: random cubics over each map, the first control point uniform in the map and the legs
``~ N(0, 4 m)`` (seeded; on the four reference scenes the same draw as
``benchmarks/house_planners.py``, ``default_rng(2026)``, so its 16 000 segments are these).
Scenes: the reference scenes (no margin) and ``--random-scenes`` scenes from
``flypath.world.generate_scene`` (densities low, medium, high in turn, seeds 0, 1, ...) with a
1 m safety margin, so that the margin's offsets are exercised too.

Reference ("truth"): each segment at 2 001 parameters ``t = k / 2000`` against the exact
obstacles offset by the margin and the map (:func:`flypath.checking.points_collide`), and its
curvature at the same parameters ``<= kappa_max`` (0.5 1/m). A *false accept*: the certified
check accepts a segment the reference rejects (must be 0: the check is a proof). A *false
reject*: it rejects a segment the reference accepts (allowed where the curve comes within the
check's tolerance, 1 mm, of an obstacle or its curvature within 0.1 % of the limit; the table
says how close the rejected ones come). µs per check: the compiled kernel called once per
segment from Python (``SegmentChecker(...).kernel()``), the CPU time of the process
(``time.process_time``: other jobs on a shared machine do not inflate it) of the fastest of nine
passes over all segments, divided by their number; the paper's sampled N = 30 check beside it.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import timeit
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from flypath.checking import CURVATURE, OK, SegmentChecker, clearance, points_collide
from flypath.geometry import bezier
from flypath.world import World, bundled_scenario
from flypath.world.generate import generate_scene

REFERENCE_SCENES = ["low", "medium", "high", "irregular"]
KAPPA_MAX = 0.5
DENSE = 2000
RANDOM_MARGIN_M = 1.0
REPEATS = 9
"""Timed passes over the segments; the fastest counts."""

Float = NDArray[np.float64]


def draw_segments(world: World, n: int, rng: np.random.Generator) -> Float:
    """``n`` random cubics ``(n, 4, 2)``: first point uniform in the map, legs ~ N(0, 4 m)."""
    p0 = rng.uniform(world.lo, world.hi, (n, 2))
    segs = p0[:, None, :] + np.cumsum(rng.normal(0, 4, (n, 4, 2)), axis=1)
    segs[:, 0] = p0
    return segs


def reference(world: World, segs: Float, kappa_max: float, chunk: int = 256
              ) -> tuple[NDArray[np.bool_], Float, Float]:
    """Dense reference per segment: ``(ok, gap, largest curvature)``; ``gap`` is the smallest
    clearance to an obstacle beyond the margin or to the map border (m)."""
    t = np.linspace(0.0, 1.0, DENSE + 1)
    ok = np.empty(segs.shape[0], dtype=bool)
    gap = np.empty(segs.shape[0])
    kmax = np.empty(segs.shape[0])
    for a in range(0, segs.shape[0], chunk):
        block = segs[a : a + chunk]
        pts = bezier.evaluate(block, t)  # (b, k, 2)
        free = ~points_collide(world, pts).any(axis=1)
        k = bezier.curvature(block, t).max(axis=1)
        ok[a : a + chunk] = free & (k <= kappa_max)
        border = np.minimum(pts - world.lo, world.hi - pts).min(axis=(1, 2))
        gap[a : a + chunk] = np.minimum(clearance(world, pts).min(axis=1) - world.margin,
                                        border)
        kmax[a : a + chunk] = k
    return ok, gap, kmax


def timed_codes(checker: SegmentChecker, segs: Float) -> tuple[NDArray[np.int8], float]:
    """Reason codes of every segment and µs per check (best of :data:`REPEATS` passes)."""
    fn, args = checker.kernel()
    cs = [np.ascontiguousarray(s) for s in segs]
    codes = np.array([fn(c, *args) for c in cs], dtype=np.int8)
    best = min(timeit.repeat(lambda: [fn(c, *args) for c in cs], number=1, repeat=REPEATS,
                             timer=time.process_time))
    return codes, 1e6 * best / len(cs)


@dataclass
class SceneResult:
    scene: str
    obstacles: int
    margin: float
    segments: int
    truly_ok: int
    cert_fa: int
    cert_fr: int
    fr_collision: int
    """False rejects the check gave as a collision (or leaving the map)."""
    fr_gap_max: float
    """Largest clearance beyond the margin (m) among those (the map border included)."""
    fr_curvature: int
    """False rejects the check gave as a curvature violation."""
    fr_kappa_min: float
    """Smallest peak curvature among those, relative to kappa_max."""
    sampled_fa: int
    sampled_fr: int
    cert_us: float
    sampled_us: float


def study(name: str, world: World, segs: Float) -> SceneResult:
    cert = SegmentChecker(world, kappa_max=KAPPA_MAX, mode="certified")
    sampled = SegmentChecker(world, samples=30, kappa_max=KAPPA_MAX)
    truth, gap, kmax = reference(world, segs, KAPPA_MAX)
    codes, cert_us = timed_codes(cert, segs)
    scodes, sampled_us = timed_codes(sampled, segs)
    acc, sacc = codes == OK, scodes == OK
    fr = ~acc & truth
    fr_k = fr & (codes == CURVATURE)
    fr_c = fr & ~fr_k
    return SceneResult(
        scene=name, obstacles=len(world.obstacles), margin=world.margin,
        segments=segs.shape[0], truly_ok=int(truth.sum()),
        cert_fa=int((acc & ~truth).sum()), cert_fr=int(fr.sum()),
        fr_collision=int(fr_c.sum()),
        fr_gap_max=float(gap[fr_c].max()) if fr_c.any() else np.nan,
        fr_curvature=int(fr_k.sum()),
        fr_kappa_min=float(kmax[fr_k].min() / KAPPA_MAX) if fr_k.any() else np.nan,
        sampled_fa=int((sacc & ~truth).sum()), sampled_fr=int((~sacc & truth).sum()),
        cert_us=cert_us, sampled_us=sampled_us,
    )


def _row(r: SceneResult) -> str:
    rate = 100 * r.cert_fr / max(1, r.truly_ok)
    near = []
    if r.fr_collision:
        near.append(f"{r.fr_collision} as collision, clearance ≤ {r.fr_gap_max * 1e3:.3f} mm")
    if r.fr_curvature:
        near.append(f"{r.fr_curvature} as curvature, peak ≥ {r.fr_kappa_min:.4f} kappa_max")
    return (f"| {r.scene} | {r.obstacles} | {r.margin:g} | {r.segments} | {r.truly_ok} "
            f"| **{r.cert_fa}** | {r.cert_fr} ({rate:.2f} %) | {'; '.join(near) or '–'} "
            f"| {r.sampled_fa} "
            f"| {r.sampled_fr} | {r.cert_us:.2f} | {r.sampled_us:.2f} |")


def _total(name: str, rs: list[SceneResult]) -> str:
    n = sum(r.segments for r in rs)
    ok = sum(r.truly_ok for r in rs)
    fr = sum(r.cert_fr for r in rs)
    us = sum(r.cert_us * r.segments for r in rs) / n
    sus = sum(r.sampled_us * r.segments for r in rs) / n
    return (f"| **{name}** | | | {n} | {ok} | **{sum(r.cert_fa for r in rs)}** "
            f"| {fr} ({100 * fr / max(1, ok):.2f} %) | | {sum(r.sampled_fa for r in rs)} "
            f"| {sum(r.sampled_fr for r in rs)} | {us:.2f} | {sus:.2f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, default=4000, help="random segments per scene")
    ap.add_argument("--random-scenes", type=int, default=8,
                    help="generated scenes (1 m margin) besides the four reference scenes")
    ap.add_argument("--out", default="docs/results/certified-checks.md")
    args = ap.parse_args(argv)

    rng = np.random.default_rng(2026)  # benchmarks/house_planners.py draws the same segments
    jobs: list[tuple[str, World, Float]] = []
    for s in REFERENCE_SCENES:
        w = bundled_scenario(s).world()
        jobs.append((s, w, draw_segments(w, args.segments, rng)))
    rng_random = np.random.default_rng(2027)
    for i in range(args.random_scenes):
        density = ("low", "medium", "high")[i % 3]
        w = generate_scene(density, seed=i).world(safety_margin=RANDOM_MARGIN_M)
        jobs.append((f"generated {density}, seed {i}", w,
                     draw_segments(w, args.segments, rng_random)))
    load0 = os.getloadavg()[0]
    results = [study(name, w, segs) for name, w, segs in tqdm(jobs, desc="scenes")]
    load1 = os.getloadavg()[0]
    ref = results[: len(REFERENCE_SCENES)]
    gen = results[len(REFERENCE_SCENES):]
    lines = [
        "# Certified checks against a dense reference",
        "",
        f"`python benchmarks/certified_checks.py --segments {args.segments} --random-scenes "
        f"{args.random_scenes}` on {platform.machine()} ({os.cpu_count()} cores, shared with "
        f"other jobs: load average {load0:.1f} at the start, {load1:.1f} at the end), Python "
        f"{sys.version.split()[0]}. How segments are drawn, the reference "
        "and the timing: the script's docstring. kappa_max 0.5 1/m, certified tolerance 1 mm.",
        "",
        "*false accepts*: accepted, the reference rejects (a proof allows none). *false "
        "rejects*: rejected, the reference accepts, in % of the truly valid segments; *how "
        "near*: for those rejected as a collision, the largest of their clearances (to an "
        "obstacle beyond the margin, or to the map border); for those rejected for curvature, "
        "the smallest of their peak curvatures over kappa_max (the check may reject a free "
        "segment that passes within 1 mm of an obstacle or the border, or whose curvature "
        "comes within 0.1 % of the limit).",
        "",
        "| scene | obstacles | margin (m) | segments | truly valid | certified: false accepts "
        "| certified: false rejects | how near (false rejects) | sampled N=30: false accepts "
        "| sampled: false rejects | certified CPU µs / check | sampled CPU µs / check |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
        *[_row(r) for r in ref],
        _total("reference scenes", ref),
        *[_row(r) for r in gen],
    ]
    if gen:
        lines.append(_total("generated scenes", gen))
    lines.append(_total("all", results))
    lines.append("")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
