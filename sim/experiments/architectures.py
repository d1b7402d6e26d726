"""``qfree architectures``: the second lecture's "Criteria For Selection" table, filled with measurements.

MIT 6.141 "Control Architectures" names four architectures and leaves its selection table empty. Here each
is represented by agents (deliberative: ``planned``; reactive: ``bug0``, ``vfh``; behavior-based: ``bug1``,
``bug2``, ``tangentbug``, ``subsumption``; hybrid: ``hybrid``), run paired over a grid of scene families x
conditions: map errors (seeded perturbations of the map, :mod:`planner.perturb`) on every seed and, on the
first ``--complication-seeds`` seeds of each family with the exact map, the complications beyond the map
(moving discs, noisy lidar, odometry drift, wheel-gain error), shorter lidars, and latencies added to every
decision under moving discs. The four criteria are measured:

- task and environment: success per family and per map error, SPL and median path/L*, contact onsets per
  100 episodes, % of time within 0.1 m of an obstacle;
- run-time constraints: with thinking charged to simulated time (``--think``, :mod:`sim.episode.think`;
  ``model`` by default, deterministic), the time to first motion, decisions per second, the share of the
  episode spent thinking, the decision cost p50 and p99 (the median over episodes, and the worst episode),
  replans, and success as latency grows; wall-clock figures in ``timing.md`` (machine-dependent, so kept out
  of the deterministic files);
- correctness and completeness: correct ``no_path``/``declared_unreachable`` on ``enclosed`` at every lidar
  range (and the timeouts there), false ones wherever the world has a path, under every condition; Bug bound
  violations;
- hardware: what each needs, success with a lidar of 1, 2 and 4 m range and of 8, 18 and 72 rays, and
  against odometry drift and lidar noise; in ``timing.md`` the CPU time per decision (per episode p50 and
  p99, their median and the worst episode) and the most memory one call of the agent held (traced on the
  hardware row's exact-map episodes).

Every rate is k/n (p %) [Wilson 95 %] with n the distinct episodes behind it. An agent that ignores the map
runs one episode per world, which stands for every map error that leaves the world alone (all but
``blocker``): ``episodes.csv`` holds one row per distinct episode (its ``episode`` number), ``cells.csv``
says which episode stands for which (condition, lidar range, latency) cell of which agent, and a rate pooled
over cells counts each episode once. The grid runs on the crash-safe, resumable engines of ``qfree compare``
(:mod:`sim.experiments.engines`: ``--workers``, ``--cluster``, ``--resume``); ``episodes.csv``,
``cells.csv``, ``criteria.md`` and ``knowledge.png`` are the same, byte for byte, for the same arguments
(``--think model`` or ``none``), however the run was interrupted and resumed.
"""

from __future__ import annotations

import csv
import io
import json
import statistics
import time
from collections import defaultdict
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from planner.generate import generate_scene
from planner.perturb import parse_ops
from sim.agents import REGISTRY
from sim.agents.base import split_localised
from sim.constants import DECLARED, LIDAR_RAYS, Outcome
from sim.episode.budget import BASE_S, CAP_S, SLACK
from sim.episode.config import EpisodeConfig
from sim.episode.think import rates_said
from sim.experiments.engines import Failure, csv_line, engine, logged, read_log, same_state
from sim.experiments.grid import (
    AGENT_ORDER,
    ARCHITECTURES,
    Grid,
    knowledge_levels,
    seeds_said,
)
from sim.experiments.rows import FIELDS, INT_FIELDS, Job, episode, error_row, job, parse_row, row_of
from sim.experiments.stats import wilson
from sim.output.files import OutputSet, output_path, prepare_dir
from sim.output.provenance import identity

NEEDS = {
    "planned": "a map, localisation (pose), lidar (arc check)",
    "bug0": "goal bearing, odometry, lidar",
    "bug1": "goal bearing, odometry, lidar",
    "bug2": "goal bearing, odometry, lidar",
    "tangentbug": "goal bearing, odometry, lidar (range matters)",
    "vfh": "goal bearing, odometry, lidar",
    "subsumption": "goal bearing, odometry, lidar",
    "hybrid": "a map (may be wrong or empty), localisation, lidar",
    "planned+loc": "a map, odometry, lidar (it localises on the map with them)",
    "hybrid+loc": "a map (may be wrong or empty), odometry, lidar (it localises on the map with them)",
}
THINK_FIELDS = ["decisions", "think_time", "think_share", "think_p50", "think_p99"]
"""Per episode with thinking charged: decisions, their total cost [s], the share of the episode's time spent
thinking, the p50 and p99 decision cost [s]."""
FIELDS_ALL = [
    "episode",
    *FIELDS[:5],
    "lidar_range",
    "lidar_rays",
    "latency",
    *FIELDS[5:],
    *THINK_FIELDS,
    "time_limit",
    "state_bytes",
    "look_ahead",
]
"""``episodes.csv``'s columns: one row per distinct episode (``map_error`` is the perturbation its world and
map were run with: ``""`` for a map-free agent's episode that stands for several map errors; ``time_limit``
the limit its theory gave, empty where the fixed limit held)."""
CELL_FIELDS = ["episode", "family", "seed", "agent", "condition", "lidar_range", "lidar_rays", "latency"]
"""``cells.csv``'s columns: which episode stands for which (condition, lidar range and rays, latency) of an
agent."""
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
COMMAND = "qfree architectures"
BUMP = 0
"""``lidar_rays`` of an episode whose robot has no lidar, only a bump ring (``sensor="bump"``)."""


