"""``criteria.md``: the Criteria For Selection table of one grid, rendered from its episodes' rows and cells.

Every rate is k/n (p %) [Wilson 95 %] with n the distinct episodes behind it
(:func:`sim.experiments.cells.distinct`)."""

from __future__ import annotations

import statistics
from collections import defaultdict

from sim.constants import DECLARED, LIDAR_RANGE, LIDAR_RAYS, Outcome
from sim.episode.budget import BASE_S, CAP_S, SLACK
from sim.episode.think import rates_said
from sim.experiments.cells import BUMP, distinct, expand, uses_map
from sim.experiments.grid import (
    ARCHITECTURES,
    Grid,
    knowledge_levels,
    seeds_said,
)
from sim.experiments.placement import PLACEMENT_RULE, placement, row_conditions
from sim.experiments.stats import figure, wilson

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


def _rate(k: int, n: int) -> str:
    """k/n (p %) [Wilson 95 %]."""
    if n == 0:
        return "-"
    lo, hi = wilson(k, n)
    return f"{k}/{n} ({100 * k / n:.0f} %) [{100 * lo:.0f}, {100 * hi:.0f}]"


def _yes(b: bool) -> str:
    return "yes" if b else "no"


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
        return r["lidar_range"] == LIDAR_RANGE and r["lidar_rays"] == LIDAR_RAYS and r["latency"] == 0.0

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
            return (
                f"SPL {statistics.mean(float(r['spl']) for r in rs):.2f}, path/L* {figure(med)}"
                if rs
                else "-"
            )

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
                    r["lidar_range"] == LIDAR_RANGE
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
        lidars = (*(grid.ranges), LIDAR_RANGE)
        for rng in sorted(lidars):
            seeds = f"; {seeds_said(ranged_n)}" if rng != LIDAR_RANGE else ""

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

    conditions = row_conditions(grid, every)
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
    placed = placement(every, grid)
    t.text(
        "uses the map (given it at reset: the registry's, by construction)",
        lambda a: _yes(uses_map(a)),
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
        for rng in (*grid.ranges, LIDAR_RANGE):
            t.rate(
                f"success, exact map, lidar {rng:g} m ({seeds_said(ranged_n)})",
                sensed(rng, LIDAR_RAYS),
                _success,
            )
    if open_families and "" in errors and grid.rays:
        for n in sorted((*grid.rays, LIDAR_RAYS)):
            t.rate(
                f"success, exact map, lidar of {n} rays, 4 m ({seeds_said(ranged_n)})",
                sensed(LIDAR_RANGE, n),
                _success,
            )
    if open_families and "" in errors and grid.bump:
        bumped = sensed(LIDAR_RANGE, BUMP)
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
