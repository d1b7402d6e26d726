"""The Criteria For Selection table's rows, declared: :data:`ROWS` is the whole table's definition.

Each row is one declaration: its kind (a :class:`Section` heading, a :class:`Rate` k/n per agent with its
architecture columns, a :class:`Value` of one figure per agent, a :class:`Text` per agent), its label (a
format string over the grid's words, :meth:`Scope.words`, and the row's own item), which cells it counts
(``keep``: a test of a cell row, given the :class:`Scope` and the item) and what it measures (``hit``: which
of those episodes count; ``measure``: the figure of an agent's episodes; ``say``: the text of an agent). A
row appears when its ``when`` holds for the grid, once per item of its ``over`` (a :class:`Group` repeats
several rows per item, in order). :func:`sim.experiments.criteria.criteria` renders them with
:class:`sim.experiments.criteria.Table`; adding a row is adding one entry here.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from sim.constants import DECLARED, Outcome
from sim.episode.budget import BOUNDED
from sim.experiments.cells import BUMP, uses_map
from sim.experiments.grid import Grid, seeds_said
from sim.experiments.placement import placement, row_conditions
from sim.experiments.stats import figure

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
"""What each agent needs, as the hardware row says it."""


def scope_said(grid: Grid) -> str:
    """What the rows without a map error in their label pool."""
    if len(grid.errors) == 1:
        return f"map `{grid.errors[0]}`" if grid.errors[0] else "exact map"
    return f"pooled over the {len(grid.errors)} map errors"


@dataclass
class Scope:
    """One grid's cells and the selections its rows are made of."""

    grid: Grid
    every: list[dict]
    """The cell rows (:func:`sim.experiments.cells.expand`)."""
    conditions: list = field(default_factory=list)
    placed: dict = field(default_factory=dict)

    rank: dict = field(default_factory=dict)
    """(family, seed) -> the scene's place among its family's scenes (0 first): the first
    ``complication_seeds`` and ``range_seeds`` of them run the complications and the hardware row (with a
    robot profile a family's scenes are the draws it fits, not every seed)."""

    def __post_init__(self) -> None:
        seeds: dict[str, set[int]] = {}
        for r in self.every:
            seeds.setdefault(r["family"], set()).add(int(r["seed"]))
        self.rank = {(f, s): k for f, held in seeds.items() for k, s in enumerate(sorted(held))}
        self.conditions = row_conditions(self.grid, self.every)
        self.placed = placement(self.every, self.grid)

    @property
    def open_families(self) -> list[str]:
        return [f for f in self.grid.families if f != "enclosed"]

    @property
    def complications(self) -> tuple[str, ...]:
        return self.grid.complications if self.open_families else ()

    @property
    def exact(self) -> bool:
        """The grid runs the exact map."""
        return "" in self.grid.errors

    def words(self) -> dict[str, Any]:
        """What a label may name: ``scope``, ``first`` and ``ranged`` (the seeds those rows run on),
        ``families``, ``conditions``, ``cap``, ``standard_range`` (the standard sensor's range)."""
        n = len(self.open_families)
        g = self.grid
        return {
            "scope": scope_said(g),
            "first": seeds_said(g.complication_seeds),
            "ranged": seeds_said(g.range_seeds),
            "families": f"{n} famil{'ies' if n > 1 else 'y'}",
            "conditions": len(self.conditions),
            "cap": "the fixed limit" if g.max_time is None else f"the fixed {g.max_time:g} s",
            "standard_range": f"{g.lidar_range:g} m",
        }

    # the cells rows count
    def base(self, r) -> bool:
        """A cell of the standard sensor (qfree's 4 m lidar of 72 rays, or the robot's) with no added
        latency."""
        g = self.grid
        return r["lidar_range"] == g.lidar_range and r["lidar_rays"] == g.lidar_rays and r["latency"] == 0.0

    def open_cell(self, r) -> bool:
        """A base cell of the table's map errors, ``enclosed`` apart."""
        return self.base(r) and r["family"] != "enclosed" and r["map_error"] in self.grid.errors

    def first_seeds(self, r) -> bool:
        return self.rank[r["family"], int(r["seed"])] < self.grid.complication_seeds

    def exact_open(self, r) -> bool:
        return self.base(r) and r["family"] != "enclosed" and r["map_error"] == ""

    def complicated(self, r, e: str) -> bool:
        """A base cell of the complication (or map error) ``e`` on the first seeds, ``enclosed`` apart."""
        return self.base(r) and r["family"] != "enclosed" and r["map_error"] == e and self.first_seeds(r)

    def enclosed(self, r, rng: float) -> bool:
        return (
            r["family"] == "enclosed"
            and r["map_error"] == ""
            and r["lidar_range"] == rng
            and r["latency"] == 0.0
        )

    def reachable(self, r) -> bool:
        return r["family"] != "enclosed" and r["optimal_length"] is not None

    def sensed(self, r, rng: float, rays: int) -> bool:
        """The hardware row's cells of a lidar (or the bump ring, rays 0): exact map, no added latency, the
        first ``--range-seeds`` seeds, ``enclosed`` apart."""
        return (
            r["lidar_range"] == rng
            and r["lidar_rays"] == rays
            and r["latency"] == 0.0
            and r["map_error"] == ""
            and r["family"] != "enclosed"
            and self.rank[r["family"], int(r["seed"])] < self.grid.range_seeds
        )