def _uses_map(agent: str) -> bool:
    return REGISTRY[split_localised(agent)[0]].uses_map


@dataclass(frozen=True, slots=True)
class Cell:
    """One (agent, family, seed, condition, lidar range and rays, latency) of the grid and the episode behind
    it."""

    episode: int
    family: str
    seed: int
    agent: str
    condition: str
    """The map error or complication (``""``: the exact map)."""
    lidar: float
    latency: float
    rays: int = LIDAR_RAYS


def grid_jobs(grid: Grid) -> tuple[list[Job], list[Cell]]:
    """The grid's distinct jobs (keyed by what they share) and its cells, each naming the job behind it."""
    distinct: dict[tuple, int] = {}
    jobs: list[Job] = []
    cells: list[Cell] = []
    knowledge = [e for e in grid.knowledge if e not in grid.errors]
    for family in grid.families:
        for i in range(grid.episodes):
            scene_seed = grid.seed + i
            scene = generate_scene(family, grid.seed, i)
            # enclosed: scored on correctness only
            first = i < grid.complication_seeds and family != "enclosed"
            extra = [c for c in grid.complications if c not in grid.errors] if first else []
            runs = [(e, 0.0) for e in (*grid.errors, *knowledge, *extra)]
            if first:
                runs += [(grid.latency_under, lat) for lat in grid.latencies]
            for error, latency in runs:
                ops = parse_ops(error) if error else ()
                # a blocker or a moving disc changes the world, noise every agent's episode: not shared
                world_changes = any(o.name in ("blocker", "dynamic") or o.is_noise for o in ops)
                for agent in grid.agents:
                    short = error == "" and latency == 0.0 and i < grid.range_seeds
                    sensors = [(4.0, LIDAR_RAYS)]
                    if short:
                        sensors += [(r, LIDAR_RAYS) for r in grid.ranges]
                        if family != "enclosed":
                            sensors += [(4.0, n) for n in grid.rays]
                            if grid.bump and REGISTRY[agent].touch:
                                sensors.append((4.0, BUMP))
                    for lidar, rays in sensors:
                        shared = _uses_map(agent) or world_changes
                        key = (family, i, agent, lidar, rays, latency, error if shared else "")
                        if key not in distinct:
                            j = job(
                                agent,
                                scene,
                                family,
                                scene_seed,
                                grid.backend,
                                perturb=ops if shared else (),
                                max_steps=EpisodeConfig.steps(grid.max_time),
                            )
                            j = replace(
                                j,
                                config=replace(
                                    j.config,
                                    lidar_range=lidar,
                                    lidar_rays=LIDAR_RAYS if rays == BUMP else rays,
                                    sensor="bump" if rays == BUMP else "lidar",
                                    think=grid.think,
                                    latency=latency,
                                    time_limit=grid.time_limit,
                                ),
                            )
                            # the hardware row's memory: traced on its standard sensor's episodes
                            traced = (
                                i < grid.range_seeds
                                and (lidar, rays, latency) == (4.0, LIDAR_RAYS, 0.0)
                                and family != "enclosed"
                                and key[-1] == ""  # the exact map's world
                            )
                            distinct[key] = len(jobs)
                            jobs.append(replace(j, trace_memory=traced))
                        cells.append(
                            Cell(distinct[key], family, scene_seed, agent, error, lidar, latency, rays)
                        )
    return jobs, cells


def _run(j: Job) -> tuple[dict, dict, dict]:
    """A worker's part of one episode: its row, its wall-clock figures and which qfree ran it."""
    r = episode(j)
    act, cpu = r.timing["act_ms"], r.timing["act_cpu_ms"]
    untraced = cpu and not j.trace_memory
    peak = r.timing.get("peak_bytes")
    timing = {
        "reset_ms": round(r.timing["reset_ms"], 3),
        "first_motion_ms": None
        if r.timing["first_motion_ms"] is None
        else round(r.timing["first_motion_ms"], 3),
        "act_p50_ms": round(float(np.percentile(act, 50)), 4) if act else None,
        "act_p99_ms": round(float(np.percentile(act, 99)), 4) if act else None,
        "act_max_ms": round(max(act), 4) if act else None,
        "acts": len(act),
        "cpu_p50_ms": round(float(np.percentile(cpu, 50)), 4) if untraced else None,
        "cpu_p99_ms": round(float(np.percentile(cpu, 99)), 4) if untraced else None,
        "peak_kib": None if peak is None else round(peak / 1024, 1),
    }
    row = row_of(j, r) | _cell_of(j)
    t = r.think or {}
    row |= {
        "decisions": t.get("decisions"),
        "think_time": None if t.get("thinking_s") is None else round(t["thinking_s"], 6),
        "think_share": None if t.get("share") is None else round(t["share"], 6),
        "think_p50": None if t.get("p50_s") is None else round(t["p50_s"], 6),
        "think_p99": None if t.get("p99_s") is None else round(t["p99_s"], 6),
        "time_limit": None if r.time_limit_s is None else round(r.time_limit_s, 3),
        "state_bytes": r.state_bytes,
        "look_ahead": round(r.look_ahead_m, 3),
    }
    return row, timing, identity()


