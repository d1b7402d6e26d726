"""The grid of ``qfree architectures`` as jobs and cells: one job per distinct episode (an agent that
ignores the map runs one episode per world, which stands for every map error that leaves the world alone),
and per (agent, family, seed, condition, lidar range and rays, latency) cell the episode behind it."""

from __future__ import annotations

from dataclasses import dataclass, replace

from planner.perturb import parse_ops
from sim.agents import REGISTRY
from sim.agents.base import split_localised
from sim.constants import LIDAR_RAYS, Outcome
from sim.episode.config import EpisodeConfig
from sim.experiments.grid import Grid
from sim.experiments.rows import Job, drawn, job

CELL_FIELDS = ["episode", "family", "seed", "agent", "condition", "lidar_range", "lidar_rays", "latency"]
"""``cells.csv``'s columns: which episode stands for which (condition, lidar range and rays, latency) of an
agent."""


BY = "qfree architectures"

BUMP = 0
"""``lidar_rays`` of an episode whose robot has no lidar, only a bump ring (``sensor="bump"``)."""


def uses_map(agent: str) -> bool:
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
    standard = (grid.lidar_range, grid.lidar_rays)
    for family in grid.families:
        for k, (i, scene) in enumerate(drawn(family, grid.episodes, grid.seed, grid.robot, BY)):
            scene_seed = grid.seed + i
            # enclosed: scored on correctness only
            first = k < grid.complication_seeds and family != "enclosed"
            extra = [c for c in grid.complications if c not in grid.errors] if first else []
            runs = [(e, 0.0) for e in (*grid.errors, *knowledge, *extra)]
            if first:
                runs += [(grid.latency_under, lat) for lat in grid.latencies]
            for error, latency in runs:
                ops = parse_ops(error) if error else ()
                # a blocker or a moving disc changes the world, noise every agent's episode: not shared
                world_changes = any(o.name in ("blocker", "dynamic") or o.is_noise for o in ops)
                for agent in grid.agents:
                    short = error == "" and latency == 0.0 and k < grid.range_seeds
                    sensors = [standard]
                    if short:
                        sensors += [(r, grid.lidar_rays) for r in grid.ranges]
                        if family != "enclosed":
                            sensors += [(grid.lidar_range, n) for n in grid.rays]
                            if grid.bump and REGISTRY[agent].touch:
                                sensors.append((grid.lidar_range, BUMP))
                    for lidar, rays in sensors:
                        shared = uses_map(agent) or world_changes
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
                                robot=grid.robot,
                            )
                            j = replace(
                                j,
                                config=replace(
                                    j.config,
                                    lidar_range=lidar,
                                    lidar_rays=grid.lidar_rays if rays == BUMP else rays,
                                    sensor="bump" if rays == BUMP else "lidar",
                                    think=grid.think,
                                    latency=latency,
                                    time_limit=grid.time_limit,
                                ),
                            )
                            # the hardware row's memory: traced on its standard sensor's episodes
                            traced = (
                                k < grid.range_seeds
                                and (lidar, rays, latency) == (*standard, 0.0)
                                and family != "enclosed"
                                and key[-1] == ""  # the exact map's world
                            )
                            distinct[key] = len(jobs)
                            jobs.append(replace(j, trace_memory=traced))
                        cells.append(
                            Cell(distinct[key], family, scene_seed, agent, error, lidar, latency, rays)
                        )
    return jobs, cells


def cell_of(j: Job) -> dict:
    return {
        "lidar_range": j.config.lidar_range,
        "lidar_rays": BUMP if j.config.sensor == "bump" else j.config.lidar_rays,
        "latency": j.config.latency,
    }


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
