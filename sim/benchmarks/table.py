"""``barn.md`` and ``barn.png`` (``dynabarn.md``, ``dynabarn.png``): each agent's rates, time and score over
worlds, as the challenge's ``report_test.py`` computes them, beside the published rows; the score of each
world against its difficulty (how open a BARN world's reference path is; a DynaBARN world's count of moving
obstacles).

Every rate and score is a mean over worlds of each world's mean over its runs; the mean time is the mean over
worlds (those with a success) of each world's mean time of its successful runs, as ``report_test.py`` has it.
The score's interval is the 95 % bootstrap percentile interval over worlds (10,000 resamples, seeded).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from planner.scene import Scene
from sim.agents.base import agent_rank
from sim.constants import Outcome

from . import barn, dynabarn
from .sweep import STATUSES, interval, world_means

PUBLISHED = (
    (
        "DWA (move_base), the challenge's baseline",
        "github.com/Daffan/the-barn-challenge README (February 2024): report_test.py on its DWA run of the "
        "local test (the clip it used is not stated)",
        {"success": 0.88, "collided": 0.048, "timeout": 0.072, "time": 33.4715, "score": 0.1693},
    ),
    (
        "DWA (move_base), the same repository's log",
        "the repository's res/dwa_out.txt (500 runs of the local test), recomputed here with "
        "report_test.py's formula (AT clipped to 2-8 OT; to 4-8 OT, the metric before 2024, 0.1580)",
        {"success": 0.85, "collided": 0.056, "timeout": 0.094, "time": 34.0925, "score": 0.1592},
    ),
)
"""Published results on the local test: (who, where it is from, its figures)."""


def summary(rows, agent: str) -> dict:
    """One agent's figures over worlds: runs, success, collided and timeout rates, mean time, score (8 OT and
    4 OT) with the score's interval, contact steps, least clearance."""
    mine = [r for r in rows if r["agent"] == agent and r["outcome"] != Outcome.ERROR]
    rates = {s: _rate(rows, agent, s) for s in STATUSES}
    times = world_means(rows, agent, "actual_time", lambda r: r["status"] == "succeeded")
    scores = world_means(rows, agent, "score")
    old = world_means(rows, agent, "score_4ot")
    lo, hi = interval(list(scores.values()))
    clearances = [r["min_clearance"] for r in mine if r["min_clearance"] is not None]
    return {
        "runs": len(mine),
        "worlds": len(scores),
        "errors": sum(r["agent"] == agent and r["outcome"] == Outcome.ERROR for r in rows),
        **rates,
        "time": _mean(times.values()),
        "score": _mean(scores.values()),
        "score_lo": lo,
        "score_hi": hi,
        "score_4ot": _mean(old.values()),
        "contact_steps": sum(r["contact_steps"] or 0 for r in mine),
        "least_clearance": min(clearances) if clearances else None,
    }


def _rate(rows, agent: str, status: str) -> float:
    means = {}
    for r in rows:
        if r["agent"] == agent and r["outcome"] != Outcome.ERROR:
            means.setdefault(r["world"], []).append(r["status"] == status)
    return _mean(math.fsum(v) / len(v) for v in means.values())


def _mean(values) -> float:
    v = list(values)
    return math.fsum(v) / len(v) if v else math.nan