def _always(s: Scope, **item) -> bool:
    return True


def _once(s: Scope) -> Iterable[dict]:
    return ({},)


@dataclass(frozen=True)
class Section:
    name: str
    when: Callable[[Scope], bool] = _always
    over: Callable[[Scope], Iterable[dict]] = _once


@dataclass(frozen=True)
class Rate:
    label: str
    keep: Callable[..., bool]
    hit: Callable[[dict], bool]
    when: Callable[[Scope], bool] = _always
    over: Callable[[Scope], Iterable[dict]] = _once


@dataclass(frozen=True)
class Value:
    label: str
    keep: Callable[..., bool]
    measure: Callable[[list[dict]], str]
    when: Callable[[Scope], bool] = _always
    over: Callable[[Scope], Iterable[dict]] = _once


@dataclass(frozen=True)
class Text:
    label: str
    say: Callable[[Scope, str], str]
    when: Callable[[Scope], bool] = _always
    over: Callable[[Scope], Iterable[dict]] = _once


@dataclass(frozen=True)
class Group:
    """Several rows repeated, in order, for each item of ``over``."""

    rows: tuple
    when: Callable[[Scope], bool] = _always
    over: Callable[[Scope], Iterable[dict]] = _once


# ---- what rows measure


def success(r) -> bool:
    return r["outcome"] == Outcome.SUCCESS


def success_clean(r) -> bool:
    return success(r) and int(r["contacts"]) == 0


def declared(r) -> bool:
    return r["outcome"] in DECLARED


def timed_out(r) -> bool:
    return r["outcome"] == Outcome.TIMEOUT


def _num(r, key):
    v = r.get(key)
    return None if v in (None, "") else float(v)


def median_of(key, fmt=".2f", scale=1.0, unit="") -> Callable[[list[dict]], str]:
    def measure(rs) -> str:
        v = [_num(r, key) for r in rs if _num(r, key) is not None]
        return f"{scale * statistics.median(v):{fmt}}{unit}" if v else "-"

    return measure


def spl(rs) -> str:
    ratios = [_num(r, "path_ratio") for r in rs if _num(r, "path_ratio") is not None]
    med = statistics.median(ratios) if ratios else None
    if not rs:
        return "-"
    return f"SPL {statistics.mean(float(r['spl']) for r in rs):.2f}, path/L* {figure(med)}"


def contacts(rs) -> str:
    return f"{100 * sum(int(r['contacts']) for r in rs) / len(rs):.1f}" if rs else "-"


def near(rs) -> str:
    total = sum(float(r["sim_time"]) for r in rs)
    return f"{100 * sum(float(r['near_time']) for r in rs) / total:.1f} %" if total else "-"


def per_second(rs) -> str:
    v = [int(r["decisions"]) / float(r["sim_time"]) for r in rs if r["decisions"] and r["sim_time"]]
    return f"{statistics.median(v):.1f}" if v else "-"


def cost(rs) -> str:
    p50 = [_num(r, "think_p50") for r in rs if _num(r, "think_p50") is not None]
    p99 = [_num(r, "think_p99") for r in rs if _num(r, "think_p99") is not None]
    if not p50:
        return "-"
    return (
        f"{1000 * statistics.median(p50):.2f} / {1000 * statistics.median(p99):.2f} ms "
        f"(worst {1000 * max(p99):.1f})"
    )


def replans(rs) -> str:
    if not any(_num(r, "replans") is not None for r in rs):
        return "none"
    return f"{statistics.mean(_num(r, 'replans') for r in rs if _num(r, 'replans') is not None):.2f}"


def _yes(b: bool) -> str:
    return "yes" if b else "no"


# ---- which grids have which rows, over what


def _open(s: Scope) -> bool:
    return bool(s.open_families)