@dataclass(frozen=True)
class Criteria:
    """What one grid gave: ``criteria.md``'s table, the rows of ``episodes.csv`` (one per distinct
    episode) and the cells they stand for."""

    table: str
    rows: tuple[dict, ...]
    cells: tuple[Cell, ...]
    ran: int
    """Episodes run by this call (the others were resumed) [-]."""
    wall_s: float
    engine: str = ""
    timing: str = field(default="", repr=False)
    """``timing.md``'s text (wall clock: machine-dependent)."""

    @property
    def episodes(self) -> int:
        """Distinct episodes [-]."""
        return len(self.rows)


def manifest(grid: Grid) -> dict:
    """What decides the grid's rows, as ``sweep.json`` holds it (``--resume`` refuses another grid's)."""
    return {"command": grid.command(), "fields": FIELDS_ALL}


def architectures(
    grid: Grid, out: Path, workers: int = 2, cluster: str | None = None, resume: bool = False
) -> Criteria:
    """Run the grid, one crash-safe task per distinct episode, on ``workers`` processes (or the Dask
    ``cluster``), appending each episode's row to ``episodes.csv`` and ``timing.csv`` as it ends; with
    ``resume``, the episodes a previous run of the same grid left there are kept. At the end every file is
    written in canonical order, with ``cells.csv``, ``criteria.md``, ``timing.md`` and (with two knowledge
    levels or more) ``knowledge.png``, renamed into place together."""
    out = prepare_dir(out)
    jobs, cells = grid_jobs(grid)
    state = manifest(grid)
    log_path, timing_path = output_path(out, "episodes", ".csv"), output_path(out, "timing", ".csv")
    state_path = output_path(out, "sweep", ".json")
    index = {(str(k),): k for k in range(len(jobs))}
    done: dict[int, str] = {}
    timed: dict[int, str] = {}
    if resume and (log_path.exists() or state_path.exists()):
        _same_grid(state_path, state)
        if log_path.exists() and timing_path.exists():
            done = read_log(log_path, FIELDS_ALL, ("episode",), index)
            timed = read_log(timing_path, TIMING_FIELDS, ("episode",), index)
            done = {k: v for k, v in done.items() if k in timed}
            timed = {k: v for k, v in timed.items() if k in done}
    header = csv_line(dict(zip(FIELDS_ALL, FIELDS_ALL, strict=True)), FIELDS_ALL)
    timing_header = csv_line(dict(zip(TIMING_FIELDS, TIMING_FIELDS, strict=True)), TIMING_FIELDS)
    runner = engine(workers, cluster, COMMAND)  # a cluster of another qfree is refused before any file
    todo = [k for k in range(len(jobs)) if k not in done]
    wall0 = time.perf_counter()
    try:
        with OutputSet(out) as files:
            files.temp(state_path).write_text(json.dumps(state | {"complete": False}, indent=1) + "\n")
            files.temp(log_path).write_text(header + "".join(done[k] for k in sorted(done)), newline="")
            files.temp(timing_path).write_text(
                timing_header + "".join(timed[k] for k in sorted(timed)), newline=""
            )
            files.commit(replaces=[output_path(out, n, x) for n, x in _outputs_made_at_the_end()])
        with (
            open(log_path, "a", newline="", encoding="utf-8") as log,
            open(timing_path, "a", newline="", encoding="utf-8") as tlog,
        ):

            def record(k: int, result) -> None:
                if isinstance(result, Failure):
                    row, timing = error_row(jobs[k], result.error) | _cell_of(jobs[k]), {}
                else:
                    row, timing, _ = result
                row["episode"] = k
                timing = timing | {"episode": k, "agent": row["agent"], "outcome": row["outcome"]}
                # the timing line first: an episode whose row is logged has its timing
                timed[k] = csv_line(timing, TIMING_FIELDS)
                tlog.write(timed[k])
                tlog.flush()
                done[k] = csv_line(row, FIELDS_ALL)
                log.write(done[k])
                log.flush()

            logged(_run, jobs, runner, todo, len(done), record, COMMAND)
    finally:
        runner.close()
    wall = time.perf_counter() - wall0
    text = header + "".join(done[k] for k in range(len(jobs)))
    rows = [_typed(r) for r in csv.DictReader(io.StringIO(text, newline=""))]
    timing_text = timing_header + "".join(timed[k] for k in range(len(jobs)))
    timings = list(csv.DictReader(io.StringIO(timing_text, newline="")))
    cells_text = io.StringIO(newline="")
    w = csv.writer(cells_text)
    w.writerow(CELL_FIELDS)
    for c in cells:
        w.writerow([c.episode, c.family, c.seed, c.agent, c.condition, c.lidar, c.rays, c.latency])
    table = criteria(rows, cells, grid)
    timing_md = timing_table(timings, wall, len(todo), len(jobs), runner, grid.backend, grid.agents)
    chart = output_path(out, "knowledge", ".png")
    with OutputSet(out) as files:
        files.temp(log_path).write_text(text, newline="")
        files.temp(timing_path).write_text(timing_text, newline="")
        files.temp(output_path(out, "cells", ".csv")).write_text(cells_text.getvalue(), newline="")
        if len(knowledge_levels(grid)) >= 2:
            knowledge_chart(expand(rows, cells), grid, files.temp(chart))
        files.temp(output_path(out, "timing", ".md")).write_text(timing_md)
        files.temp(output_path(out, "criteria", ".md")).write_text(table)
        files.temp(state_path).write_text(json.dumps(state | {"complete": True}, indent=1) + "\n")
        files.commit(replaces=[chart])  # a grid without a knowledge curve leaves no old chart behind
    return Criteria(
        table=table,
        rows=tuple(rows),
        cells=tuple(cells),
        ran=len(todo),
        wall_s=wall,
        engine=repr(runner),
        timing=timing_md,
    )


