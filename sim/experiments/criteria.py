"""``criteria.md``: the Criteria For Selection table of one grid, rendered from its episodes' rows and cells.

Every rate is k/n (p %) [Wilson 95 %] with n the distinct episodes behind it
(:func:`sim.experiments.cells.distinct`)."""

from __future__ import annotations

import math
import statistics
from collections import defaultdict

from sim.constants import Outcome
from sim.episode.budget import BASE_S, CAP_S, SLACK
from sim.episode.think import rates_said
from sim.experiments.cells import distinct, expand
from sim.experiments.criteria_rows import ROWS, Group, Rate, Scope, Section, Text, declared, scope_said
from sim.experiments.grid import (
    ARCHITECTURES,
    Grid,
    knowledge_levels,
    seeds_said,
)
from sim.experiments.placement import PLACEMENT_RULE
from sim.experiments.stats import wilson


def _rate(k: int, n: int) -> str:
    """k/n (p %) [Wilson 95 %]."""
    if n == 0:
        return "-"
    lo, hi = wilson(k, n)
    return f"{k}/{n} ({100 * k / n:.0f} %) [{100 * lo:.0f}, {100 * hi:.0f}]"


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
    if grid.robot != "disc":
        from sim.world.spec import robot_spec

        spec = robot_spec(grid.robot)
        lidar = spec.lidar
        said.append(
            f"Robot: {spec.name} (its footprint, limits and lidar: {lidar.beams} beams over "
            f"{math.degrees(lidar.fov):g} degrees to {lidar.range_max:g} m, the standard sensor); each "
            "family's scenes are the first it fits with the margin at start and goal (`seed` in "
            "`episodes.csv` is the scene's own)."
        )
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
            f"Lidar ranges {listed} (besides {grid.lidar_range:g} m) run with the exact map on "
            f"{seeds_said(grid.range_seeds)}."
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
            f"Lidars of {listed} rays (besides {grid.lidar_rays}; {grid.lidar_range:g} m) run with the exact "
            "map on the same seeds" + (" but `enclosed`." if "enclosed" in grid.families else ".")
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
        f"the median of its agents'. Rows that name no map error: {scope_said(grid)}."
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


def render(t: Table, s: Scope, rows=ROWS) -> None:
    """Write the declared ``rows`` (:data:`sim.experiments.criteria_rows.ROWS`) of the grid ``s`` into the
    table ``t``: each row whose ``when`` holds, once per item of its ``over``."""
    words = s.words()
    for row in rows:
        if not row.when(s):
            continue
        for item in row.over(s):
            for inner in row.rows if isinstance(row, Group) else (row,):
                if inner is not row and not inner.when(s, **item):
                    continue
                _one(t, s, inner, words | item, item)


def _one(t: Table, s: Scope, row, words: dict, item: dict) -> None:
    if isinstance(row, Section):
        t.section(row.name)
        return
    label = row.label.format(**words)
    if isinstance(row, Text):
        t.text(label, lambda a: row.say(s, a))
    elif isinstance(row, Rate):
        t.rate(label, lambda r: row.keep(s, r, **item), row.hit)
    else:
        t.value(label, lambda r: row.keep(s, r, **item), row.measure)


def criteria(rows: list[dict], cells, grid: Grid) -> str:
    """``criteria.md`` of a grid's distinct episodes ``rows`` and its ``cells``: the sentences said of the
    grid, the declared table (:data:`sim.experiments.criteria_rows.ROWS`), the placement rule, the false
    declarations by condition and the outcomes."""
    every = expand(rows, cells)
    s = Scope(grid, every)
    t = Table(every, grid.architectures)
    render(t, s)
    lines = [
        "# Criteria For Selection, measured",
        "",
        " ".join(_header(grid)),
        "",
        *t.lines,
        "",
        PLACEMENT_RULE,
    ]
    if s.open_families and s.conditions:
        lines += ["", "False no_path / declared_unreachable where the world has a path, by condition:", ""]
        f = Table(every, grid.architectures)
        for label, keep in s.conditions:
            f.rate(label, lambda r, keep=keep: keep(r) and s.reachable(r), declared)
        lines += f.lines
    counts: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for a in grid.agents:
        for r in distinct([r for r in every if r["agent"] == a and s.open_cell(r)]):
            counts[a][r["outcome"]] += 1
    if counts:
        excluded = ", `enclosed` excluded" if "enclosed" in grid.families else ""
        lines += ["", f"Outcomes, distinct episodes ({scope_said(grid)}{excluded}):", ""]
        for a in grid.agents:
            lines.append(f"- {a}: " + ", ".join(f"{o} {n}" for o, n in sorted(counts[a].items())))
    errs = sum(r["outcome"] == Outcome.ERROR for r in rows)
    if errs:
        lines += [
            "",
            f"{errs} episode{'s' if errs > 1 else ''} ended in an error (no result): left out of every rate.",
        ]
    return "\n".join(lines) + "\n"
