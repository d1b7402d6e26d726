"""Fit ``--think model``'s rates: seconds per counted operation, from the decisions of real episodes.

Runs the Criteria grid's agents with ``think="measured"`` (each decision's wall clock, the first with the
agent's reset) on held-out seeds of the grid's open families (seeds from 1000: the grid's own start at 0),
with no build shared between the env's L* and the agent (each plan is built by the agent that uses it),
collects every decision's cost beside the work it counted (:mod:`sim.agents.work`), and fits
cost = a + sum_k rate_k n_k by least squares with every coefficient >= 0 (Lawson-Hanson's active set: a
coefficient driven below zero leaves the fit). It prints the rates as Python for
:mod:`sim.episode.think`, then, per agent, how the model compares with what was measured: the total modelled
over the total measured time, and the median and p99 decision both ways.

    python scripts/calibrate_think.py                 # 2 seeds of 5 families, 8 agents, kinematic
    python scripts/calibrate_think.py --seeds 3 --backend pybullet
    python scripts/calibrate_think.py --localiser     # the localiser's two rates, the others held

``--localiser`` runs ``planned+loc`` and ``hybrid+loc`` with drifting odometry (``odom:0.05``) and fits only
the localiser's kinds (particles moved, particle-beam likelihoods) to what the decisions cost beyond the
model's other rates, which it holds as they are: the grid's other agents keep their costs.

The decisions are timed one at a time in this process, so run it on an idle machine: the fit is as good as
the clock.
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from planner import plan  # noqa: E402
from planner.generate import generate_scene  # noqa: E402
from sim.agents.work import KINDS, LOCALISER_KINDS  # noqa: E402
from sim.episode.config import EpisodeConfig  # noqa: E402
from sim.episode.loop import run_episode  # noqa: E402
from sim.episode.think import RATES, model_seconds  # noqa: E402
from sim.experiments.grid import AGENT_ORDER  # noqa: E402
from sim.world.noise import Noise  # noqa: E402

FAMILIES = ("convex-sparse", "concave-traps", "rooms-corridors", "mazes", "u-trap")


def nnls(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """min |a x - b| with x >= 0, by dropping the most negative coefficient until none is left."""
    keep = list(range(a.shape[1]))
    while True:
        x = np.zeros(a.shape[1])
        sol, *_ = np.linalg.lstsq(a[:, keep], b, rcond=None)
        x[keep] = sol
        if not keep or sol.min() >= 0:
            return x
        keep.pop(int(np.argmin(sol)))


def decisions(args, agents, **config):
    """(agent, its decisions' (cost, work)) of every agent on every held-out scene, timed with
    ``think="measured"`` and the ``config`` given."""
    for family in FAMILIES:
        for i in range(args.seeds):
            scene = generate_scene(family, args.first, i)
            for agent in agents:
                episode = EpisodeConfig(
                    world=scene,
                    agent=agent,
                    seed=args.first + i,
                    backend=args.backend,
                    geometry=False,
                    think="measured",
                    max_steps=EpisodeConfig.steps(args.max_time),
                    **config,
                )
                yield agent, run_episode(episode).timing.get("decisions", [])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=2, help="seeds per family (default: %(default)s)")
    p.add_argument("--first", type=int, default=1000, help="first seed (default: %(default)s)")
    p.add_argument("--backend", default="kinematic", choices=("kinematic", "pybullet"))
    p.add_argument("--max-time", type=float, default=120.0, help="simulated seconds per episode")
    p.add_argument("--localiser", action="store_true", help="fit the localiser's rates only")
    args = p.parse_args(argv)
    if args.localiser:
        return localiser(args)
    plan.PREPARED = 0  # no build is shared: an agent's reset pays for its plan's build, as it is charged
    rows: list[tuple[str, float, dict]] = []
    firsts: list[tuple[str, int]] = []  # the map users' first decisions (their plans), by row
    t0 = time.perf_counter()
    for agent, traced in decisions(args, AGENT_ORDER):
        rows += [(agent, cost, work) for cost, work in traced]
        if traced and agent in ("planned", "hybrid"):
            firsts.append((agent, len(rows) - len(traced)))
    kinds = [k for k in KINDS if k not in LOCALISER_KINDS]
    a = np.array([[1.0] + [float(w[k]) for k in kinds] for _, _, w in rows])
    b = np.array([c for _, c, _ in rows])
    x = nnls(a, b)
    model = a @ x
    print(f"# {len(rows)} decisions of {len(AGENT_ORDER)} agents in {time.perf_counter() - t0:.0f} s")
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"DECISION_S = {x[0]:.4g}")
    print("RATES: dict[str, float] = {")
    for k, v in zip(kinds, x[1:], strict=True):
        print(f'    "{k}": {v:.4g},')
    for k in LOCALISER_KINDS:
        print(f'    "{k}": {RATES[k]:.4g},  # --localiser')
    print("}")
    print()
    print(
        "| agent | decisions | modelled / measured total | median decision, measured / modelled ms |"
        " p99, measured / modelled ms |"
    )
    print("|---|---|---|---|---|")
    for agent in AGENT_ORDER:
        k = [j for j, (a_, _, _) in enumerate(rows) if a_ == agent]
        if not k:
            continue
        meas, mod = b[k], model[k]
        print(
            f"| {agent} | {len(k)} | {mod.sum() / meas.sum():.2f} | "
            f"{1000 * statistics.median(meas):.2f} / {1000 * statistics.median(mod):.2f} | "
            f"{1000 * float(np.percentile(meas, 99)):.2f} / {1000 * float(np.percentile(mod, 99)):.2f} |"
        )
    for agent in ("planned", "hybrid"):
        k = [j for a_, j in firsts if a_ == agent]
        if k:
            print(
                f"\n{agent}'s first decision (its plan), median of {len(k)}: measured "
                f"{1000 * statistics.median(b[k]):.1f} ms, modelled "
                f"{1000 * statistics.median(model[k]):.1f} ms;"
                f" largest measured {1000 * max(b[k]):.1f} ms, modelled {1000 * max(model[k]):.1f} ms"
            )
    worst = max(range(len(rows)), key=lambda j: b[j])
    print(
        f"\nlargest decision: {rows[worst][0]}, measured {1000 * b[worst]:.1f} ms, modelled "
        f"{1000 * model[worst]:.1f} ms"
    )
    assert math.isfinite(float(x.sum()))
    return 0


def localiser(args) -> int:
    """The localiser's rates: its decisions, less what the other rates charge, fitted to its counts."""
    rows: list[tuple[str, float, dict]] = []
    t0 = time.perf_counter()
    for agent, traced in decisions(args, ("planned", "hybrid"), localize=True, noise=Noise(odom_sigma=0.05)):
        rows += [(agent, cost, work) for cost, work in traced[1:]]  # the first holds the reset
    others = {k: v for k, v in RATES.items() if k not in LOCALISER_KINDS}
    a = np.array([[float(w.get(k, 0)) for k in LOCALISER_KINDS] for _, _, w in rows])
    b = np.array([c - model_seconds({k: n for k, n in w.items() if k in others}) for _, c, w in rows])
    x = nnls(a, b)
    print(f"# {len(rows)} decisions of planned+loc and hybrid+loc in {time.perf_counter() - t0:.0f} s")
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    for k, v in zip(LOCALISER_KINDS, x, strict=True):
        print(f'    "{k}": {v:.4g},')
    full = a @ x + np.array([model_seconds({k: n for k, n in w.items() if k in others}) for _, _, w in rows])
    meas = np.array([c for _, c, _ in rows])
    print(
        f"modelled / measured total {full.sum() / meas.sum():.2f}; median decision measured "
        f"{1000 * statistics.median(meas):.2f} ms, modelled {1000 * statistics.median(full):.2f} ms"
    )
    assert math.isfinite(float(x.sum()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