def _outputs_made_at_the_end() -> list[tuple[str, str]]:
    """The files only a finished grid writes: an earlier grid's are removed when this one starts."""
    return [("cells", ".csv"), ("criteria", ".md"), ("timing", ".md"), ("knowledge", ".png")]


def _cell_of(j: Job) -> dict:
    return {
        "lidar_range": j.config.lidar_range,
        "lidar_rays": BUMP if j.config.sensor == "bump" else j.config.lidar_rays,
        "latency": j.config.latency,
    }


def _same_grid(state_path: Path, state: dict) -> None:
    """Refuse ``--resume`` into a folder whose grid had other parameters (rows of two grids would mix)."""
    same_state(state_path, state, "grid")


INTS = INT_FIELDS | {"episode", "decisions", "state_bytes", "lidar_rays"}
"""The whole-number columns of ``episodes.csv``."""


def _typed(values: dict[str, str]) -> dict:
    """A row of episodes.csv with its types (empty cells None)."""
    return parse_row(values, INTS)


def expand(rows: list[dict], cells) -> list[dict]:
    """One row per cell: its episode's row with the cell's condition (as ``map_error``), lidar range and rays,
    and latency. Shared episodes appear once per cell they stand for: pool over them with
    :func:`distinct`."""
    by_id = {r["episode"]: r for r in rows}
    return [
        by_id[c.episode]
        | {"map_error": c.condition, "lidar_range": c.lidar, "lidar_rays": c.rays, "latency": c.latency}
        for c in cells
    ]


def distinct(rows: list[dict]) -> list[dict]:
    """Cell rows with each episode once, errors left out (they gave no result)."""
    seen: dict[int, dict] = {}
    for r in rows:
        if r["outcome"] != Outcome.ERROR:
            seen.setdefault(r["episode"], r)
    return [seen[k] for k in sorted(seen)]


# --------------------------------------------------------------------------------------------------
# the table


def _rate(k: int, n: int) -> str:
    """k/n (p %) [Wilson 95 %]."""
    if n == 0:
        return "-"
    lo, hi = wilson(k, n)
    return f"{k}/{n} ({100 * k / n:.0f} %) [{100 * lo:.0f}, {100 * hi:.0f}]"


def _f(x, fmt=".2f") -> str:
    return "-" if x is None else format(x, fmt)


def _num(r, key):
    v = r.get(key)
    return None if v in (None, "") else float(v)


def _scope(grid: Grid) -> str:
    """What the rows without a map error in their label pool."""
    if len(grid.errors) == 1:
        return f"map `{grid.errors[0]}`" if grid.errors[0] else "exact map"
    return f"pooled over the {len(grid.errors)} map errors"


