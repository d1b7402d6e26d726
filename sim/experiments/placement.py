"""The placement rule: which architecture's column an agent's measured numbers put it in (its look-ahead
against its lidar, its replans, the state it keeps between decisions), and the conditions the table's
per-condition rows are written for."""

from __future__ import annotations

import statistics

from sim.experiments.cells import BUMP, distinct
from sim.experiments.grid import Grid

REACTIVE_BYTES = 1024
"""An agent whose median state is under this keeps a few numbers: reactive by the measure [B]."""
PLACEMENT_RULE = (
    "Placed by the numbers: an agent whose committed path reaches beyond its lidar in some episode plans "
    "past what it senses: hybrid if it also replans on what it senses (replans in some episode), else "
    f"deliberative; one that does not keeps either a few numbers (median state under {REACTIVE_BYTES} B: "
    "reactive) or modes, hit points and a followed boundary (behavior-based); within a factor 2 of that "
    "threshold it is a borderline case, and says so."
)


def placement(every: list[dict], grid: Grid) -> dict[str, dict[str, str]]:
    """Per agent, its state figures and the column its measured numbers put it in (:data:`PLACEMENT_RULE`)."""
    out = {}
    for a in grid.agents:
        rs = distinct(
            [
                r
                for r in every
                if r["agent"] == a and r["map_error"] in grid.errors and r["lidar_rays"] == grid.lidar_rays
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


def row_conditions(grid: Grid, every: list[dict]) -> list[tuple[str, object]]:
    """Every condition the grid ran, as (label, cell filter): map errors, knowledge levels, complications,
    lidar ranges and latencies."""
    out = []
    rng0, rays0 = grid.lidar_range, grid.lidar_rays
    ran = {(r["map_error"], r["lidar_range"], r["latency"]) for r in every if r["lidar_rays"] == rays0}
    for e in dict.fromkeys((*grid.errors, *grid.knowledge, *grid.complications)):
        if (e, rng0, 0.0) in ran:
            out.append(
                (
                    f"`{e or 'exact map'}`",
                    lambda r, e=e: (
                        r["map_error"] == e
                        and r["lidar_range"] == rng0
                        and r["lidar_rays"] == rays0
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
