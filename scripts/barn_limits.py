"""What limits an agent on BARN worlds, measured: each run exactly as ``qfree benchmark barn`` runs it
(:func:`sim.benchmarks.sweep.barn_job`, the Jackal, the challenge's rules, PyBullet), watched by an observer
of the episode loop that records, after the rules' clock starts, how long the robot did not translate (its
true speed under 0.05 m/s: stopped, or turning on the spot) and the longest such stretch, its mean speed
where the nearest return was within 0.3 m of its lidar (in a gap) and elsewhere, the time spent in the
hybrid's TangentBug fallback, and, from the agent's own statistics, its replans, its lattice plans and its
footprint guard's vetoes::

    python scripts/barn_limits.py PATH --worlds 114,126,144 --runs 0,1,2 --agent hybrid --workers 2

PATH is a clone of github.com/Daffan/the-barn-challenge. Writes ``bench-out/barn-limits.md`` (a row a run,
and the means over the runs that timed out and those that succeeded) with the command, the commit and the
machine.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim.benchmarks.sweep import barn_job, load_worlds  # noqa: E402
from sim.episode.loop import run_episode  # noqa: E402
from sim.episode.observe import Observer  # noqa: E402
from sim.output.provenance import machine, short_commit  # noqa: E402

STOPPED = 0.05
"""A robot slower than this stands still [m/s]."""
GAP = 0.3
"""A nearest return within this of the lidar: the robot is in a gap [m]."""


class Motion(Observer):
    """Speeds, stops and the fallback's time, after the rules' clock starts."""

    def __init__(self):
        self.last = None
        self.stopped = self.fallback = 0.0
        self.longest = self.run_of = 0.0
        self.gap, self.open = [], []

    def reset(self, start):
        self.env, self.dt, self.last = start.env, start.dt, start.env.trail[0][1:3]

    def stepped(self, step):
        x, y, _ = step.pose
        v = math.hypot(x - self.last[0], y - self.last[1]) / self.dt
        self.last = (x, y)
        if self.env.clock_start is None:
            return
        inner = getattr(self.agent_of(step), "fallback", None)
        self.fallback += self.dt if inner is not None else 0.0
        if v < STOPPED:
            self.stopped += self.dt
            self.run_of += self.dt
            self.longest = max(self.longest, self.run_of)
        else:
            self.run_of = 0.0
            (self.gap if float(step.obs["lidar"].min()) < GAP else self.open).append(v)

    def decided(self, decision):
        self.agent = decision.agent

    def agent_of(self, step):
        agent = getattr(self, "agent", None)
        return getattr(agent, "inner", agent)


def one(job) -> dict:
    watch = Motion()
    r = run_episode(job.config, observers=[watch])
    stats = r.agent_stats
    clock = r.clock_start_s or 0.0
    return {
        "world": job.world,
        "run": job.run,
        "outcome": str(r.outcome),
        "time_s": r.sim_time - clock,
        "stopped_s": watch.stopped,
        "longest_stop_s": watch.longest,
        "fallback_s": watch.fallback,
        "gap_speed": statistics.fmean(watch.gap) if watch.gap else math.nan,
        "open_speed": statistics.fmean(watch.open) if watch.open else math.nan,
        "replans": stats.get("replans", 0),
        "lattice_plans": stats.get("lattice_plans", 0),
        "vetoes": stats.get("guard_vetoes", 0),
    }


COLUMNS = (
    ("time_s", "time [s]", "{:.1f}"),
    ("stopped_s", "not translating [s]", "{:.1f}"),
    ("longest_stop_s", "longest such [s]", "{:.1f}"),
    ("fallback_s", "in the fallback [s]", "{:.1f}"),
    ("gap_speed", "speed in gaps [m/s]", "{:.2f}"),
    ("open_speed", "speed elsewhere [m/s]", "{:.2f}"),
    ("replans", "replans", "{:.0f}"),
    ("lattice_plans", "lattice plans", "{:.0f}"),
    ("vetoes", "guard vetoes", "{:.0f}"),
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("path", type=Path, help="a clone of the-barn-challenge")
    ap.add_argument("--worlds", required=True, help="world numbers, ','-separated")
    ap.add_argument("--runs", default="0", help="run numbers, ','-separated (default: %(default)s)")
    ap.add_argument("--agent", default="hybrid", help="(default: %(default)s)")
    ap.add_argument("--workers", type=int, default=2, help="(default: %(default)s)")
    ap.add_argument("--out", type=Path, default=ROOT / "bench-out", help="(default: bench-out)")
    args = ap.parse_args(argv)
    runs = [int(k) for k in args.runs.split(",")]
    jobs = [
        barn_job(w.scene, w.index, k, args.agent, w.optimal_time)
        for w in load_worlds(args.path, args.worlds)
        for k in runs
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(one, jobs))
    command = "python scripts/barn_limits.py " + " ".join(argv if argv is not None else sys.argv[1:])
    head = "| world | run | outcome | " + " | ".join(c[1] for c in COLUMNS) + " |"
    lines = [
        f"# What limits {args.agent} on BARN",
        "",
        f"`{command}` at commit {short_commit()} on {machine()}.",
        "",
        head,
        "|" + "---|" * (3 + len(COLUMNS)),
    ]
    for r in rows:
        cells = [f.format(r[k]) for k, _, f in COLUMNS]
        lines.append(f"| {r['world']} | {r['run']} | {r['outcome']} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "| runs | n | " + " | ".join(c[1] for c in COLUMNS) + " |",
        "|" + "---|" * (2 + len(COLUMNS)),
    ]
    for outcome in ("timeout", "success", "collision"):
        chosen = [r for r in rows if r["outcome"] == outcome]
        if chosen:
            means = []
            for k, _, f in COLUMNS:
                v = [r[k] for r in chosen if not math.isnan(r[k])]
                means.append(f.format(statistics.fmean(v)) if v else "-")
            lines.append(f"| {outcome} (mean) | {len(chosen)} | " + " | ".join(means) + " |")
    text = "\n".join(lines) + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "barn-limits.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
