"""The paper's Table 1 (Fang et al., Drones 2026, 10(7), 494, §4.5): 50 runs on *its own*
medium-density map (100 x 100 m, start (10, 10), goal (90, 90)), Python 3.10 on an Intel
i7-14650HX. Values are mean ± std as printed; SR and CR in %.

The rows map to our planners by spec; ``bezier-rrt:continuity=c2`` (the paper's C2 joints, with
the corrected ``Q2`` formula) is its "Our Algorithm".
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PaperRow", "PAPER_TABLE1", "PAPER_SCENARIO", "PAPER_NOTE", "paper_row"]

PAPER_SCENARIO = "medium"
"""Our scene closest to the paper's map; its rows are shown beside ours only there."""

PAPER_NOTE = (
    "Paper rows (*italic*, from its Table 1) are 50 runs on the paper's own medium-density map "
    "(100 × 100 m, start (10, 10), goal (90, 90); not identical to our `medium` scene), Python "
    "3.10 on an Intel i7-14650HX; its timings are not comparable to ours beyond their order of "
    "magnitude."
)

Stat = tuple[float, float]


@dataclass(frozen=True)
class PaperRow:
    label: str
    sr: float
    cr: float
    length: Stat
    kappa_max: Stat
    total_ms: Stat
    tree_ms: Stat
    bezier_ms: Stat
    smoothness: Stat


PAPER_TABLE1: dict[str, PaperRow] = {
    "rrt": PaperRow("Traditional RRT", 100, 0, (155.0, 22.1), (2.85, 0.70), (1.2, 0.7),
                    (1.2, 0.7), (0.0, 0.0), (5.72, 2.56)),
    "rrt-global-bezier": PaperRow("Global RRT + Bezier", 100, 18, (147.5, 18.5), (0.96, 1.89),
                                  (542.7, 78.0), (1.3, 0.5), (541.3, 77.8), (5.55, 2.00)),
    "rrt-piecewise-bezier": PaperRow("Piecewise RRT + Bezier", 100, 0, (147.6, 20.1),
                                     (2.77, 3.18), (3.6, 2.0), (2.3, 1.3), (2.3, 1.2),
                                     (6.13, 2.18)),
    "rrt-star": PaperRow("RRT*", 100, 0, (138.7, 19.0), (2.02, 0.72), (6.7, 6.6), (6.7, 6.6),
                         (0.0, 0.0), (2.69, 1.34)),
    "theta-rrt": PaperRow("Theta-RRT", 100, 12, (133.4, 8.9), (2.03, 0.44), (2.2, 4.8),
                          (2.2, 4.8), (0.0, 0.0), (3.52, 1.38)),
    "rrt-star-fn": PaperRow("FN-RRT*", 100, 8, (129.8, 7.8), (1.90, 0.48), (3.4, 3.3),
                            (3.4, 3.3), (0.0, 0.0), (2.09, 0.82)),
    "bezier-rrt:continuity=c2": PaperRow("Our Algorithm", 100, 0, (157.8, 17.3), (0.30, 0.10),
                                         (63.1, 63.6), (2.1, 1.7), (60.9, 61.9),
                                         (4.74, 1.92)),
}

_IGNORED = {"backend"}
"""Options that do not change results (implementation choice)."""


def paper_row(spec: object) -> PaperRow | None:
    """The paper's row for a planner spec: its name with default options (``backend`` aside),
    and for ``bezier-rrt`` continuity ``c2``; ``None`` otherwise."""
    from flypath.benchmark.specs import PlannerSpec, parse_spec

    s = spec if isinstance(spec, PlannerSpec) else parse_spec(str(spec))
    defaults = PlannerSpec(s.name).resolved_options()
    differs = {k for k, v in s.options.items() if k not in _IGNORED and defaults[k] != v}
    if s.name == "bezier-rrt":
        if differs - {"continuity"}:
            return None
        continuity = s.options.get("continuity", defaults.get("continuity"))
        return PAPER_TABLE1["bezier-rrt:continuity=c2"] if continuity == "c2" else None
    if differs:
        return None
    return PAPER_TABLE1.get(s.name)
