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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim.experiments.cells import CELL_FIELDS, Cell, cell_of, expand, grid_jobs
from sim.experiments.criteria import criteria
from sim.experiments.engines import Failure, csv_line
from sim.experiments.grid import (
    Grid,
    knowledge_levels,
)
from sim.experiments.knowledge import knowledge_chart
from sim.experiments.rows import FIELDS, INT_FIELDS, Job, episode, error_row, parse_row, row_of
from sim.experiments.runner import Log, run_logged, write_state
from sim.experiments.timing import TIMING_FIELDS, timing_table
from sim.output.files import OutputSet, output_path, prepare_dir
from sim.output.provenance import identity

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

COMMAND = "qfree architectures"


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
    row = row_of(j, r) | cell_of(j)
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
    # the timing log first: an episode whose row is logged has its timing
    timing_log = Log(output_path(out, "timing", ".csv"), TIMING_FIELDS, ("episode",))
    log = Log(output_path(out, "episodes", ".csv"), FIELDS_ALL, ("episode",))

    def record(k: int, result) -> list[str]:
        if isinstance(result, Failure):
            row, timing = error_row(jobs[k], result.error) | cell_of(jobs[k]), {}
        else:
            row, timing, _ = result
        row["episode"] = k
        timing = timing | {"episode": k, "agent": row["agent"], "outcome": row["outcome"]}
        return [csv_line(timing, TIMING_FIELDS), csv_line(row, FIELDS_ALL)]

    ran = run_logged(
        out,
        state,
        "grid",
        [timing_log, log],
        jobs,
        {(str(k),): k for k in range(len(jobs))},
        _run,
        record,
        workers=workers,
        cluster=cluster,
        command=COMMAND,
        resume=resume,
        stale=[output_path(out, n, x) for n, x in _outputs_made_at_the_end()],
    )
    text = ran.text(1)
    rows = [_typed(r) for r in csv.DictReader(io.StringIO(text, newline=""))]
    timing_text = ran.text(0)
    timings = list(csv.DictReader(io.StringIO(timing_text, newline="")))
    cells_text = io.StringIO(newline="")
    w = csv.writer(cells_text)
    w.writerow(CELL_FIELDS)
    for c in cells:
        w.writerow([c.episode, c.family, c.seed, c.agent, c.condition, c.lidar, c.rays, c.latency])
    table = criteria(rows, cells, grid)
    timing_md = timing_table(timings, ran.wall_s, ran.ran, len(jobs), ran.engine, grid.backend, grid.agents)
    chart = output_path(out, "knowledge", ".png")
    with OutputSet(out) as files:
        files.temp(log.path).write_text(text, newline="")
        files.temp(timing_log.path).write_text(timing_text, newline="")
        files.temp(output_path(out, "cells", ".csv")).write_text(cells_text.getvalue(), newline="")
        if len(knowledge_levels(grid)) >= 2:
            knowledge_chart(expand(rows, cells), grid, files.temp(chart))
        files.temp(output_path(out, "timing", ".md")).write_text(timing_md)
        files.temp(output_path(out, "criteria", ".md")).write_text(table)
        write_state(files, out, state, complete=True)
        files.commit(replaces=[chart])  # a grid without a knowledge curve leaves no old chart behind
    return Criteria(
        table=table,
        rows=tuple(rows),
        cells=tuple(cells),
        ran=ran.ran,
        wall_s=ran.wall_s,
        engine=repr(ran.engine),
        timing=timing_md,
    )


def _outputs_made_at_the_end() -> list[tuple[str, str]]:
    """The files only a finished grid writes: an earlier grid's are removed when this one starts."""
    return [("cells", ".csv"), ("criteria", ".md"), ("timing", ".md"), ("knowledge", ".png")]


INTS = INT_FIELDS | {"episode", "decisions", "state_bytes", "lidar_rays"}
"""The whole-number columns of ``episodes.csv``."""


def _typed(values: dict[str, str]) -> dict:
    """A row of episodes.csv with its types (empty cells None)."""
    return parse_row(values, INTS)