def _header(grid: Grid) -> list[str]:
    """The sentences above the table, each said of this grid."""
    errors = ", ".join(f"`{e}`" if e else "exact" for e in grid.errors)
    seeds = f"{grid.episodes} seed{'s' if grid.episodes > 1 else ''} from {grid.seed}"
    fams = ", ".join(f"`{f}`" for f in grid.families)
    said = [
        f"`{grid.command()}`: {len(grid.agents)} agents on the same seeded scenes ({fams}; {seeds} each), "
        f"paired, on the {grid.backend} backend, under the map error{'s' if len(grid.errors) > 1 else ''} "
        f"{errors}."
    ]
    open_families = [f for f in grid.families if f != "enclosed"]
    if "enclosed" in grid.families:
        said.append("`enclosed` is scored only under correctness (its goals are unreachable).")
    if grid.complications and open_families:
        listed = ", ".join(f"`{c}`" for c in grid.complications)
        said.append(
            f"The complications {listed} run with the exact map on {seeds_said(grid.complication_seeds)} of "
            "each family" + (" but `enclosed`." if "enclosed" in grid.families else ".")
        )
    if grid.latencies and open_families:
        listed = ", ".join(f"{v:g} s" for v in grid.latencies)
        said.append(
            f"Latencies of {listed} added to every decision run under `{grid.latency_under}` on the same "
            "seeds."
        )
    if grid.ranges:
        listed = ", ".join(f"{r:g} m" for r in grid.ranges)
        said.append(
            f"Lidar ranges {listed} (besides 4 m) run with the exact map on {seeds_said(grid.range_seeds)}."
        )
    if grid.bump and open_families:
        said.append(
            "Bug0, Bug1 and Bug2 run with a bump ring and no lidar (`lidar_rays` 0: 8 contact switches on a "
            "skirt 5 cm beyond the body) with the exact map on the same seeds"
            + (" but `enclosed`." if "enclosed" in grid.families else ".")
        )
    if grid.rays and open_families:
        listed = ", ".join(str(n) for n in grid.rays)
        said.append(
            f"Lidars of {listed} rays (besides {LIDAR_RAYS}; 4 m) run with the exact map on the same seeds"
            + (" but `enclosed`." if "enclosed" in grid.families else ".")
        )
    levels = knowledge_levels(grid)
    if len(levels) >= 2:
        extra = [e for e in grid.knowledge if e not in grid.errors]
        more = f" (`{'`, `'.join(extra)}` run for it only)" if extra else ""
        said.append(f"`knowledge.png` plots success against {len(levels)} levels of map knowledge{more}.")
    if grid.think == "none":
        said.append("Thinking is not charged (`--think none`): the simulation stands while an agent decides.")
    elif grid.think == "model":
        said.append(
            "Thinking is charged to simulated time by the counted-work model (`--think model`): "
            f"{rates_said(grid.localize)}; while an agent thinks the robot keeps its last command."
        )
    else:
        said.append(
            "Thinking is charged to simulated time by the wall clock (`--think measured`: not reproducible);"
            " while an agent thinks the robot keeps its last command."
        )
    cap = "300 s" if grid.max_time is None else f"{grid.max_time:g} s"
    if grid.time_limit == "theory":
        said.append(
            f"Bug1, Bug2 and planned end at the limit their path bound gives ({BASE_S:g} s + {SLACK:g} x the "
            f"bound over their speed, at most {CAP_S:g} s, re-read as they meet obstacles; `time_limit` in "
            f"`episodes.csv`), in a world that stands still with exact odometry; every other episode at "
            f"the fixed {cap}."
        )
    elif grid.max_time is not None:
        said.append(f"Every episode ends at {cap} of simulated time.")
    said.append(
        "Every rate is k/n (p %) [Wilson 95 %], n the distinct episodes behind it (`cells.csv` maps the "
        "cells to the episodes of `episodes.csv`); an architecture's column gives its best agent's rate and "
        f"the median of its agents'. Rows that name no map error: {_scope(grid)}."
    )
    return said


class Table:
    """``criteria.md``'s main table: one column per agent, then one per architecture."""

    def __init__(self, cells: list[dict], architectures=ARCHITECTURES) -> None:
        self.cells = cells
        self.architectures = architectures
        self.agents = tuple(a for _, agents in architectures for a in agents)
        self.lines: list[str] = []
        header = ["criterion"] + [f"{arch}: {a}" for arch, agents in architectures for a in agents]
        header += [f"**{arch}** (best; median)" for arch, _ in architectures]
        self.width = len(header)
        self.lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]

    def section(self, name: str) -> None:
        self.lines.append(f"| **{name}** |" + " |" * (self.width - 1))

    def select(self, agent: str, keep) -> list[dict]:
        return distinct([r for r in self.cells if r["agent"] == agent and keep(r)])

    def rate(self, label: str, keep, hit) -> None:
        """A rate row: of the distinct episodes each agent has in the cells ``keep`` selects, those ``hit``
        accepts."""
        got: dict[str, tuple[int, int]] = {}
        for a in self.agents:
            rs = self.select(a, keep)
            got[a] = (sum(bool(hit(r)) for r in rs), len(rs))
        row = [_rate(*got[a]) for a in self.agents]
        for _, agents in self.architectures:
            shares = [(got[a][0] / got[a][1], a) for a in agents if got[a][1]]
            if not shares:
                row.append("-")
            elif len(agents) == 1:
                row.append(f"{100 * shares[0][0]:.0f} %")
            else:
                best = max(shares, key=lambda s: (s[0], -agents.index(s[1])))
                med = statistics.median(p for p, _ in shares)
                row.append(f"{best[1]} {100 * best[0]:.0f} %; {100 * med:.0f} %")
        self.lines.append("| " + label + " | " + " | ".join(row) + " |")

    def value(self, label: str, keep, fn) -> None:
        """A row of one figure per agent, ``fn`` of its distinct episodes (no architecture aggregate)."""
        row = [fn(self.select(a, keep)) for a in self.agents]
        self.lines.append("| " + label + " | " + " | ".join(row) + " |" + " |" * len(self.architectures))

    def text(self, label: str, fn) -> None:
        self.lines.append(
            "| "
            + label
            + " | "
            + " | ".join(fn(a) for a in self.agents)
            + " |"
            + " |" * len(self.architectures)
        )


def _success(r) -> bool:
    return r["outcome"] == Outcome.SUCCESS


def _median(rs, key, fmt=".2f", scale=1.0, unit="") -> str:
    v = [_num(r, key) for r in rs if _num(r, key) is not None]
    return f"{scale * statistics.median(v):{fmt}}{unit}" if v else "-"