def _open_exact(s: Scope) -> bool:
    return bool(s.open_families) and s.exact


def _families(s: Scope) -> Iterable[dict]:
    return [{"fam": f} for f in s.open_families] if s.exact and len(s.open_families) > 1 else []


def _sensor_complications(s: Scope) -> Iterable[dict]:
    """The complications the hardware rows hold: odometry drift and lidar noise."""
    return [{"e": e} for e in s.complications if e.startswith(("odom", "lidar_noise"))]


def _latencies(s: Scope) -> Iterable[dict]:
    if not (s.grid.latencies and s.open_families):
        return []
    under = s.grid.latency_under
    return [
        {"lat": lat, "under": under}
        for lat in (0.0, *s.grid.latencies)
        if not (lat == 0.0 and under not in s.complications)
    ]


def _enclosed_ranges(s: Scope) -> Iterable[dict]:
    if not ("enclosed" in s.grid.families and s.exact):
        return []
    return [
        {"rng": rng, "seeds": f"; {seeds_said(s.grid.range_seeds)}" if rng != s.grid.lidar_range else ""}
        for rng in sorted((*s.grid.ranges, s.grid.lidar_range))
    ]


def _ranges(s: Scope) -> Iterable[dict]:
    ok = s.open_families and s.exact and s.grid.ranges
    return [{"rng": rng} for rng in (*s.grid.ranges, s.grid.lidar_range)] if ok else []


def _rays(s: Scope) -> Iterable[dict]:
    ok = s.open_families and s.exact and s.grid.rays
    return [{"n": n} for n in sorted((*s.grid.rays, s.grid.lidar_rays))] if ok else []


def _bump(s: Scope) -> bool:
    return bool(s.open_families) and s.exact and s.grid.bump


def _bound_known(r) -> bool:
    return r.get(f"{r['agent']}_bound_held") is not None


