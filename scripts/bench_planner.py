"""Planner benchmark: qfree's three constructions against pyvisgraph and extremitypathfinder, side by side.

Same seeded scenes (``planner.generate.benchmark_scene``: disjoint convex and star-shaped polygons in a
1000 m box, point robot) and the same random queries for everyone, in one run. Build time is the median of
``--repeats`` builds (one build for an anchor when it takes longer than ``--slow-anchor-s``), query time the
median over ``--queries`` queries; lengths are compared query by query (relative 1e-6).

extremitypathfinder 2.7.2 needs numpy < 2 on Python 3.11, so the anchors run in a virtual environment of
their own (``--anchor-venv``, created on first use with pip) through ``scripts/_anchor_worker.py``.

    python scripts/bench_planner.py                      # N = 200 ... 3200, writes bench-out/planner.md
    python scripts/bench_planner.py --sizes 200,400 --queries 10

``--robots`` compares robots instead, each in a subprocess of its own (its peak memory is its own): the point
robot (``--radius 0 --margin 0``), the default disc (0.18 m + 0.05 m) with circumscribed 32-gons
(``--cspace polygonal``) and exactly (``--cspace exact``: the tangent graph), on the same scenes and queries
(drawn free for the disc), with graph sizes and peak RSS; ``--pentagons K`` adds a scene of K random disjoint
pentagons:

    python scripts/bench_planner.py --robots --sizes 1600 --pentagons 1000 --out bench-out/robots.md

``--clutter`` measures cluttered worlds (``cylinder-field`` layouts with 100, 200, 400 and 800 touching
8-gons, BARN-like) beside the bundled ``rooms_doors``, in one run: the default disc's exact and polygonal
builds, queries and peak memory (each in a subprocess), then ``qfree run`` episodes without and with video
(``--repeats`` of each: the median wall time and its real-time factor). The anchors take disjoint polygons
only (pyvisgraph also no holes), and a field's 8-gons touch and overlap, so they are not run on these:

    python scripts/bench_planner.py --clutter --out bench-out/clutter.md

``--first-sweep`` times what the tables' medians leave out: a new process's first sweep (numba compiling
the sweep's loop on an empty cache, then loading it from the cache), beside the same process's second;
``--first-lattice`` the same for a footprint robot's plan through the lattice (long_robot_corridor):

    python scripts/bench_planner.py --first-sweep --out bench-out/first-sweep.md
    python scripts/bench_planner.py --first-lattice --out bench-out/first-lattice.md
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.generate import benchmark_scene, random_free_points  # noqa: E402
from planner.plan import Planner  # noqa: E402

ANCHOR_PACKAGES = ["numpy<2", "extremitypathfinder[numba]==2.7.2", "pyvisgraph==0.2.1", "tqdm"]
LIMITS = {"naive": 800, "sweep": 3200, "pyvisgraph": 1600, "extremitypathfinder": 3200, "reduced": 10**9}


def ensure_anchor_venv(path: Path) -> Path:
    py = path / "bin" / "python"
    if not py.exists():
        print(f"creating the anchors' virtual environment in {path} ...", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", str(path)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", *ANCHOR_PACKAGES], check=True)
    return py


def write_inputs(scene, queries, tmp: Path) -> tuple[Path, Path]:
    """The scene and the queries as JSON files, for a worker subprocess."""
    scene_path, query_path = tmp / "scene.json", tmp / "queries.json"
    scene_path.write_text(json.dumps(scene.to_dict()))
    query_path.write_text(json.dumps([[list(map(float, s)), list(map(float, g))] for s, g in queries]))
    return scene_path, query_path


def bench_qfree_subprocess(scene, method, queries, repeats, tmp: Path):
    scene_path, query_path = write_inputs(scene, queries, tmp)
    res = subprocess.run(
        [sys.executable, __file__, "--worker", method, str(scene_path), str(query_path), str(repeats)],
        capture_output=True,
        text=True,
        timeout=3600,
        check=True,
    )
    return json.loads(res.stdout)


def bench_qfree(scene, method, queries, repeats):
    builds, planner = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        planner = Planner.prepare(scene, method)
        builds.append(time.perf_counter() - t)
    qs, lengths = [], []
    for s, g in queries:
        t = time.perf_counter()
        r = planner.query(s, g)
        qs.append(time.perf_counter() - t)
        lengths.append(r.length if r.solved else None)
    return {"build_s": builds, "query_s": qs, "lengths": lengths, "edges": len(planner.graph.edges)}


def bench_anchor(py, anchor, scene, queries, repeats, tmp: Path):
    scene_path, query_path = write_inputs(scene, queries, tmp)
    worker = ROOT / "scripts" / "_anchor_worker.py"
    res = subprocess.run(
        [str(py), str(worker), anchor, str(scene_path), str(query_path), str(repeats)],
        capture_output=True,
        text=True,
        timeout=3600,
    )
    if res.returncode != 0:
        return {
            "error": res.stderr.strip().splitlines()[-1] if res.stderr.strip() else f"exit {res.returncode}"
        }
    return json.loads(res.stdout)


def agree(a, b, rel=1e-6):
    """Per query: both None (no path) or both lengths equal to ``rel``."""
    out = []
    for x, y in zip(a, b, strict=True):
        if isinstance(y, str):
            out.append(False)
        elif x is None or y is None or (isinstance(y, float) and not np.isfinite(y)):
            out.append((x is None) == (y is None or not np.isfinite(y)))
        else:
            out.append(abs(x - y) <= rel * max(abs(x), abs(y)))
    return out


DISC = (0.18, 0.05)
"""The default disc robot: radius and margin [m]."""


def robot_worker(kind: str, scene_path: str, query_path: str, repeats: str) -> int:
    """One robot on one scene: builds (median of ``repeats``), queries, graph size, peak RSS."""
    import resource

    from planner.plan import ExactPlanner
    from planner.scene import load_scene

    scene = load_scene(scene_path)
    queries = [(np.array(s), np.array(g)) for s, g in json.loads(Path(query_path).read_text())]
    builds, planner = [], None
    for _ in range(int(repeats)):
        t = time.perf_counter()
        if kind == "point":
            planner = Planner.prepare(scene, "reduced", radius=0.0, margin=0.0)
        elif kind == "disc-polygonal":
            planner = Planner.prepare(scene, "reduced", radius=DISC[0], margin=DISC[1])
        else:
            planner = ExactPlanner.prepare(scene, radius=DISC[0], margin=DISC[1])
        builds.append(time.perf_counter() - t)
    qs, lengths, vertices, edges = [], [], 0, 0
    for s, g in queries:
        t = time.perf_counter()
        r = planner.query(s, g)
        qs.append(time.perf_counter() - t)
        lengths.append(r.length if r.solved else None)
        vertices, edges = r.stats.vertices, r.stats.edges
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        json.dumps(
            {
                "build_s": builds,
                "query_s": qs,
                "lengths": lengths,
                "vertices": vertices,
                "edges": edges,
                "rss_mb": rss,
            }
        )
    )
    return 0


def robot_run(kind: str, scene_path: Path, query_path: Path, repeats: int) -> dict:
    """:func:`robot_worker` in a subprocess of its own (its peak memory is its own): its JSON result."""
    cmd = [sys.executable, __file__, "--robot-worker", kind, str(scene_path), str(query_path), str(repeats)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=3600, check=True)
    return json.loads(res.stdout)


def pentagons_scene(count: int, seed: int, size: float = 1000.0):
    """``count`` random disjoint pentagons in a ``size`` box (point robot; the disc's start and goal are
    drawn free)."""
    from dataclasses import replace

    from shapely.geometry import Polygon

    rng = np.random.default_rng([seed, count, 5])
    radius = size * math.sqrt(0.12 / (math.pi * count))
    polys: list[Polygon] = []
    from shapely import STRtree

    while len(polys) < count:
        c = rng.uniform(radius, size - radius, 2)
        ang = np.sort(rng.uniform(0, 2 * math.pi, 5))
        r = radius * rng.uniform(0.5, 1.0, 5)
        p = Polygon(np.column_stack([c[0] + r * np.cos(ang), c[1] + r * np.sin(ang)]))
        if not p.is_valid or p.area < 0.05 * radius * radius:
            continue
        if polys and len(STRtree(polys).query(p, predicate="dwithin", distance=0.1 * radius)):
            continue
        polys.append(p)
    base = benchmark_scene(3, seed, size)
    from planner.scene import Obstacle

    obstacles = tuple(
        Obstacle(f"p{i}", tuple((float(x), float(y)) for x, y in np.asarray(p.exterior.coords)[:-1]), 0.5)
        for i, p in enumerate(polys)
    )
    return replace(base, name=f"pentagons-{count}-s{seed}", obstacles=obstacles)


def robots(args) -> int:
    from dataclasses import replace

    sizes = [int(s) for s in args.sizes.split(",") if s]
    scenes = [benchmark_scene(n, args.seed) for n in sizes]
    if args.pentagons:
        scenes.append(pentagons_scene(args.pentagons, args.seed))
    lines = [
        f"# Planner benchmark, robots ({platform.python_implementation()} {platform.python_version()}, "
        f"{os.cpu_count()} cores, seed {args.seed}, {args.queries} queries)",
        "",
        "Command: `python scripts/bench_planner.py " + " ".join(sys.argv[1:]) + "`",
        "",
        "| scene | vertices | robot | build s (median) | query ms (median) | graph nodes | graph edges | "
        "peak RSS MB | build / point robot's |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        for scene in scenes:
            disc = replace(scene, robot_radius=DISC[0], margin=DISC[1])
            pts = random_free_points(disc, 2 * args.queries, args.seed)
            queries = list(zip(pts[: args.queries], pts[args.queries :], strict=True))
            scene_path, query_path = write_inputs(scene, queries, tmp)
            nv = sum(len(o.vertices) for o in scene.obstacles)
            point_b = None
            for kind in ("point", "disc-polygonal", "disc-exact"):
                r = robot_run(kind, scene_path, query_path, args.repeats)
                b = statistics.median(r["build_s"])
                point_b = b if kind == "point" else point_b
                lines.append(
                    f"| {scene.name} | {nv} | {kind} | {b:.3f} ({len(r['build_s'])} runs) | "
                    f"{statistics.median(r['query_s']) * 1e3:.1f} | {r['vertices']} | {r['edges']} | "
                    f"{r['rss_mb']:.0f} | {b / point_b:.2f}x |"
                )
                print(lines[-1], file=sys.stderr, flush=True)
    lines += ["", "Build = C-space + graph; the disc's queries start and end where the disc is free."]
    text = "\n".join(lines) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


def clutter_scene(count: int, seed: int):
    """A cylinder field with exactly ``count`` cylinders (the family's layout and lane, any count)."""
    from planner.generate import FIELD, FIELD_GRID, cylinder_field_scene
    from planner.scene import parse_scene

    rng = np.random.default_rng([seed, count])
    rows, cols = round(FIELD[1] / FIELD_GRID), round(FIELD[0] / FIELD_GRID)
    lane = np.zeros((rows, cols), bool)
    c = cols // 2 - 2
    for i in range(rows):
        c = int(np.clip(c + rng.choice((-1, 0, 0, 1)), 1, cols - 5))
        lane[max(0, i - 1) : i + 2, c : c + 4] = True
    free = np.flatnonzero(~lane.ravel())
    cells = np.zeros(rows * cols, bool)
    cells[rng.choice(free, count, replace=False)] = True
    return parse_scene(cylinder_field_scene(cells.reshape(rows, cols), f"field-{count}"), f"<field {count}>")


def clutter(args) -> int:
    from planner.scene import load_scene

    lines = [
        f"# Planner benchmark, cluttered worlds ({platform.python_implementation()} "
        f"{platform.python_version()}, {os.cpu_count()} cores, seed {args.seed}, {args.queries} queries)",
        "",
        "Command: `python scripts/bench_planner.py " + " ".join(sys.argv[1:]) + "`",
        "",
        "| scene | obstacles | robot | build s (median) | query ms (median) | graph nodes | graph edges | "
        "peak RSS MB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    scenes = [load_scene("rooms_doors")] + [clutter_scene(n, args.seed) for n in (100, 200, 400, 800)]
    runs = []
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        for scene in scenes:
            pts = random_free_points(scene, 2 * args.queries, args.seed)
            queries = [(np.array(scene.start[:2]), np.array(scene.goal))]
            queries += list(zip(pts[: args.queries - 1], pts[args.queries :], strict=False))
            scene_path, query_path = write_inputs(scene, queries, tmp)
            for kind in ("disc-exact", "disc-polygonal"):
                r = robot_run(kind, scene_path, query_path, args.repeats)
                build, query = statistics.median(r["build_s"]), statistics.median(r["query_s"]) * 1e3
                lines.append(
                    f"| {scene.name} | {len(scene.obstacles)} | {kind} | {build:.3f} "
                    f"({len(r['build_s'])} runs) | {query:.1f} | {r['vertices']} | {r['edges']} | "
                    f"{r['rss_mb']:.0f} |"
                )
                print(lines[-1], file=sys.stderr, flush=True)
            if scene.name in ("rooms_doors", "field-400"):
                for video in (False, True):
                    walls, report = [], None
                    for k in range(args.repeats):  # the median of several runs: this machine is shared
                        out = tmp / f"run-{scene.name}-{video}-{k}"
                        cmd = [sys.executable, "-m", "sim.cli", "run", str(scene_path), "--out", str(out)]
                        res = subprocess.run(
                            cmd + ([] if video else ["--no-video"]),
                            capture_output=True,
                            text=True,
                            timeout=3600,
                            cwd=ROOT,
                            env=os.environ | {"PYTHONPATH": str(ROOT)},
                        )
                        written = out / f"{scene.name}.json"
                        if not written.exists():  # the run wrote no report: say why, not a FileNotFoundError
                            raise SystemExit(f"qfree run {scene.name} wrote no report:\n{res.stderr[-2000:]}")
                        report = json.loads(written.read_text())
                        walls.append(report["timing"]["wall_time_s"])
                    wall = statistics.median(walls)
                    runs.append(
                        f"| {scene.name} | {'yes' if video else 'no'} | {report['outcome']} | "
                        f"{report['sim_time_s']:.1f} | {wall:.2f} ({len(walls)} runs) | "
                        f"{report['sim_time_s'] / wall:.1f}x |"
                    )
                    print(runs[-1], file=sys.stderr, flush=True)
    lines += [
        "",
        "Build = C-space + graph (the exact one: arcs and tangents); queries: the scene's start to goal, "
        "then random free pairs.",
        "",
        "| scene | video | outcome | simulated s | wall s (median) | real-time factor |",
        "|---|---|---|---|---|---|",
        *runs,
    ]
    text = "\n".join(lines) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


def worker(method: str, scene_path: str, query_path: str, repeats: str) -> int:
    from planner.scene import load_scene

    scene = load_scene(scene_path)
    queries = [(np.array(s), np.array(g)) for s, g in json.loads(Path(query_path).read_text())]
    print(json.dumps(bench_qfree(scene, method, queries, int(repeats))))
    return 0


def ompl_se2(scene, vertices, goal_heading, budget: float):
    """OMPL's RRT-Connect in SE(2) for the footprint, the problem qfree's tests cross-check with
    (:func:`tests.oracle.ompl_se2_setup`: the exact validity test, the footprint clear of every obstacle by
    the margin), then OMPL's path simplification: (solved, seconds planning + simplifying, xy length of the
    simplified path)."""
    from tests.oracle import ompl_se2_setup  # the footprint tests' OMPL problem, the same anchor

    setup, _ = ompl_se2_setup(scene, vertices, goal_heading)
    t0 = time.perf_counter()
    solved = bool(setup.solve(budget)) and setup.haveExactSolutionPath()
    if solved:
        setup.simplifySolution()
    spent = time.perf_counter() - t0
    if not solved:
        return False, spent, math.inf
    path = setup.getSolutionPath()
    xy = [(path.getState(i).getX(), path.getState(i).getY()) for i in range(path.getStateCount())]
    return True, spent, sum(math.dist(a, b) for a, b in zip(xy, xy[1:], strict=False))


def rotation(args) -> int:
    """A rectangular footprint planned in (x, y, theta): the slices' build time against K, and the time of a
    query (the disc bounds, then the lattice search on the slices built), on scenes of about 50, 200 and 800
    obstacle vertices (random pentagons in a 20 m box)."""
    from dataclasses import replace

    from planner.rotation import Slices, plan_footprint, slice_of

    rect = [(-0.15, -0.15), (0.45, -0.15), (0.45, 0.15), (-0.15, 0.15)]
    ks = [int(k) for k in args.slices.split(",")]
    lines = [
        "# Footprint planning in (x, y, theta)",
        "",
        f"`python scripts/bench_planner.py --rotation --slices {args.slices} --queries {args.queries} "
        f"--repeats {args.repeats}`: a 0.6 x 0.3 m rectangle (axle 0.15 m from its back), margin 0.05 m, "
        "0.05 m lattice; random pentagons in a 20 m box (their vertices in the first column), then two 12 m "
        "room grids of the rooms-corridors family at K = 72; build = median of the repeats; query = the disc "
        "bounds, then (when they do not decide) the lattice search on the slices built, between random "
        f"starts and goals free for the footprint (seed {args.seed}); {platform.machine()}, "
        f"{os.cpu_count()} cores. OMPL (the test extra's) on each query the lattice decided: RRT-Connect in "
        "SE(2) with the exact validity test (the footprint clear by the margin), the goal heading the one "
        f"qfree's path arrives with, {args.ompl_budget:g} s at most, then its path simplification; length "
        "= the simplified path's xy length over qfree's driven length.",
        "",
        "| obstacle vertices | K | slices build [s] | queries | decided by | query median [s] | max [s] | "
        "OMPL RRT-Connect + simplify on the same queries: solved, median [s], xy length / qfree's (median) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    if not args.no_anchors:
        from ompl import util as ou

        ou.RNG.setSeed(args.seed)  # once, before OMPL first samples: the same runs every time
        ou.setLogLevel(ou.LOG_WARN)
    from planner.generate import generate_scene

    # (label, random stream, scene): random pentagons in a 20 m box, then the first two 12 m room grids of the
    # rooms-corridors family (3 x 3 rooms of 4 m, 0.9 m doors, furniture), at K = 72 only
    worlds = [
        (None, count, replace(pentagons_scene(count, args.seed, size=20.0), robot_radius=0.18, margin=0.05))
        for count in (10, 40, 160)
    ]
    grids = [i for i in range(40) if generate_scene("rooms-corridors", i, 0).bounds[2:] == (12.0, 12.0)][:2]
    worlds += [
        (f"12 m room grid {i}", 1000 + i, replace(generate_scene("rooms-corridors", i, 0), margin=0.05))
        for i in grids
    ]
    for label, stream, scene in worlds:
        nv = sum(len(o.vertices) for o in scene.obstacles)
        size = scene.bounds[2]
        for k in ks if label is None else [72]:
            builds = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                sl = Slices(scene, rect, k)
                builds.append(time.perf_counter() - t0)
            rng = np.random.default_rng([args.seed, stream, k])
            times: dict[str, list[float]] = {}
            anchors: dict[str, list[tuple[bool, float, float]]] = {}
            done = 0
            while done < args.queries:
                sx, sy, gx, gy = rng.uniform(1.0, size - 1.0, 4)
                st, gt = rng.uniform(-math.pi, math.pi, 2)
                if not (sl.point_free(slice_of(st, k), sx, sy) and sl.point_free(slice_of(gt, k), gx, gy)):
                    continue
                q = replace(scene, start=(float(sx), float(sy), float(st)), goal=(float(gx), float(gy)))
                t0 = time.perf_counter()
                result = plan_footprint(q, rect, None, k, slices=sl)
                key = f"{result.how} ({result.status.value})"
                times.setdefault(key, []).append(time.perf_counter() - t0)
                if not args.no_anchors and result.how == "slices":
                    # OMPL needs a goal heading: the one qfree's plan arrives with
                    heading = result.motions[-1].theta if result.motions else gt
                    ok, spent, length = ompl_se2(q, rect, heading, args.ompl_budget)
                    ratio = length / result.length if ok else math.inf
                    anchors.setdefault(key, []).append((ok, spent, ratio))
                done += 1
            for how, ts in sorted(times.items()):
                runs = anchors.get(how, [])
                solved = [r for r in runs if r[0]]
                anchor = (
                    f"{len(solved)}/{len(runs)}, {statistics.median(r[1] for r in runs):.3f}, "
                    + (f"{statistics.median(r[2] for r in solved):.2f}" if solved else "-")
                    if runs
                    else ""
                )
                world = nv if label is None else f"{label}: {nv}"
                lines.append(
                    f"| {world} | {k} | {statistics.median(builds):.2f} | {len(ts)} | {how} | "
                    f"{statistics.median(ts):.3f} | {max(ts):.3f} | {anchor} |"
                )
            print(lines[-1], file=sys.stderr, flush=True)
    text = "\n".join(lines) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


FIRST_SWEEP = """
import sys, time
sys.path.insert(0, sys.argv[1])
from planner.plan import Planner
from planner.scene import load_scene
scene = load_scene(sys.argv[2])
times = []
for _ in range(2):
    t = time.perf_counter()
    Planner.prepare(scene, "sweep")
    times.append(time.perf_counter() - t)
print(*times)
"""


FIRST_LATTICE = """
import sys, time
sys.path.insert(0, sys.argv[1])
from planner import rotation
from planner.scene import load_scene
scene = load_scene(sys.argv[2])
times = []
for _ in range(2):
    rotation._plans.clear()
    t = time.perf_counter()
    plan = rotation.plan_footprint(scene, scene.footprint)
    assert plan.how == "slices", plan.how
    times.append(time.perf_counter() - t)
print(*times)
"""


def first_sweep(args) -> int:
    """What a process's first sweep (or, ``--first-lattice``, footprint plan through the lattice) costs
    beyond the table's medians: numba's compilation on a fresh cache, then loading the cached code, each
    the first build of a new process beside its second build."""
    what, script = ("lattice plan", FIRST_LATTICE) if args.first_lattice else ("sweep build", FIRST_SWEEP)
    lines = [
        f"# A process's first {what} (CPython {platform.python_version()}, scene {args.scene})",
        "",
        "Command: `python scripts/bench_planner.py " + " ".join(sys.argv[1:]) + "`",
        "",
        f"| process | first {what} s | second {what} s |",
        "|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("fresh numba cache (compiles)", "cache filled (loads)", "cache filled (loads)"):
            out = subprocess.run(
                [sys.executable, "-c", script, str(ROOT), args.scene],
                env=env,
                check=True,
                capture_output=True,
                text=True,
            ).stdout.split()
            lines.append(f"| {label} | {float(out[0]):.3f} | {float(out[1]):.3f} |")
    text = "\n".join(lines) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--worker":
        return worker(*sys.argv[2:6])
    if len(sys.argv) > 1 and sys.argv[1] == "--robot-worker":
        return robot_worker(*sys.argv[2:6])
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="200,400,800,1600,3200")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--slow-anchor-s",
        type=float,
        default=15.0,
        help="an anchor whose first build takes longer is built once",
    )
    ap.add_argument("--anchor-venv", type=Path, default=ROOT / ".bench-venv")
    ap.add_argument("--no-anchors", action="store_true")
    ap.add_argument("--out", type=Path, default=ROOT / "bench-out" / "planner.md")
    ap.add_argument("--robots", action="store_true", help="point vs disc (polygonal, exact) instead")
    ap.add_argument("--pentagons", type=int, default=0, help="with --robots: add K random pentagons")
    ap.add_argument("--rotation", action="store_true", help="a footprint robot in (x, y, theta) instead")
    ap.add_argument("--clutter", action="store_true", help="cylinder fields of 100-800 beside rooms_doors")
    ap.add_argument("--slices", default="36,72,144", help="with --rotation: the slice counts K")
    ap.add_argument("--ompl-budget", type=float, default=10.0, help="with --rotation: OMPL's s a query")
    ap.add_argument("--first-sweep", action="store_true", help="the sweep's first build in a new process")
    ap.add_argument(
        "--first-lattice", action="store_true", help="a footprint plan's first lattice search, new process"
    )
    ap.add_argument(
        "--scene", default=None, help="with --first-sweep (u_trap) or --first-lattice (long_robot_corridor)"
    )
    args = ap.parse_args()
    if args.first_sweep or args.first_lattice:
        args.scene = args.scene or ("long_robot_corridor" if args.first_lattice else "u_trap")
        return first_sweep(args)
    if args.rotation:
        return rotation(args)
    if args.clutter:
        return clutter(args)
    if args.robots:
        return robots(args)
    sizes = [int(s) for s in args.sizes.split(",")]
    py = None if args.no_anchors else ensure_anchor_venv(args.anchor_venv)
    rows = []
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        for n in sizes:
            scene = benchmark_scene(n, args.seed)
            nv = sum(len(o.vertices) for o in scene.obstacles)
            pts = random_free_points(scene, 2 * args.queries, args.seed)
            queries = list(zip(pts[: args.queries], pts[args.queries :], strict=True))
            results = {}
            for method in ("reduced", "sweep", "naive"):
                if n <= LIMITS[method]:
                    results[method] = bench_qfree_subprocess(scene, method, queries, args.repeats, tmp)
                    print(
                        f"N={nv} {method}: build {statistics.median(results[method]['build_s']):.3f} s",
                        file=sys.stderr,
                        flush=True,
                    )
            if py is not None:
                for anchor in ("extremitypathfinder", "pyvisgraph"):
                    if n <= LIMITS[anchor]:
                        first = bench_anchor(py, anchor, scene, queries[:1], 1, tmp)
                        reps = (
                            1
                            if "error" in first or first["build_s"][0] > args.slow_anchor_s
                            else args.repeats
                        )
                        results[anchor] = bench_anchor(py, anchor, scene, queries, reps, tmp)
                        if "build_s" in results[anchor] and reps == 1:
                            results[anchor]["build_s"] += first["build_s"]  # two builds measured in all
                        b = results[anchor].get("build_s")
                        print(
                            f"N={nv} {anchor}: build {statistics.median(b):.3f} s"
                            if b
                            else f"N={nv} {anchor}: {results[anchor]}",
                            file=sys.stderr,
                            flush=True,
                        )
            rows.append((nv, results))
    text = report(rows, args)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


def report(rows, args) -> str:
    lines = [
        f"# Planner benchmark ({platform.python_implementation()} {platform.python_version()}, "
        f"{os.cpu_count()} cores, seed {args.seed}, {args.queries} queries)",
        "",
        "Command: `python scripts/bench_planner.py " + " ".join(sys.argv[1:]) + "`",
        "",
        "| N | library | build s (median) | query ms (median) | edges | lengths agree with qfree reduced | "
        "reduced speed-up (build) |",
        "|---|---|---|---|---|---|---|",
    ]
    for nv, res in rows:
        ref = res["reduced"]
        rb = statistics.median(ref["build_s"])
        for lib, r in res.items():
            if "error" in r:
                lines.append(f"| {nv} | {lib} | failed: {r['error']} | | | | |")
                continue
            b = statistics.median(r["build_s"])
            q = statistics.median(r["query_s"]) * 1e3
            ok = agree(ref["lengths"], r["lengths"])
            lines.append(
                f"| {nv} | {lib} | {b:.3f} ({len(r['build_s'])} runs) | {q:.2f} | {r.get('edges', '')} | "
                f"{sum(ok)}/{len(ok)} | {b / rb:.1f}x |"
            )
    lines.append("")
    lines.append(
        "Speed-up = library build time / qfree reduced build time on the same scene in the same run."
    )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