def criteria(rows: list[dict], cells, grid: Grid) -> str:
    """``criteria.md`` of a grid's distinct episodes ``rows`` and its ``cells``."""
    every = expand(rows, cells)
    errors = grid.errors
    first_n, ranged_n = grid.complication_seeds, grid.range_seeds
    open_families = [f for f in grid.families if f != "enclosed"]

    def base(r) -> bool:  # a cell of the table's map errors, the 4 m lidar of 72 rays, no added latency
        return r["lidar_range"] == 4.0 and r["lidar_rays"] == LIDAR_RAYS and r["latency"] == 0.0

    def open_cell(r) -> bool:
        return base(r) and r["family"] != "enclosed" and r["map_error"] in errors

    def first_seeds(r) -> bool:
        return int(r["seed"]) - grid.seed < first_n

    t = Table(every, grid.architectures)
    lines = ["# Criteria For Selection, measured", "", " ".join(_header(grid)), ""]
    scope = _scope(grid)
    t.section("task and environment")
    if open_families:
        if len(errors) > 1 or len(open_families) > 1:
            fams = f"{len(open_families)} famil{'ies' if len(open_families) > 1 else 'y'}"
            t.rate(
                f"success, pooled ({fams}; {scope})",
                open_cell,
                _success,
            )
        if "" in errors and len(open_families) > 1:
            for fam in open_families:
                t.rate(
                    f"success, `{fam}`, exact map",
                    lambda r, fam=fam: base(r) and r["family"] == fam and r["map_error"] == "",
                    _success,
                )
        for e in errors:
            t.rate(
                f"success, map: {e or 'exact'}", lambda r, e=e: open_cell(r) and r["map_error"] == e, _success
            )

        def spl(rs):
            ratios = [_num(r, "path_ratio") for r in rs if _num(r, "path_ratio") is not None]
            med = statistics.median(ratios) if ratios else None
            return f"SPL {statistics.mean(float(r['spl']) for r in rs):.2f}, path/L* {_f(med)}" if rs else "-"

        def contacts(rs):
            return f"{100 * sum(int(r['contacts']) for r in rs) / len(rs):.1f}" if rs else "-"

        def near(rs):
            total = sum(float(r["sim_time"]) for r in rs)
            return f"{100 * sum(float(r['near_time']) for r in rs) / total:.1f} %" if total else "-"

        t.value(f"SPL, median path/L* ({scope})", open_cell, spl)
        t.value(f"contact onsets per 100 episodes ({scope})", open_cell, contacts)
        t.value(f"time within 0.1 m of an obstacle ({scope})", open_cell, near)

    def complication(e, clean=False):
        def keep(r):
            return base(r) and r["family"] != "enclosed" and r["map_error"] == e and first_seeds(r)

        def hit(r):
            return _success(r) and (not clean or int(r["contacts"]) == 0)

        return keep, hit

    first = seeds_said(first_n)
    complications = grid.complications if open_families else ()
    if complications and "" in errors:
        t.rate(f"success, exact map ({first})", *complication(""))
    for e in complications:
        if not e.startswith(("odom", "lidar_noise")):  # those two: under hardware
            t.rate(f"success, exact map + `{e}` ({first})", *complication(e))
        if e.startswith("dynamic"):
            t.rate(f"success with 0 contacts, `{e}` ({first})", *complication(e, clean=True))

    t.section("run-time constraints")
    exact_open = lambda r: base(r) and r["family"] != "enclosed" and r["map_error"] == ""  # noqa: E731
    if open_families and "" in errors:
        t.value(
            "time to first motion (simulated, median; exact map)",
            exact_open,
            lambda rs: _median(rs, "first_motion", ".3f", unit=" s"),
        )
        if grid.think != "none":

            def per_second(rs):
                v = [
                    int(r["decisions"]) / float(r["sim_time"]) for r in rs if r["decisions"] and r["sim_time"]
                ]
                return f"{statistics.median(v):.1f}" if v else "-"

            def cost(rs):
                p50 = [_num(r, "think_p50") for r in rs if _num(r, "think_p50") is not None]
                p99 = [_num(r, "think_p99") for r in rs if _num(r, "think_p99") is not None]
                if not p50:
                    return "-"
                return (
                    f"{1000 * statistics.median(p50):.2f} / {1000 * statistics.median(p99):.2f} ms "
                    f"(worst {1000 * max(p99):.1f})"
                )

            t.value("decisions per simulated second (median; exact map)", exact_open, per_second)
            t.value(
                "share of episode time spent thinking (median; exact map)",
                exact_open,
                lambda rs: _median(rs, "think_share", ".1f", 100.0, " %"),
            )
            t.value("decision cost p50 / p99 (medians over episodes; worst episode's p99)", exact_open, cost)
        t.value(
            f"replans per episode (mean; {scope})",
            open_cell,
            lambda rs: (
                f"{statistics.mean(_num(r, 'replans') for r in rs if _num(r, 'replans') is not None):.2f}"
                if any(_num(r, "replans") is not None for r in rs)
                else "none"
            ),
        )
    if grid.latencies and open_families:
        under = grid.latency_under
        for lat in (0.0, *grid.latencies):
            if lat == 0.0 and under not in complications:
                continue
            t.rate(
                f"success, `{under}`, latency {lat:g} s per decision ({first})",
                lambda r, lat=lat: (
                    r["lidar_range"] == 4.0
                    and r["latency"] == lat
                    and r["family"] != "enclosed"
                    and r["map_error"] == under
                    and first_seeds(r)
                ),
                _success,
            )
    t.text("ms to first motion, ms per act() p50 / p99", lambda a: "in timing.md (wall clock)")

    t.section("correctness and completeness")
    if "enclosed" in grid.families and "" in errors:
        lidars = (*(grid.ranges), 4.0)
        for rng in sorted(lidars):
            seeds = f"; {seeds_said(ranged_n)}" if rng != 4.0 else ""

            def enclosed(r, rng=rng):
                return r["family"] == "enclosed" and r["map_error"] == "" and r["lidar_range"] == rng

            t.rate(
                f"correct no_path / declared_unreachable on `enclosed`, lidar {rng:g} m{seeds}",
                lambda r, e=enclosed: e(r) and r["latency"] == 0.0,
                lambda r: r["outcome"] in DECLARED,
            )
            t.rate(
                f"timeouts on `enclosed`, lidar {rng:g} m{seeds}",
                lambda r, e=enclosed: e(r) and r["latency"] == 0.0,
                lambda r: r["outcome"] == Outcome.TIMEOUT,
            )

    def reachable(r) -> bool:
        return r["family"] != "enclosed" and r["optimal_length"] is not None

    conditions = _conditions(grid, every)
    if open_families:
        t.rate(
            f"false no_path / unreachable, every condition ({len(conditions)}; distinct episodes)",
            reachable,
            lambda r: r["outcome"] in DECLARED,
        )
        t.rate(
            "false arrivals: declared at the goal from its own estimate, the true pose outside the 0.1 m "
            f"(every condition, {len(conditions)})",
            reachable,
            lambda r: r["outcome"] == Outcome.FALSE_ARRIVAL,
        )

        bounded = ("bug1", "bug2", "planned")
        if grid.time_limit == "theory":
            t.rate(
                "timeouts past the limit the theory gives (Bug1, Bug2, planned: a broken promise; every "
                "condition, still worlds with exact odometry)",
                lambda r: r["agent"] in bounded and r["time_limit"] is not None,
                lambda r: r["outcome"] == Outcome.TIMEOUT,
            )
        cap = "the fixed limit" if grid.max_time is None else f"the fixed {grid.max_time:g} s"
        t.rate(
            f"timeouts at {cap} ("
            + ("agents without a bound, moving worlds and drift; " if grid.time_limit == "theory" else "")
            + "every condition)",
            lambda r: r["time_limit"] is None,
            lambda r: r["outcome"] == Outcome.TIMEOUT,
        )

        def bound_held(r):
            return r.get(f"{r['agent']}_bound_held") is False

        t.rate(
            f"Bug bound violations (successful Bug1/Bug2 episodes; {scope})",
            lambda r: open_cell(r) and r.get(f"{r['agent']}_bound_held") is not None,
            bound_held,
        )

    t.section("what places it (measured)")
    placed = _placement(every, grid)
    t.text(
        "uses the map (given it at reset: the registry's, by construction)",
        lambda a: _yes(_uses_map(a)),
    )
    t.text(
        f"state kept between decisions (median over episodes; largest) ({scope})",
        lambda a: placed[a]["state"],
    )
    t.rate(
        f"episodes whose committed path reaches beyond the lidar's range ({scope})",
        open_cell,
        lambda r: float(r["look_ahead"] or 0.0) > float(r["lidar_range"]),
    )
    t.text("placed by these numbers (rule below the table)", lambda a: placed[a]["column"])

    t.section("hardware")
    t.text("needs", lambda a: NEEDS.get(a, "-"))

    def sensed(rng: float, rays: int):
        """The hardware row's cells of a lidar (or the bump ring, rays 0): exact map, no added latency,
        the first ``--range-seeds`` seeds, ``enclosed`` apart."""

        def keep(r) -> bool:
            return (
                r["lidar_range"] == rng
                and r["lidar_rays"] == rays
                and r["latency"] == 0.0
                and r["map_error"] == ""
                and r["family"] != "enclosed"
                and int(r["seed"]) - grid.seed < grid.range_seeds
            )

        return keep

    if open_families and "" in errors and grid.ranges:
        for rng in (*grid.ranges, 4.0):
            t.rate(
                f"success, exact map, lidar {rng:g} m ({seeds_said(ranged_n)})",
                sensed(rng, LIDAR_RAYS),
                _success,
            )
    if open_families and "" in errors and grid.rays:
        for n in sorted((*grid.rays, LIDAR_RAYS)):
            t.rate(
                f"success, exact map, lidar of {n} rays, 4 m ({seeds_said(ranged_n)})",
                sensed(4.0, n),
                _success,
            )
    if open_families and "" in errors and grid.bump:
        bumped = sensed(4.0, BUMP)
        t.rate(
            f"success with a bump ring and no lidar (Bug0, Bug1, Bug2; exact map; {seeds_said(ranged_n)})",
            bumped,
            _success,
        )
        t.value(
            f"contact onsets per 100 episodes, bump ring ({seeds_said(ranged_n)})",
            bumped,
            lambda rs: f"{100 * sum(int(r['contacts']) for r in rs) / len(rs):.1f}" if rs else "-",
        )
    for e in complications:
        if e.startswith(("odom", "lidar_noise")):
            t.rate(f"success, exact map + `{e}` ({first})", *complication(e))
    if open_families and "" in errors:
        t.text(
            "CPU per decision, working memory",
            lambda a: "in timing.md (measured on the machine that ran it)",
        )
    lines += t.lines
    lines += ["", PLACEMENT_RULE]

    if open_families and conditions:
        lines += ["", "False no_path / declared_unreachable where the world has a path, by condition:", ""]
        f = Table(every, grid.architectures)
        for label, keep in conditions:
            f.rate(label, lambda r, keep=keep: keep(r) and reachable(r), lambda r: r["outcome"] in DECLARED)
        lines += f.lines

    counts: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for a in grid.agents:
        for r in distinct([r for r in every if r["agent"] == a and open_cell(r)]):
            counts[a][r["outcome"]] += 1
    if counts:
        excluded = ", `enclosed` excluded" if "enclosed" in grid.families else ""
        lines += ["", f"Outcomes, distinct episodes ({scope}{excluded}):", ""]
        for a in grid.agents:
            lines.append(f"- {a}: " + ", ".join(f"{o} {n}" for o, n in sorted(counts[a].items())))
    errs = sum(r["outcome"] == Outcome.ERROR for r in rows)
    if errs:
        lines += [
            "",
            f"{errs} episode{'s' if errs > 1 else ''} ended in an error (no result): left out of every rate.",
        ]
    return "\n".join(lines) + "\n"


