"""A sweep's summary: summary.md (success with its Wilson interval, SPL, path/L*, proofs, outcomes per family
and agent) and compare.png.
"""

from __future__ import annotations

import statistics
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from sim.agents.base import agent_rank
from sim.constants import Outcome
from sim.experiments.stats import wilson


def summary(rows: list[dict]) -> str:
    groups = defaultdict(list)
    for r in rows:
        groups[(r["family"], r["agent"])].append(r)
    robots = sorted({r.get("robot") or "disc" for r in rows})
    named = (
        []
        if robots == ["disc"]
        else [f"Robot: {', '.join(robots)} (its profile's footprint, limits, lidar).", ""]
    )
    lines = [
        "# qfree compare",
        "",
        *named,
        "| family | agent | episodes | success % [95 % Wilson] | SPL | path/L* median | p90 | max | "
        "contacts | least clearance [m] | overlap px | outcomes |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    errors = 0
    for (fam, agent), every in sorted(groups.items(), key=lambda kv: (kv[0][0], agent_rank(kv[0][1]))):
        rs = [r for r in every if r["outcome"] != Outcome.ERROR]
        errors += len(every) - len(rs)
        n = len(rs)
        k = sum(r["outcome"] == Outcome.SUCCESS for r in rs)
        lo, hi = wilson(k, n)
        ratios = [r["path_ratio"] for r in rs if r["path_ratio"] is not None]
        spl = statistics.mean(r["spl"] for r in rs) if rs else 0.0

        def q(p, ratios=ratios):
            return f"{np.quantile(ratios, p):.2f}" if ratios else "-"

        outcomes = ", ".join(f"{o} {c}" for o, c in sorted(Counter(r["outcome"] for r in every).items()))
        rate = f"{100 * k / n:.0f} [{100 * lo:.0f}, {100 * hi:.0f}]" if n else "-"
        lines.append(
            f"| {fam} | {agent} | {n} | {rate} | {spl:.3f} | "
            f"{q(0.5)} | {q(0.9)} | {max(ratios) if ratios else '-'} | "
            f"{sum(r['contacts'] for r in rs)} | {_least(rs, 'min_clearance', '.3f')} | "
            f"{_most(rs, 'overlap_pixels')} | {outcomes} |"
        )
    if errors:
        lines += [
            "",
            f"{errors} episode{'' if errors == 1 else 's'} ended in an error (raised, or lost its worker, "
            "twice: see the error column of episodes.csv), left out of the table; `--resume` runs "
            f"{'it' if errors == 1 else 'them'} again.",
        ]
    searched = [r for r in rows if r.get("search_ratio") not in (None, "")]
    if searched:
        lines += [
            "",
            "The lost cow's ratio on long-wall scenes, W/|x| (the walk along the wall until the opening, "
            "over the opening's offset; the doubling search's bound is 9 - 2u/|x|):",
            "",
            "| agent | episodes reaching the opening along the wall | W/\\|x\\| median | max |",
            "|---|---|---|---|",
        ]
        by_agent = defaultdict(list)
        for r in searched:
            by_agent[r["agent"]].append(float(r["search_ratio"]))
        for agent, ratios in sorted(by_agent.items(), key=lambda kv: agent_rank(kv[0])):
            n = sum(r["agent"] == agent and r["family"] == "long-wall" for r in rows)
            med, top = statistics.median(ratios), max(ratios)
            lines.append(f"| {agent} | {len(ratios)} of {n} | {med:.2f} | {top:.2f} |")
    held = [r for r in rows if r["bug1_bound_held"] is not None or r["bug2_bound_held"] is not None]
    ok = sum(bool(r["bug1_bound_held"] or r["bug2_bound_held"]) for r in held)
    lines += ["", f"Bug bounds held on {ok} of {len(held)} successful Bug1/Bug2 episodes.", ""]
    return "\n".join(lines) + "\n"


def _least(rows: list[dict], key: str, fmt: str) -> str:
    values = [float(r[key]) for r in rows if r.get(key) not in (None, "")]
    return format(min(values), fmt) if values else "-"


def _most(rows: list[dict], key: str) -> str:
    values = [int(r[key]) for r in rows if r.get(key) not in (None, "")]
    return str(max(values)) if values else "-"


def charts(rows: list[dict], out: Path) -> None:
    """The success-rate and path-ratio charts, as a PNG at ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in rows if r["outcome"] != Outcome.ERROR]
    agents = sorted({r["agent"] for r in rows}, key=agent_rank)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    counts = []
    for a in agents:
        mine = [r for r in rows if r["agent"] == a]
        counts.append((sum(r["outcome"] == Outcome.SUCCESS for r in mine), len(mine)))
    rates = [100 * k / n for k, n in counts]
    bounds = [wilson(k, n) for k, n in counts]
    below = [max(0.0, rate - 100 * lo) for rate, (lo, _) in zip(rates, bounds, strict=True)]
    above = [max(0.0, 100 * hi - rate) for rate, (_, hi) in zip(rates, bounds, strict=True)]
    axes[0].bar(agents, rates, color="#457b9d", yerr=[below, above], capsize=4, ecolor="#1d3557")
    axes[0].set_ylabel("success [%], with its 95 % Wilson interval")
    axes[0].set_ylim(0, 105)
    scenes = len({(r["family"], r["scene"], r["seed"]) for r in rows})
    families = ", ".join(sorted({str(r["family"]) for r in rows})) or "no episodes"
    axes[0].set_title(f"success rate: {families} ({scenes} scene{'s' if scenes != 1 else ''})")
    for ax in axes:
        ax.tick_params(axis="x", labelrotation=30)
    data = [
        [r["path_ratio"] for r in rows if r["agent"] == a and r["path_ratio"] is not None] for a in agents
    ]
    if agents:
        axes[1].boxplot([d if d else [np.nan] for d in data], tick_labels=agents)
    else:
        for ax in axes:
            ax.text(0.5, 0.5, "no episode gave a result", ha="center", va="center", transform=ax.transAxes)
    axes[1].axhline(1.0, color="k", lw=0.8, ls="--")
    axes[1].set_ylabel("path length / L*")
    axes[1].set_title("empirical competitive ratio (successful episodes)")
    fig.tight_layout()
    fig.savefig(out, dpi=120, format="png")
    plt.close(fig)
