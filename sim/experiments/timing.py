"""``timing.csv`` and ``timing.md``: each episode's wall-clock and CPU figures, and per agent their medians
and the worst episode's (machine-dependent, so kept out of the deterministic files)."""

from __future__ import annotations

import statistics
from collections import defaultdict

from sim.experiments.grid import AGENT_ORDER
from sim.experiments.stats import figure

TIMING_FIELDS = [
    "episode",
    "agent",
    "outcome",
    "reset_ms",
    "first_motion_ms",
    "act_p50_ms",
    "act_p99_ms",
    "act_max_ms",
    "acts",
    "cpu_p50_ms",
    "cpu_p99_ms",
    "peak_kib",
]
"""``timing.csv``'s columns: each episode's wall-clock and CPU figures (machine-dependent): the p50 and p99
of its decisions' thread CPU time (``act()``, and a localiser's updates), and on the traced episodes (the
hardware row's: exact map, 4 m, 72 rays, the first ``--range-seeds`` seeds) the most memory one call of the
agent held at once [KiB] (:func:`sim.episode.loop.run_episode`); a traced episode's CPU figures are left
empty (tracing slows it)."""


def _ms(v) -> float | None:
    return None if v in (None, "") else float(v)


def timing_table(
    timings: list[dict], wall: float, ran: int, episodes: int, runner, backend: str, agents=AGENT_ORDER
) -> str:
    """``timing.md``: per agent, the median over episodes of each episode's wall-clock figures, and the
    worst episode's."""
    by = defaultdict(list)
    for t in timings:
        by[t["agent"]].append(t)
    lines = [
        "# Run-time figures (wall clock: machine-dependent)",
        "",
        f"{ran} of {episodes} episodes run in {wall / 60:.1f} min on {runner!r} ({backend}); per episode "
        "its median (p50) and p99 act() time, then the median over episodes and the worst episode.",
        "",
        "| agent | ms to first motion (median) | act() p50, median of episodes "
        "| act() p99, median of episodes | worst episode's p99 | slowest act() | reset ms (median) |",
        "|---|---|---|---|---|---|---|",
    ]
    for a in agents:
        ts = [t for t in by[a] if _ms(t.get("act_p50_ms")) is not None]
        if not ts:
            continue

        def med(key, ts=ts):
            v = [_ms(t[key]) for t in ts if _ms(t[key]) is not None]
            return statistics.median(v) if v else None

        worst = max(_ms(t["act_p99_ms"]) for t in ts)
        slowest = max(_ms(t["act_max_ms"]) for t in ts)
        lines.append(
            f"| {a} | {figure(med('first_motion_ms'), '.1f')} | {figure(med('act_p50_ms'))} | "
            f"{figure(med('act_p99_ms'))} | {worst:.2f} | {slowest:.1f} | {figure(med('reset_ms'), '.1f')} |"
        )
    hardware = []
    for a in agents:
        cpu = [t for t in by[a] if _ms(t.get("cpu_p50_ms")) is not None]
        peaks = [_ms(t["peak_kib"]) for t in by[a] if _ms(t.get("peak_kib")) is not None]
        if not cpu and not peaks:
            continue
        p50 = [_ms(t["cpu_p50_ms"]) for t in cpu]
        p99 = [_ms(t["cpu_p99_ms"]) for t in cpu]

        def mid(v):
            return statistics.median(v) if v else None

        hardware.append(
            f"| {a} | {len(cpu)} | {figure(mid(p50), '.3f')} | {figure(mid(p99), '.3f')} | "
            f"{figure(max(p99) if p99 else None, '.3f')} | {len(peaks)} | {figure(mid(peaks), '.0f')} | "
            f"{figure(max(peaks) if peaks else None, '.0f')} |"
        )
    if hardware:
        lines += [
            "",
            "## Hardware: CPU per decision and working memory",
            "",
            "CPU: the thread's CPU time in each act() (and a localiser's updates since the last one), per "
            "episode its p50 and p99, then the median over episodes and the worst episode's p99 (the traced "
            "episodes left out). Memory: on the traced episodes (exact map, 4 m, 72 rays, the hardware row's "
            "seeds), the most Python memory one call of the agent (its reset or an act()) held at once above "
            "what was allocated when it began (tracemalloc; a cache that an earlier episode in the same "
            "worker filled is not counted again).",
            "",
            "| agent | episodes | CPU p50 [ms], median | CPU p99 [ms], median | worst episode's p99 [ms] "
            "| traced episodes | working memory [KiB], median | largest [KiB] |",
            "|---|---|---|---|---|---|---|---|",
            *hardware,
        ]
    return "\n".join(lines) + "\n"