def _f(x, fmt: str) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def barn_table(rows, options) -> str:
    """``barn.md``'s (``dynabarn.md``'s) text."""
    agents = sorted({r["agent"] for r in rows}, key=agent_rank)
    worlds = sorted({r["world"] for r in rows})
    runs = f"{options.runs} run{'s' if options.runs != 1 else ''} each"
    given = (
        "the map-using agents given no map (as the challenge's robot: its lidar and its goal only)"
        if options.map == "none"
        else "the map-using agents given the exact map of the static obstacles (an oracle)"
    )
    rules = (
        f"The rules of the challenge's run.py: success within {barn.SUCCESS_RADIUS:g} m of the goal, the "
        f"first contact a collision, {barn.TIME_LIMIT:g} s from when the robot has moved {barn.MOVED:g} m."
    )
    if options.benchmark == "dynabarn":
        which = (
            "of the challenge's own DynaBARN worlds (their cylinders' keyframes read from its compiled "
            f"plugins), seed {options.seed}"
            if options.official
            else "drawn from DynaBARN's distribution by its generator's method (seed "
            f"{options.seed}; not the challenge's 60 official worlds, whose trajectories are compiled "
            "plugins)"
        )
        lines = [
            "# qfree benchmark dynabarn",
            "",
            f"{len(worlds)} world{'s' if len(worlds) != 1 else ''} {which}, {runs}, robot {options.robot}, "
            f"{options.backend}, {given}. "
            f"{rules} "
            f"Score: 1[success] OT / clip(AT, 2 OT, 8 OT) with OT = 20 m / 2 m/s = "
            f"{dynabarn.OPTIMAL_TIME:g} s (the challenge's run.py computes DynaBARN's OT from a negative "
            "length, so there every success scores 0.125); the 4 OT column clips AT to 4-8 OT; each a mean "
            "over worlds of the world's mean over its runs.",
        ]
    else:
        local = tuple(worlds) == barn.LOCAL_TEST
        lines = [
            "# qfree benchmark barn",
            "",
            f"{len(worlds)} BARN world{'s' if len(worlds) != 1 else ''}"
            + (" (the challenge's local test: every sixth)" if local else "")
            + f", {runs}, robot {options.robot}, {options.backend}, seed {options.seed}, {given}. {rules} "
            "Score: "
            "1[success] OT / clip(AT, 2 OT, 8 OT) (since February 2024; the 4 OT column is the metric "
            "before, clip(AT, 4 OT, 8 OT), whose successes score at most 0.25), OT the reference path over "
            f"{barn.TOP_SPEED:g} m/s; each a mean over worlds of the world's mean over its runs.",
        ]
    lines += [
        "",
        "| agent | runs | success | collided | timeout | mean time [s] | score [95 % interval] | "
        "score (4 OT) | contact steps | least clearance [m] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    errors = 0
    for a in agents:
        s = summary(rows, a)
        errors += s["errors"]
        lines.append(
            f"| {a} | {s['runs']} | {_f(s['succeeded'], '.3f')} | {_f(s['collided'], '.3f')} | "
            f"{_f(s['timeout'], '.3f')} | {_f(s['time'], '.2f')} | {_f(s['score'], '.4f')} "
            f"[{_f(s['score_lo'], '.4f')}, {_f(s['score_hi'], '.4f')}] | {_f(s['score_4ot'], '.4f')} | "
            f"{s['contact_steps']} | {_f(s['least_clearance'], '.3f')} |"
        )
    if options.benchmark == "barn":
        lines += [
            "",
            "Published, on the local test in Gazebo (not run here; each row's source beside it):",
            "",
            "| who | success | collided | timeout | mean time [s] | score | source |",
            "|---|---|---|---|---|---|---|",
        ]
        for who, source, f in PUBLISHED:
            cells = f"| {who} | {f['success']:.3f} | {f['collided']:.3f} | {f['timeout']:.3f} | "
            lines.append(cells + f"{f['time']:.2f} | {f['score']:.4f} | {source} |")
    if errors:
        lines += ["", f"{errors} run{'s' if errors != 1 else ''} ended in an error: see episodes.csv."]
    return "\n".join(lines) + "\n"


def openness(scene: Scene, cells) -> float:
    """The mean distance from the world's reference path to its nearest cylinder [m]: the BARN paper's
    "distance to closest obstacle", here from the imported world along ``path_N.npy``'s points."""
    import shapely

    bodies = shapely.union_all([o.polygon for o in scene.obstacles])
    points = barn.reference_path(cells)
    return float(np.mean([bodies.distance(shapely.Point(p)) for p in points]))


def figure(rows, difficulty: dict[int, float], out: Path, kind: str = "barn") -> None:
    """``barn.png`` (``dynabarn.png``): each agent's score by world, and against the world's difficulty (a
    BARN world's :func:`openness`, a DynaBARN world's count of moving obstacles)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    agents = sorted({r["agent"] for r in rows if r["outcome"] != Outcome.ERROR}, key=agent_rank)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    for a in agents:
        scores = world_means(rows, a, "score")
        axes[0].plot(list(scores), list(scores.values()), "o", ms=3, label=a)
        axes[1].plot([difficulty[n] for n in scores], list(scores.values()), "o", ms=3, label=a)
    axes[0].set_xlabel("BARN world" if kind == "barn" else "DynaBARN-distributed world")
    axes[0].set_ylabel("score (mean of the world's runs)")
    axes[0].set_ylim(-0.02, 0.52)
    axes[0].set_title("score by world")
    if kind == "barn":
        axes[1].set_xlabel("mean distance of the reference path to the nearest cylinder [m]")
        axes[1].set_title("score against the world's openness")
    else:
        axes[1].set_xlabel("moving obstacles in the world")
        axes[1].set_title("score against the world's obstacle count")
    axes[1].set_ylim(-0.02, 0.52)
    for ax in axes:
        if agents:
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110, format="png")
    plt.close(fig)
