"""``knowledge.png``: success and contact onsets against the fraction of the map known, one panel per
architecture."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.constants import Outcome
from sim.experiments.grid import (
    Grid,
    knowledge_levels,
)

MARKERS = ("o", "s", "^", "D")
"""One marker per agent within an architecture's panel."""


def knowledge_chart(rows: list[dict], grid: Grid, path: Path) -> None:
    """Success and contact onsets against the fraction of the map known: one panel per architecture (its
    agents side by side, offset a little along x so that equal values do not hide each other), success
    above, contacts below (their axis starts at 0)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    levels = knowledge_levels(grid)
    fig, axes = plt.subplots(2, len(grid.architectures), figsize=(13, 6), sharex=True, sharey="row")
    top = 1.0
    for col, (arch, agents) in enumerate(grid.architectures):
        ax_s, ax_c = axes[0, col], axes[1, col]
        for k, a in enumerate(agents):
            xs, succ, cont, ns = [], [], [], []
            for error, known in levels:
                rs = [
                    r
                    for r in rows
                    if r["agent"] == a
                    and r["map_error"] == error
                    and r["lidar_range"] == grid.lidar_range
                    and r["lidar_rays"] == grid.lidar_rays
                    and r["family"] != "enclosed"
                ]
                if not rs:
                    continue
                xs.append(100 * known + 3.0 * (k - (len(agents) - 1) / 2))
                succ.append(100 * np.mean([r["outcome"] == Outcome.SUCCESS for r in rs]))
                cont.append(100 * np.mean([int(r["contacts"]) for r in rs]))
                ns.append(len(rs))
            if xs:
                style = {
                    "marker": MARKERS[k % len(MARKERS)],
                    "ms": 6,
                    "mfc": "none",
                    "mew": 1.4,
                    "lw": 1.0,
                    "label": a,
                    "clip_on": False,  # a marker on an axis' limit (0 contacts, 100 % success) shows whole
                }
                ax_s.plot(xs, succ, **style)
                ax_c.plot(xs, cont, **style)
                top = max(top, *cont)
        ax_s.set_title(arch)
        ax_s.legend(fontsize=8, loc="lower right")
        ax_c.set_xlabel("obstacles in the map [%]")
        ax_s.set_xticks([100 * known for _, known in levels])
    axes[0, 0].set_ylabel("success [%]")
    axes[0, 0].set_ylim(-3, 103)
    axes[1, 0].set_ylabel("contact onsets per 100 episodes")
    axes[1, 0].set_ylim(0, 1.1 * top)
    n = grid.episodes * len([f for f in grid.families if f != "enclosed"])
    fig.suptitle(f"Success and contacts against map knowledge ({n} scenes per point)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png", metadata={"Software": None})
    plt.close(fig)
