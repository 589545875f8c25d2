"""The map figure draws what the world holds: true footprints with their holes, the margin,
zones, the boundary and the footprints the paper's rule reduced."""

from __future__ import annotations

import io

from flypath.world import scenario_from_dict

SCENE = {
    "name": "drawn", "bounds": {"min": [0, 0], "max": [100, 100]},
    "start": [5, 5], "goal": [95, 95], "safety_margin": 1.5,
    "obstacles": [{"type": "polygon", "points": [[20, 20], [50, 20], [50, 50], [20, 50]],
                   "holes": [[[28, 28], [42, 28], [42, 42], [28, 42]]]},
                  {"type": "circle", "center": [70, 30], "radius": 5},
                  {"type": "rect", "min": [60, 60], "max": [70, 75]}],
    "zones": [{"type": "circle", "center": [30, 80], "radius": 8, "name": "school"}],
    "boundary": {"points": [[0, 0], [100, 0], [100, 100], [50, 98], [0, 100]]},
}


def test_plot_world_draws_every_kind(tmp_path):
    from matplotlib.figure import Figure

    from flypath.plotting.world import plot_world

    scene = scenario_from_dict(SCENE)
    fig = Figure()
    ax = fig.add_subplot()
    plot_world(scene, ax)
    labels = {p.get_label() for p in ax.patches}
    assert {"no-fly zone", "outside the operating area", "operating area",
            "safety margin 1.5 m"} <= labels
    courtyard = ax.patches[1]  # bounds first, then the obstacles in order
    assert len(courtyard.get_path().vertices) == 10  # exterior and hole, each closed
    # the buildings: clipped to the axes, out of the layout (a city's thousand patches)
    buildings = ax.patches[1: 1 + len(scene.world().obstacles)]
    assert all(not p.get_in_layout() and p.get_clip_box() is not None for p in buildings)
    assert ax.patches[0].get_in_layout()  # the map's bounds are not
    paper = scenario_from_dict({**SCENE, "footprints": "paper"})
    fig2 = Figure()
    ax2 = fig2.add_subplot()
    plot_world(paper, ax2)
    assert any(p.get_linestyle() == "--" for p in ax2.patches)  # the reduced footprint
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    assert buf.getvalue()[:8] == b"\x89PNG\r\n\x1a\n"