REACTIVE_BYTES = 1024
"""An agent whose median state is under this keeps a few numbers: reactive by the measure [B]."""
PLACEMENT_RULE = (
    "Placed by the numbers: an agent whose committed path reaches beyond its lidar in some episode plans "
    "past what it senses: hybrid if it also replans on what it senses (replans in some episode), else "
    f"deliberative; one that does not keeps either a few numbers (median state under {REACTIVE_BYTES} B: "
    "reactive) or modes, hit points and a followed boundary (behavior-based); within a factor 2 of that "
    "threshold it is a borderline case, and says so."
)


def _yes(b: bool) -> str:
    return "yes" if b else "no"


def _placement(every: list[dict], grid: Grid) -> dict[str, dict[str, str]]:
    """Per agent, its state figures and the column its measured numbers put it in (:data:`PLACEMENT_RULE`)."""
    out = {}
    for a in grid.agents:
        rs = distinct(
            [
                r
                for r in every
                if r["agent"] == a and r["map_error"] in grid.errors and r["lidar_rays"] == LIDAR_RAYS
            ]
        )
        sizes = [int(r["state_bytes"]) for r in rs if r.get("state_bytes") is not None]
        if not sizes:
            out[a] = {"state": "-", "column": "-"}
            continue
        med = statistics.median(sizes)
        beyond = any(float(r["look_ahead"] or 0.0) > float(r["lidar_range"]) for r in rs)
        replans = any((r.get("replans") or 0) > 0 for r in rs)
        if beyond:
            column = "hybrid" if replans else "deliberative"
        else:
            column = "reactive" if med < REACTIVE_BYTES else "behavior-based"
            if REACTIVE_BYTES / 2 <= med < 2 * REACTIVE_BYTES:
                column += " (borderline)"
        out[a] = {"state": f"{med / 1024:.1f} KiB; {max(sizes) / 1024:.1f} KiB", "column": column}
    return out