ROWS: tuple = (
    Section("task and environment"),
    Rate(
        "success, pooled ({families}; {scope})",
        lambda s, r: s.open_cell(r),
        success,
        when=lambda s: bool(s.open_families) and (len(s.grid.errors) > 1 or len(s.open_families) > 1),
    ),
    Rate(
        "success, `{fam}`, exact map",
        lambda s, r, fam: s.base(r) and r["family"] == fam and r["map_error"] == "",
        success,
        when=_open,
        over=_families,
    ),
    Rate(
        "success, map: {e_said}",
        lambda s, r, e, **_: s.open_cell(r) and r["map_error"] == e,
        success,
        when=_open,
        over=lambda s: [{"e": e, "e_said": e or "exact"} for e in s.grid.errors],
    ),
    Value("SPL, median path/L* ({scope})", lambda s, r: s.open_cell(r), spl, when=_open),
    Value("contact onsets per 100 episodes ({scope})", lambda s, r: s.open_cell(r), contacts, when=_open),
    Value("time within 0.1 m of an obstacle ({scope})", lambda s, r: s.open_cell(r), near, when=_open),
    Rate(
        "success, exact map ({first})",
        lambda s, r: s.complicated(r, ""),
        success,
        when=lambda s: bool(s.complications) and s.exact,
    ),
    Group(
        (
            Rate(
                "success, exact map + `{e}` ({first})",
                lambda s, r, e: s.complicated(r, e),
                success,
                when=lambda s, e: not e.startswith(("odom", "lidar_noise")),
            ),
            Rate(
                "success with 0 contacts, `{e}` ({first})",
                lambda s, r, e: s.complicated(r, e),
                success_clean,
                when=lambda s, e: e.startswith("dynamic"),
            ),
        ),
        over=lambda s: [{"e": e} for e in s.complications],
    ),
    Section("run-time constraints"),
    Value(
        "time to first motion (simulated, median; exact map)",
        lambda s, r: s.exact_open(r),
        median_of("first_motion", ".3f", unit=" s"),
        when=_open_exact,
    ),
    Value(
        "decisions per simulated second (median; exact map)",
        lambda s, r: s.exact_open(r),
        per_second,
        when=lambda s: _open_exact(s) and s.grid.think != "none",
    ),
    Value(
        "share of episode time spent thinking (median; exact map)",
        lambda s, r: s.exact_open(r),
        median_of("think_share", ".1f", 100.0, " %"),
        when=lambda s: _open_exact(s) and s.grid.think != "none",
    ),
    Value(
        "decision cost p50 / p99 (medians over episodes; worst episode's p99)",
        lambda s, r: s.exact_open(r),
        cost,
        when=lambda s: _open_exact(s) and s.grid.think != "none",
    ),
    Value("replans per episode (mean; {scope})", lambda s, r: s.open_cell(r), replans, when=_open_exact),
    Rate(
        "success, `{under}`, latency {lat:g} s per decision ({first})",
        lambda s, r, lat, under: (
            r["lidar_range"] == s.grid.lidar_range
            and r["latency"] == lat
            and r["family"] != "enclosed"
            and r["map_error"] == under
            and s.first_seeds(r)
        ),
        success,
        over=_latencies,
    ),
    Text("ms to first motion, ms per act() p50 / p99", lambda s, a: "in timing.md (wall clock)"),
    Section("correctness and completeness"),
    Group(
        (
            Rate(
                "correct no_path / declared_unreachable on `enclosed`, lidar {rng:g} m{seeds}",
                lambda s, r, rng, seeds: s.enclosed(r, rng),
                declared,
            ),
            Rate(
                "timeouts on `enclosed`, lidar {rng:g} m{seeds}",
                lambda s, r, rng, seeds: s.enclosed(r, rng),
                timed_out,
            ),
        ),
        over=_enclosed_ranges,
    ),
    Rate(
        "false no_path / unreachable, every condition ({conditions}; distinct episodes)",
        lambda s, r: s.reachable(r),
        declared,
        when=_open,
    ),
    Rate(
        "false arrivals: declared at the goal from its own estimate, the true pose outside the 0.1 m "
        "(every condition, {conditions})",
        lambda s, r: s.reachable(r),
        lambda r: r["outcome"] == Outcome.FALSE_ARRIVAL,
        when=_open,
    ),
    Rate(
        "timeouts past the limit the theory gives (Bug1, Bug2, planned: a broken promise; every "
        "condition, still worlds with exact odometry)",
        lambda s, r: r["agent"] in BOUNDED and r["time_limit"] is not None,
        timed_out,
        when=lambda s: bool(s.open_families) and s.grid.time_limit == "theory",
    ),
    Rate(
        "timeouts at {cap} (agents without a bound, moving worlds and drift; every condition)",
        lambda s, r: r["time_limit"] is None,
        timed_out,
        when=lambda s: bool(s.open_families) and s.grid.time_limit == "theory",
    ),
    Rate(
        "timeouts at {cap} (every condition)",
        lambda s, r: r["time_limit"] is None,
        timed_out,
        when=lambda s: bool(s.open_families) and s.grid.time_limit != "theory",
    ),
    Rate(
        "Bug bound violations (successful Bug1/Bug2 episodes; {scope})",
        lambda s, r: s.open_cell(r) and _bound_known(r),
        lambda r: r.get(f"{r['agent']}_bound_held") is False,
        when=_open,
    ),
    Section("what places it (measured)"),
    Text("uses the map (given it at reset: the registry's, by construction)", lambda s, a: _yes(uses_map(a))),
    Text(
        "state kept between decisions (median over episodes; largest) ({scope})",
        lambda s, a: s.placed[a]["state"],
    ),
    Rate(
        "episodes whose committed path reaches beyond the lidar's range ({scope})",
        lambda s, r: s.open_cell(r),
        lambda r: float(r["look_ahead"] or 0.0) > float(r["lidar_range"]),
    ),
    Text("placed by these numbers (rule below the table)", lambda s, a: s.placed[a]["column"]),
    Section("hardware"),
    Text("needs", lambda s, a: NEEDS.get(a, "-")),
    Rate(
        "success, exact map, lidar {rng:g} m ({ranged})",
        lambda s, r, rng: s.sensed(r, rng, s.grid.lidar_rays),
        success,
        over=_ranges,
    ),
    Rate(
        "success, exact map, lidar of {n} rays, {standard_range} ({ranged})",
        lambda s, r, n: s.sensed(r, s.grid.lidar_range, n),
        success,
        over=_rays,
    ),
    Rate(
        "success with a bump ring and no lidar (Bug0, Bug1, Bug2; exact map; {ranged})",
        lambda s, r: s.sensed(r, s.grid.lidar_range, BUMP),
        success,
        when=_bump,
    ),
    Value(
        "contact onsets per 100 episodes, bump ring ({ranged})",
        lambda s, r: s.sensed(r, s.grid.lidar_range, BUMP),
        contacts,
        when=_bump,
    ),
    Rate(
        "success, exact map + `{e}` ({first})",
        lambda s, r, e: s.complicated(r, e),
        success,
        over=_sensor_complications,
    ),
    Text(
        "CPU per decision, working memory",
        lambda s, a: "in timing.md (measured on the machine that ran it)",
        when=_open_exact,
    ),
)
"""The main table of ``criteria.md``, row by row."""
