"""The Criteria table's numbers are what its files say: every k/n of criteria.md is recomputed here from
episodes.csv and cells.csv (n the distinct episodes behind the cell, by an implementation of its own); the
grid runs on the sweep engines, and an interrupted run resumed gives the uninterrupted run's files, byte for
byte."""

from __future__ import annotations

import csv
import io
import math
import re
import shutil

import pytest

from planner.errors import UsageError
from sim.cli import main
from sim.experiments.grid import AGENT_ORDER, Grid
from tests.helpers import interrupt, run_cli, wait_rows

GRID = ["architectures", "--families", "u-trap,convex-sparse,enclosed", "--episodes", "1", "--max-time", "30"]
GRID += ["--errors", "none;no_map;blocker:1", "--knowledge", "none", "--ranges", "2", "--rays", "8"]
GRID += ["--complications", "dynamic:3,0.3;odom:0.05", "--latencies", "0.5", "--backend", "kinematic"]
"""A small grid with every kind of cell: shared map errors, a blocker, a complication, a short lidar, a lidar
of few rays, a latency and the enclosed family."""


shares_grid = pytest.mark.xdist_group("criteria-grid")
"""On the tests that read the module's grid: one pytest-xdist worker runs them, so the fixture is built once
(the module's other tests, which run grids of their own, go to any worker)."""


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    out = tmp_path_factory.mktemp("grid")
    assert main([*GRID, "--workers", "2", "--out", str(out)]) == 0
    return out


def read(path):
    return list(csv.DictReader(io.StringIO(path.read_text())))