def _conditions(grid: Grid, every: list[dict]) -> list[tuple[str, object]]:
    """Every condition the grid ran, as (label, cell filter): map errors, knowledge levels, complications,
    lidar ranges and latencies."""
    out = []
    ran = {(r["map_error"], r["lidar_range"], r["latency"]) for r in every if r["lidar_rays"] == LIDAR_RAYS}
    for e in dict.fromkeys((*grid.errors, *grid.knowledge, *grid.complications)):
        if (e, 4.0, 0.0) in ran:
            out.append(
                (
                    f"`{e or 'exact map'}`",
                    lambda r, e=e: (
                        r["map_error"] == e
                        and r["lidar_range"] == 4.0
                        and r["lidar_rays"] == LIDAR_RAYS
                        and r["latency"] == 0.0
                    ),
                )
            )
    for rng in grid.ranges:
        out.append(
            (
                f"exact map, lidar {rng:g} m",
                lambda r, rng=rng: r["map_error"] == "" and r["lidar_range"] == rng,
            )
        )
    for n in grid.rays:
        out.append(
            (
                f"exact map, lidar of {n} rays",
                lambda r, n=n: r["map_error"] == "" and r["lidar_rays"] == n,
            )
        )
    if grid.bump:
        out.append(
            ("exact map, bump ring, no lidar", lambda r: r["map_error"] == "" and r["lidar_rays"] == BUMP)
        )
    for lat in grid.latencies:
        out.append(
            (
                f"`{grid.latency_under}`, latency {lat:g} s",
                lambda r, lat=lat: r["map_error"] == grid.latency_under and r["latency"] == lat,
            )
        )
    return out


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
            f"| {a} | {_f(med('first_motion_ms'), '.1f')} | {_f(med('act_p50_ms'))} | "
            f"{_f(med('act_p99_ms'))} | {worst:.2f} | {slowest:.1f} | {_f(med('reset_ms'), '.1f')} |"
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
            f"| {a} | {len(cpu)} | {_f(mid(p50), '.3f')} | {_f(mid(p99), '.3f')} | "
            f"{_f(max(p99) if p99 else None, '.3f')} | {len(peaks)} | {_f(mid(peaks), '.0f')} | "
            f"{_f(max(peaks) if peaks else None, '.0f')} |"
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
                    and r["lidar_range"] == 4.0
                    and r["lidar_rays"] == LIDAR_RAYS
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