def table_rows(text: str) -> dict[str, list[str]]:
    """criteria.md's table rows by label (the first table's; the by-condition table's prefixed 'false: ')."""
    out: dict[str, list[str]] = {}
    prefix = ""
    for line in text.splitlines():
        if line.startswith("False no_path"):
            prefix = "false: "
        if line.startswith("| ") and not line.startswith("| criterion"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            out[prefix + cells[0]] = cells[1:]
    return out


def behind(cells, rows, agent, keep) -> list[dict]:
    """The distinct episodes (not errors) behind an agent's cells that ``keep`` accepts."""
    ids = {int(c["episode"]) for c in cells if c["agent"] == agent and keep(c)}
    return [rows[i] for i in sorted(ids) if rows[i]["outcome"] != "error"]


@shares_grid
def test_every_rate_counts_the_distinct_episodes_behind_it(grid):
    rows = {int(r["episode"]): r for r in read(grid / "episodes.csv")}
    cells = read(grid / "cells.csv")
    table = table_rows((grid / "criteria.md").read_text())
    base = lambda c: c["lidar_range"] == "4.0" and c["lidar_rays"] == "72" and c["latency"] == "0.0"  # noqa: E731
    opened = lambda c: base(c) and c["family"] != "enclosed"  # noqa: E731
    first = lambda c: int(c["seed"]) < 1  # noqa: E731
    reach = lambda r: r["optimal_length"] != ""  # noqa: E731
    ok = lambda r: r["outcome"] == "success"  # noqa: E731
    declared = lambda r: r["outcome"] in ("no_path", "declared_unreachable")  # noqa: E731
    errors = ("", "no_map", "blocker:1")
    expect = {
        "success, pooled (2 families; pooled over the 3 map errors)": (
            lambda c: opened(c) and c["condition"] in errors,
            ok,
        ),
        "success, `u-trap`, exact map": (
            lambda c: base(c) and c["family"] == "u-trap" and c["condition"] == "",
            ok,
        ),
        "success, `convex-sparse`, exact map": (
            lambda c: base(c) and c["family"] == "convex-sparse" and c["condition"] == "",
            ok,
        ),
        "success, map: no_map": (lambda c: opened(c) and c["condition"] == "no_map", ok),
        "success, map: blocker:1": (lambda c: opened(c) and c["condition"] == "blocker:1", ok),
        "success, exact map + `dynamic:3,0.3` (the first seed)": (
            lambda c: opened(c) and c["condition"] == "dynamic:3,0.3" and first(c),
            ok,
        ),
        "success, `dynamic:3,0.3`, latency 0.5 s per decision (the first seed)": (
            lambda c: c["latency"] == "0.5" and c["condition"] == "dynamic:3,0.3",
            ok,
        ),
        "correct no_path / declared_unreachable on `enclosed`, lidar 2 m; the first seed": (
            lambda c: c["family"] == "enclosed" and c["lidar_range"] == "2.0" and c["condition"] == "",
            declared,
        ),
        "correct no_path / declared_unreachable on `enclosed`, lidar 4 m": (
            lambda c: c["family"] == "enclosed" and base(c) and c["condition"] == "",
            declared,
        ),
        "success, exact map, lidar 2 m (the first seed)": (
            lambda c: c["family"] != "enclosed" and c["lidar_range"] == "2.0",
            ok,
        ),
        "success, exact map, lidar 4 m (the first seed)": (
            lambda c: opened(c) and c["condition"] == "" and first(c),
            ok,
        ),
        "success, exact map, lidar of 8 rays, 4 m (the first seed)": (
            lambda c: c["family"] != "enclosed" and c["lidar_rays"] == "8",
            ok,
        ),
        "success, exact map, lidar of 72 rays, 4 m (the first seed)": (
            lambda c: opened(c) and c["condition"] == "" and first(c),
            ok,
        ),
        "false: exact map, lidar of 8 rays": (lambda c: c["lidar_rays"] == "8", declared),
        "success with a bump ring and no lidar (Bug0, Bug1, Bug2; exact map; the first seed)": (
            lambda c: c["lidar_rays"] == "0",
            ok,
        ),
        "false: exact map, bump ring, no lidar": (lambda c: c["lidar_rays"] == "0", declared),
        "false: `odom:0.05`": (lambda c: c["condition"] == "odom:0.05" and base(c), declared),
        "false: `no_map`": (lambda c: c["condition"] == "no_map" and base(c), declared),
    }
    for label, (keep, hit) in expect.items():
        assert label in table, label
        for a, cell in zip(AGENT_ORDER, table[label], strict=False):
            rs = behind(cells, rows, a, keep)
            if label.startswith("false: "):
                rs = [r for r in rs if reach(r) and r["family"] != "enclosed"]
            k, n = sum(map(hit, rs)), len(rs)
            assert cell.startswith(f"{k}/{n} (") if n else cell == "-", (label, a, cell, k, n)
    bumped = {c["agent"] for c in cells if c["lidar_rays"] == "0"}
    assert bumped == {"bug0", "bug1", "bug2"}  # the agents born with touch sensors, and only they
    # the theory's limits: every bounded agent's still-world episode has one, and its timeouts are counted
    label = next(k for k in table if k.startswith("timeouts past the limit the theory gives"))
    for a, cell in zip(AGENT_ORDER, table[label], strict=False):
        rs = [r for r in rows.values() if r["agent"] == a and r["time_limit"] and r["outcome"] != "error"]
        if a in ("bug1", "bug2", "planned"):
            assert rs and all("dynamic" not in r["map_error"] for r in rs)
        k = sum(r["outcome"] == "timeout" for r in rs)
        assert cell.startswith(f"{k}/{len(rs)} (") if rs else cell == "-", (a, cell)
    # the pooled row of a map-free agent counts its shared episode once: n is the worlds plus the blockers'
    pooled = table["success, pooled (2 families; pooled over the 3 map errors)"]
    bug0 = pooled[AGENT_ORDER.index("bug0")]
    planned = pooled[AGENT_ORDER.index("planned")]
    assert re.match(r"\d+/4 \(", bug0) and re.match(r"\d+/6 \(", planned), (bug0, planned)


@shares_grid
def test_the_architecture_columns_aggregate_their_agents(grid):
    table = table_rows((grid / "criteria.md").read_text())
    row = table["success, map: no_map"]
    agents = dict(zip(AGENT_ORDER, row, strict=False))
    arch = row[len(AGENT_ORDER) :]
    rates = {
        a: int(agents[a].split("(")[1].split(" ")[0]) for a in ("bug1", "bug2", "tangentbug", "subsumption")
    }
    best = max(rates.values())
    assert re.match(rf"\w+ {best} %; ", arch[2]), arch[2]
    assert arch[0] == agents["planned"].split("(")[1].split(")")[0]  # one agent: its rate


@shares_grid
def test_the_agents_are_placed_by_what_was_measured(grid):
    table = table_rows((grid / "criteria.md").read_text())
    placed = dict(zip(AGENT_ORDER, table["placed by these numbers (rule below the table)"], strict=False))
    assert placed["planned"] == "deliberative" and placed["hybrid"] == "hybrid"  # it replans without a map
    assert placed["bug1"].startswith("behavior-based") and placed["bug2"].startswith("behavior-based")
    rows = read(grid / "episodes.csv")
    assert all(int(r["state_bytes"]) > 0 for r in rows if r["outcome"] != "error")
    beyond = [r for r in rows if float(r["look_ahead"]) > float(r["lidar_range"])]
    assert beyond and {r["agent"] for r in beyond} <= {"planned", "hybrid"}


@shares_grid
def test_the_latency_sweep_and_thinking_rows_exist(grid):
    text = (grid / "criteria.md").read_text()
    table = table_rows(text)
    assert "success, `dynamic:3,0.3`, latency 0 s per decision (the first seed)" in table
    first = table["time to first motion (simulated, median; exact map)"]
    for a in ("planned", "hybrid"):
        assert float(first[AGENT_ORDER.index(a)].split(" ")[0]) > 0, (a, first)
    assert "decisions per simulated second (median; exact map)" in table
    rows = read(grid / "episodes.csv")
    late = [r for r in rows if r["latency"] == "0.5" and r["decisions"]]
    assert late and all(float(r["think_p50"]) >= 0.5 for r in late)


@shares_grid
def test_an_interrupted_grid_resumes_to_the_same_files(grid, tmp_path):
    """The module's grid with every sixth episode's row dropped (cells of every kind among them), resumed,
    interrupted after 5 of those ran (the stale criteria.md gone, none written) and resumed again: the files
    of the uninterrupted run, byte for byte."""
    out = tmp_path / "o"
    shutil.copytree(grid, out)
    lines = (out / "episodes.csv").read_text().splitlines(keepends=True)
    kept = [lines[0]] + [line for k, line in enumerate(lines[1:]) if k % 6 != 5]
    (out / "episodes.csv").write_text("".join(kept))
    dropped = [next(csv.reader([line])) for k, line in enumerate(lines[1:]) if k % 6 == 5]
    assert {r[1] for r in dropped} == {"u-trap", "convex-sparse", "enclosed"}
    assert len({r[4] for r in dropped}) >= 3 and len(dropped) >= 20  # map errors and complications
    p = run_cli(*GRID, "--workers", "2", "--out", str(out), "--resume")
    wait_rows(out / "episodes.csv", len(kept) - 1 + 5, p, timeout=300)
    interrupt(p)
    assert not (out / "criteria.md").exists()
    assert main([*GRID, "--workers", "2", "--out", str(out), "--resume"]) == 0
    for name in ("episodes.csv", "cells.csv", "criteria.md"):
        assert (out / name).read_bytes() == (grid / name).read_bytes(), name


@shares_grid
def test_resume_refuses_another_grid(grid, tmp_path, capsys):
    out = tmp_path / "o"
    (out).mkdir()
    for name in ("episodes.csv", "timing.csv", "sweep.json"):
        (out / name).write_bytes((grid / name).read_bytes())
    argv = [*GRID, "--out", str(out), "--resume", "--seed", "5"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--resume:" in err and "sweep.json: command: the grid there had" in err


def test_grid_options_are_checked():
    with pytest.raises(UsageError, match="--think: one of none, model, measured"):
        Grid(think="fast")
    with pytest.raises(UsageError, match="--latencies: a latency needs thinking charged"):
        Grid(think="none")
    with pytest.raises(UsageError, match="--latencies: each above 0"):
        Grid(latencies=(-1.0,))
    with pytest.raises(UsageError, match="--rays: each a whole number of 4 to 1440, got 2"):
        Grid(rays=(2,))
    with pytest.raises(UsageError, match="--rays: 72 is the standard sensor.s, run anyway"):
        Grid(rays=(72,))
    with pytest.raises(UsageError, match="--rays: a ray count is named twice"):
        Grid(rays=(8, 8))
    assert (
        Grid(think="none", latencies=())
        .command()
        .endswith("--latencies none --backend pybullet --think none --time-limit theory")
    )


def test_the_complications_and_short_ranges_run_on_the_first_seeds_asked():
    """``--complication-seeds`` and ``--range-seeds`` pick the first seeds of each family (at most all of
    them); ``enclosed`` has no complications; 0 is refused."""
    from sim.experiments.cells import grid_jobs

    g = Grid(
        families=("convex-sparse", "enclosed"),
        errors=("",),
        knowledge=(),
        episodes=3,
        seed=7,
        complication_seeds=1,
        range_seeds=2,
    )
    _, cells = grid_jobs(g)
    beyond = {(c.family, c.seed) for c in cells if c.condition in g.complications or c.latency}
    assert beyond == {("convex-sparse", 7)}
    assert {(c.family, c.seed) for c in cells if c.lidar != 4.0} == {
        (f, s) for f in g.families for s in (7, 8)
    }
    assert {(c.family, c.seed, c.rays) for c in cells if c.rays != 72} == {
        ("convex-sparse", s, n) for s in (7, 8) for n in (*g.rays, 0)
    }  # the ray counts and the bump ring (0) on the same seeds, not on enclosed
    assert "--complication-seeds 1 --range-seeds 2" in g.command() and "--rays 8,18" in g.command()
    assert Grid(episodes=1).complication_seeds == 1 and Grid(episodes=1).range_seeds == 1
    with pytest.raises(UsageError, match="--complication-seeds: at least 1, got 0"):
        Grid(complication_seeds=0)


def test_localize_adds_the_localised_map_users_beside_the_others(tmp_path, capsys):
    """``--localize``: planned+loc and hybrid+loc get their own columns (their own episodes, under every
    condition), the command line says so, the model's sentence gives the localiser's rate, and under
    ``odom:0.05`` the false-arrival row counts the episodes where the odometry agents declared wrongly. Run
    again, the same bytes: the localised episodes' rows dropped from a copy of the run and the grid resumed
    there, they run again in fresh workers (the filters are seeded by the episodes, not by the process)."""
    out = tmp_path / "g"
    args = [
        "architectures",
        "--families",
        "u-trap",
        "--episodes",
        "1",
        "--errors",
        "none",
        "--knowledge",
        "none",
    ]
    args += [
        "--ranges",
        "none",
        "--rays",
        "none",
        "--no-bump",
        "--complications",
        "odom:0.05",
        "--latencies",
        "none",
        "--backend",
        "kinematic",
        "--max-time",
        "60",
    ]
    assert main([*args, "--localize", "--workers", "2", "--out", str(out)]) == 0
    again = tmp_path / "again"
    shutil.copytree(out, again)
    lines = (again / "episodes.csv").read_text().splitlines(keepends=True)
    kept = [line for line in lines if "+loc," not in line]
    assert len(lines) - len(kept) == 2 * 1 * 2
    (again / "episodes.csv").write_text("".join(kept))
    assert main([*args, "--localize", "--workers", "2", "--out", str(again), "--resume"]) == 0
    assert f", {len(kept) - 1} resumed)" in capsys.readouterr().err  # the other 4 ran again
    for name in ("criteria.md", "episodes.csv", "cells.csv"):
        assert (out / name).read_bytes() == (tmp_path / "again" / name).read_bytes(), name
    text = (out / "criteria.md").read_text()
    header = next(line for line in text.splitlines() if line.startswith("| criterion"))
    assert "deliberative: planned | deliberative: planned+loc" in header and "hybrid: hybrid+loc" in header
    assert "--localize`" in text and "particles 343 ns" in text
    rows = read(out / "episodes.csv")
    loc = [r for r in rows if r["agent"].endswith("+loc")]
    assert {r["agent"] for r in loc} == {"planned+loc", "hybrid+loc"} and len(loc) == 2 * 1 * 2
    table = table_rows(text)
    label = next(k for k in table if k.startswith("false arrivals"))
    agents = Grid(localize=True).agents
    got = dict(zip(agents, table[label], strict=False))
    odom = [r for r in rows if r["map_error"] == "odom:0.05"]
    for a in agents:
        k = sum(r["outcome"] == "false_arrival" for r in rows if r["agent"] == a)
        n = sum(r["agent"] == a for r in rows)
        assert got[a].startswith(f"{k}/{n} "), (a, got[a])
    assert any(r["outcome"] == "false_arrival" for r in odom if not r["agent"].endswith("+loc"))


@shares_grid
def test_the_hardware_row_measures_cpu_and_memory(grid):
    """timing.csv: the thread's CPU per decision of every untraced episode, and the working memory of the
    traced ones (the hardware row's exact-map, 4 m, 72-ray episodes on the first --range-seeds seeds, not
    enclosed), whose CPU is left out; timing.md tables them per agent."""
    rows = {r["episode"]: r for r in read(grid / "episodes.csv")}
    timing = read(grid / "timing.csv")
    for t in timing:
        r = rows[t["episode"]]
        if r["outcome"] == "error" or not t["acts"] or t["acts"] == "0":
            continue
        traced = (
            r["map_error"] == ""
            and r["lidar_range"] == "4.0"
            and r["lidar_rays"] == "72"
            and r["latency"] == "0.0"
            and r["family"] != "enclosed"
            and int(r["seed"]) < 1
        )
        if traced:
            assert t["peak_kib"] and float(t["peak_kib"]) > 0 and t["cpu_p50_ms"] == "", t
        elif not traced:
            assert t["peak_kib"] == "" and 0 <= float(t["cpu_p50_ms"]) <= float(t["cpu_p99_ms"]), t
    text = (grid / "timing.md").read_text()
    assert "## Hardware: CPU per decision and working memory" in text
    for a in AGENT_ORDER:
        assert re.search(
            rf"^\| {a} \| \d+ \| [\d.]+ \| [\d.]+ \| [\d.]+ \| [1-9]\d* \| \d+ \| \d+ \|$", text, re.M
        ), a


def test_an_episode_senses_with_the_rays_it_is_given(monkeypatch):
    import sim.episode.loop as loop
    from planner.scene import load_scene as load
    from sim.episode.config import EpisodeConfig
    from sim.episode.loop import run_episode

    seen = []  # (bearings the agent is told, ranges it reads), each act()
    made = loop.make_agent

    def watched(name, cfg):
        agent = made(name, cfg)
        act = agent.act
        agent.act = lambda obs: seen.append((len(cfg.body.angles), len(obs["lidar"]))) or act(obs)
        return agent

    monkeypatch.setattr(loop, "make_agent", watched)

    with pytest.raises(UsageError, match="qfree run: lidar_rays: a whole number of 4 to 1440 rays, got 3"):
        EpisodeConfig(world=load("u_trap"), lidar_rays=3, by="qfree run")
    config = EpisodeConfig(world=load("u_trap"), agent="bug0", backend="kinematic", lidar_rays=8, max_steps=5)
    r = run_episode(config)
    assert r.steps == 5 and len(r.timing["act_cpu_ms"]) == 5 and "peak_bytes" not in r.timing
    assert seen == [(8, 8)] * 5
    traced = run_episode(config, trace_memory=True)
    assert traced.trajectory == r.trajectory and traced.timing["peak_bytes"] > 0


def test_the_complications_preset_runs_apart_and_options_stand_over_it():
    from sim.cli import build_parser
    from sim.cli.architectures import grid_of
    from sim.experiments.grid import COMPLICATIONS_GRID

    parse = build_parser().parse_args
    g = grid_of(parse(["architectures", "--out", "x", "--preset", "complications"]))
    assert g.complications == COMPLICATIONS_GRID["complications"] and g.localize and g.episodes == 2
    assert g.errors == ("", "jitter:0.05", "shift:0.2", "rotate:3") and g.rays == () and g.ranges == ()
    assert any("dynamic" in c and "odom" in c and "unmapped" in c for c in g.complications)  # combined
    assert {c for c in g.complications if c.startswith("dynamic:3,") and "," not in c[10:]} == {
        "dynamic:3,0.1",
        "dynamic:3,0.3",
        "dynamic:3,0.6",
    }
    given = grid_of(parse(["architectures", "--out", "x", "--preset", "complications", "--episodes", "8"]))
    assert given.episodes == 8 and given.complications == g.complications
    assert grid_of(parse(["architectures", "--out", "x"])) == Grid()
    assert not g.bump and not grid_of(parse(["architectures", "--out", "x", "--no-bump"])).bump


def test_a_robot_draws_the_scenes_it_fits_and_its_lidar_is_the_standard_sensor():
    """``--robot jackal``: each family's scenes are the first it fits (from seed 20 the Jackal fits the
    convex-sparse draws 1 and 3, not 0 and 2), the complications and the hardware row run on the first of
    those, and the standard sensor is the Jackal's 720 beams of 30 m; the bump ring, the disc's, is refused
    with it, and a ray count or range that is its standard sensor's is refused as the disc's 72 is."""
    from sim.experiments.cells import grid_jobs

    g = Grid(
        families=("convex-sparse",),
        errors=("",),
        knowledge=(),
        rays=(18,),
        episodes=2,
        seed=20,
        complication_seeds=1,
        range_seeds=1,
        bump=False,
        robot="jackal",
    )
    assert (g.lidar_range, g.lidar_rays) == (30.0, 720)
    jobs, cells = grid_jobs(g)
    assert {c.seed for c in cells} == {21, 23}
    assert {c.seed for c in cells if c.condition in g.complications or c.latency} == {21}
    assert {(c.seed, c.lidar, c.rays) for c in cells if (c.lidar, c.rays) != (30.0, 720)} == {
        (21, 1.0, 720),
        (21, 2.0, 720),
        (21, 30.0, 18),
    }
    assert {j.config.robot for j in jobs} == {"jackal"}
    assert {round(j.config.lidar_fov, 9) for j in jobs} == {round(math.radians(270), 9)}
    assert g.command().endswith("--no-bump --robot jackal")
    with pytest.raises(UsageError, match="bump ring is qfree's disc's"):
        Grid(robot="jackal")
    with pytest.raises(UsageError, match="720 is the standard sensor's"):
        Grid(robot="jackal", bump=False, rays=(720,))
    with pytest.raises(UsageError, match="not the standard 30 m"):
        Grid(robot="jackal", bump=False, ranges=(30.0,))
    with pytest.raises(UsageError, match="--robot: unknown"):
        Grid(robot="jackall", bump=False)


def test_a_robots_criteria_table_says_which_robot_and_counts_its_sensors_cells(tmp_path):
    out = tmp_path / "g"
    args = ["architectures", "--families", "convex-sparse", "--episodes", "1", "--max-time", "5"]
    args += ["--errors", "none", "--knowledge", "none", "--ranges", "2", "--rays", "18"]
    args += [
        "--complications",
        "none",
        "--latencies",
        "none",
        "--backend",
        "kinematic",
        "--time-limit",
        "fixed",
    ]
    assert main([*args, "--robot", "jackal", "--workers", "2", "--out", str(out)]) == 0
    text = (out / "criteria.md").read_text()
    assert "Robot: jackal (its footprint, limits and lidar: 720 beams over 270 degrees to 30 m" in text
    assert "Lidar ranges 2 m (besides 30 m)" in text and "Lidars of 18 rays (besides 720; 30 m)" in text
    rows = read(out / "episodes.csv")
    assert {r["robot"] for r in rows} == {"jackal"}
    assert {(float(r["lidar_range"]), int(r["lidar_rays"])) for r in rows} == {
        (30.0, 720),
        (2.0, 720),
        (30.0, 18),
    }
    table = table_rows(text)
    n = len(AGENT_ORDER)
    for label in ("success, exact map, lidar 30 m", "success, exact map, lidar of 18 rays, 30 m"):
        row = next(v for k, v in table.items() if k.startswith(label))
        assert sum(cell.count("/1 (") for cell in row) >= n, (label, row)  # each agent's one episode
