"""``qfree benchmark barn`` and ``qfree benchmark dynabarn``: the BARN Challenge's protocol
(:mod:`sim.benchmarks.barn`) on a user's copy of its worlds, or on worlds of DynaBARN's distribution
(:mod:`sim.benchmarks.dynabarn`), every run through the one episode loop and its proofs, on the crash-safe,
resumable engines of ``qfree compare`` (:func:`sim.experiments.runner.run_logged`).

A run is an episode of one agent on one world under the challenge's rules (:data:`RULES`: success within 1 m
of the goal, the first contact a collision, 100 s from when the robot has moved 0.1 m), driving the
``jackal`` profile (its footprint, limits and lidar from its mount) with its lidar's range noise (sigma
0.001 m, as the challenge's simulated UST-10LX), seeded by (world, run, ``seed``). Its status is the
challenge's word: ``succeeded``, ``collided`` or ``timeout``; an agent that gives up (qfree's ``outcome``
says how: ``no_path``, ``declared_unreachable``, ``loop``) counts as a timeout, as it would stand in Gazebo
until the clock ran out. Its score is :func:`sim.benchmarks.barn.score` with the reference path's optimal
time (DynaBARN's: 10 s, :data:`sim.benchmarks.dynabarn.OPTIMAL_TIME`); the benchmark's is the mean over
worlds of each world's mean over its runs, as the challenge's ``report_test.py`` computes it. A DynaBARN
run's obstacles start where their animations are at the run's own start time
(:func:`sim.benchmarks.dynabarn.run_start_time`).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from planner.errors import UsageError
from planner.scene import Scene, scene_digest
from sim.constants import CONTROL_HZ, EXIT_OK, EXIT_SWEEP_ERRORS, Outcome
from sim.env.nav import Rules
from sim.episode.config import EpisodeConfig, with_robot
from sim.episode.loop import EpisodeResult, run_episode
from sim.experiments.engines import Failure, csv_line
from sim.experiments.rows import parse_row
from sim.experiments.runner import Log, run_logged, write_state
from sim.output.files import OutputSet, output_path, prepare_dir
from sim.output.provenance import identity
from sim.world.noise import Noise
from sim.world.spec import robot_spec

from . import barn, dynabarn

RULES = Rules(
    goal_tolerance=barn.SUCCESS_RADIUS, contact_ends=True, clock_from=barn.MOVED, time_limit=barn.TIME_LIMIT
)
"""The challenge's ending rules (``run.py``)."""
GRACE = 20.0
"""A robot that has not moved 0.1 m after this long times out ([s]; ``run.py`` would wait for it forever)."""

FIELDS = [
    "world",
    "run",
    "seed",
    "agent",
    "robot",
    "map",
    "status",
    "outcome",
    "actual_time",
    "optimal_time",
    "score",
    "score_4ot",
    "clock_start",
    "sim_time",
    "path_length",
    "contacts",
    "contact_steps",
    "overlap_pixels",
    "min_clearance",
    "checks_run",
    "error",
]
"""episodes.csv's columns: ``status`` is the challenge's (succeeded, collided, timeout), ``outcome`` qfree's;
``actual_time`` is AT, from the clock's start (``clock_start``, when the robot had moved 0.1 m) to the end
[s]; ``score`` the metric since February 2024 (AT clipped to 2-8 OT), ``score_4ot`` the one before
(4-8 OT)."""
KEY_FIELDS = ("world", "run", "agent")
INT_FIELDS = frozenset({"world", "run", "seed", "contacts", "contact_steps", "overlap_pixels"})
TEXT_FIELDS = frozenset({"agent", "robot", "map", "status", "outcome", "checks_run", "error"})
MAPS = ("none", "exact")
"""What a map-using agent is given: no obstacle (the challenge's robot knows its goal and what its lidar
sees), or every static obstacle of the world (an oracle)."""
STATUSES = barn.STATUSES
SUCCEEDED, COLLIDED, TIMED_OUT = STATUSES
BENCHMARKS = ("barn", "dynabarn")


def outputs(kind: str) -> tuple[tuple[str, str], ...]:
    """What a finished benchmark writes beside ``episodes.csv``, ``sweep.json`` and ``videos/``:
    ``<kind>.md``, ``<kind>.png`` and ``report.html``."""
    return ((kind, ".md"), (kind, ".png"), ("report", ".html"))


@dataclass(frozen=True, slots=True)
class BarnJob:
    """One run: the episode, its world and run, and the world's optimal time."""

    config: EpisodeConfig
    world: int
    run: int
    optimal_time: float
    map: str = "none"
    bag: bool = False
    """Run again with its video, it writes its ROS 2 bag too (:mod:`sim.episode.bag`)."""

    def key(self) -> tuple[str, ...]:
        """The run's key as its CSV cells read (:data:`KEY_FIELDS`)."""
        return (str(self.world), str(self.run), self.config.agent)


def run_seed(seed: int, world: int, run: int) -> int:
    """A run's seed: distinct for every (world, run) of a benchmark's ``seed`` [-]."""
    return seed + run * barn.WORLDS + world


def barn_job(
    scene: Scene,
    world: int,
    run: int,
    agent: str,
    optimal: float,
    seed: int = 0,
    robot: str = "jackal",
    backend: str = "pybullet",
    camera: bool = True,
    control_hz: int = CONTROL_HZ,
    by: str = "qfree benchmark barn",
    map: str = "none",
) -> BarnJob:
    """The job of one run of ``agent`` on a BARN or DynaBARN world's scene under :data:`RULES`; a map-using
    agent is given the map :data:`MAPS` names."""
    if map not in MAPS:
        raise UsageError(f"{by}: --map: {map!r} is not one of {', '.join(MAPS)}")
    if map == "none":
        scene = replace(scene, obstacles=tuple(replace(o, in_map=False) for o in scene.obstacles))
    fields = with_robot(scene, robot, by)
    sigma = robot_spec(fields["robot"]).lidar.sigma if fields["robot"] != "disc" else 0.0
    config = EpisodeConfig(
        **fields,
        agent=agent,
        seed=run_seed(seed, world, run),
        backend=backend,
        control_hz=control_hz,
        max_steps=round((barn.TIME_LIMIT + GRACE) * control_hz),
        geometry=True,
        camera=camera and backend == "pybullet",
        noise=Noise(lidar_sigma=sigma),
        arrival="truth",
        rules=RULES,
        optimum=False,  # OT is the benchmark's
        by=by,
    )
    return BarnJob(config, world, run, optimal, map)


def status_of(outcome: Outcome) -> str:
    """The challenge's word for a run's ending."""
    if outcome == Outcome.SUCCESS:
        return SUCCEEDED
    if outcome == Outcome.COLLISION:
        return COLLIDED
    return TIMED_OUT


def row_of(job: BarnJob, r: EpisodeResult) -> dict:
    """A run's CSV row."""
    p = r.proofs
    started = r.clock_start_s
    actual = None if started is None else round(r.sim_time - started, 6)
    success = r.outcome == Outcome.SUCCESS
    ot = job.optimal_time
    return _named(job) | {
        "status": status_of(r.outcome),
        "outcome": r.outcome,
        "actual_time": actual,
        "score": round(barn.score(success, actual or 0.0, ot), 6),
        "score_4ot": round(barn.score(success, actual or 0.0, ot, floor=barn.OLD_FLOOR), 6),
        "clock_start": None if started is None else round(started, 6),
        "sim_time": round(r.sim_time, 6),
        "path_length": round(r.path_length, 6),
        "contacts": p["contacts"],
        "contact_steps": p["contact_steps"],
        "overlap_pixels": p["overlap_pixels"],
        "min_clearance": None if p["min_clearance_m"] is None else round(p["min_clearance_m"], 6),
        "checks_run": "+".join(p["checks_run"]),
    }


def _named(job: BarnJob) -> dict:
    """The cells that name a run and its world's optimal time."""
    c = job.config
    named = {"world": job.world, "run": job.run, "seed": c.seed, "agent": c.agent, "robot": c.robot}
    named["map"] = job.map
    return named | {"optimal_time": round(job.optimal_time, 6)}


def run_barn_job(job: BarnJob) -> tuple[dict, None, dict]:
    """The worker's part of one run: its row, no video, and which qfree ran it."""
    return row_of(job, run_episode(job.config)), None, identity()


def run_barn_video(job: BarnJob) -> tuple[dict, dict[str, bytes], dict]:
    """The worker's part of a run again with its video: its row, the bytes of its MP4 (``mp4``) and, with
    :attr:`BarnJob.bag`, its bag (``mcap``) (written in a folder of the worker's own, removed there), and
    which qfree ran it."""
    import tempfile

    from sim.benchmarks.report import video_name

    with tempfile.TemporaryDirectory(prefix="qfree-video-") as folder:
        local = Path(folder) / "run.mp4"
        named = _named(job)
        bag_name = Path(video_name(named)).with_suffix(".mcap").name if job.bag else None
        bag = Path(folder) / bag_name if job.bag else None
        r = run_episode(replace(job.config, video=True), local, bag_to=bag, bag_name=bag_name)
        files = {
            kind: path.read_bytes()
            for kind, path in (("mp4", local), ("mcap", bag))
            if path and path.exists()
        }
        return row_of(job, r), files, identity()


def error_row(job: BarnJob, error: str) -> dict:
    """The row of a run that gave no result: its names, outcome ``error`` and the reason."""
    return _named(job) | {"status": "error", "outcome": Outcome.ERROR, "error": error}


@dataclass(frozen=True, slots=True)
class World:
    """A world ready to run: its index, its scene, its optimal time [s] and its difficulty: a BARN world's
    openness [m] (:func:`sim.benchmarks.table.openness`), a DynaBARN world's count of moving obstacles."""

    index: int
    scene: Scene
    optimal_time: float
    difficulty: float
    movers: tuple = ()
    """A DynaBARN world's cylinders (:class:`sim.benchmarks.dynabarn.Mover`), which each run starts at its own
    time."""


@dataclass(frozen=True, slots=True)
class BarnOptions:
    """What ``qfree benchmark barn`` or ``dynabarn`` (``benchmark``) runs: ``runs`` runs of every agent on
    every world."""

    worlds: tuple[World, ...]
    agents: tuple[str, ...] = ("hybrid",)
    runs: int = 10
    seed: int = 0
    robot: str = "jackal"
    backend: str = "pybullet"
    camera: bool = True
    """Run the camera proof on every run (PyBullet)."""
    out: Path = Path("barn-out")
    workers: int = 1
    cluster: str | None = None
    resume: bool = False
    videos: int = 20
    """The runs that did not succeed (collided first) run again with a video, at most this many (PyBullet)."""
    bag: bool = False
    """Each run that is run again with a video writes its ROS 2 bag too, under ``bags/``."""
    benchmark: str = "barn"
    map: str = "none"
    """What a map-using agent is given (:data:`MAPS`)."""
    official: bool = False
    """DynaBARN: the challenge's own worlds, read from its plugins (False: worlds of its distribution)."""

    @property
    def command(self) -> str:
        return f"qfree benchmark {self.benchmark}"

    def __post_init__(self) -> None:
        object.__setattr__(self, "out", Path(self.out))
        if self.benchmark not in BENCHMARKS:
            raise UsageError(f"qfree benchmark: {self.benchmark!r} is not one of {', '.join(BENCHMARKS)}")
        if not self.agents:
            raise UsageError(f"{self.command}: --agents: name at least one agent")
        for a in self.agents:
            if self.agents.count(a) > 1:
                raise UsageError(f"{self.command}: --agents: {a} is named twice")

    def manifest(self) -> dict:
        return {
            "benchmark": self.benchmark,
            "worlds": [[w.index, scene_digest(w.scene), round(w.optimal_time, 6)] for w in self.worlds],
            "agents": list(self.agents),
            "runs": self.runs,
            "seed": self.seed,
            "robot": self.robot,
            "map": self.map,
            "official": self.official,
            "backend": self.backend,
            "camera": self.camera,
            "fields": FIELDS,
        }


def load_worlds(root: Path, which: str) -> tuple[World, ...]:
    """The chosen worlds under ``root`` as scenes with their optimal times, each world's files read once; a
    path file that does not match its world (a reference path through a cylinder, or not from the start's
    side to the goal's) is a one-line error."""
    found = barn.find_worlds(root)
    try:
        chosen = barn.world_list(which, found)
    except ValueError as exc:
        raise UsageError(f"qfree benchmark barn: {exc}") from None
    from sim.benchmarks.table import openness

    worlds = []
    for n in chosen:
        scene = barn.barn_scene(found[n])
        cells = barn.read_path(found[n].path)
        barn.check_path(found[n], scene, cells)
        worlds.append(World(n, scene, barn.optimal_time(cells), openness(scene, cells)))
    return tuple(worlds)


def dynabarn_worlds(which: str, seed: int, root: Path | None = None) -> tuple[World, ...]:
    """The chosen DynaBARN worlds (``all``, or indices 0 to 59 like ``0,20-24``): the challenge's own, read
    from its plugins under ``root`` (a clone of its repository), or without one worlds of its distribution
    drawn from ``seed``; each :class:`World` holds the world with its obstacles where they are at animation
    time 0 (a run starts them at its own time)."""
    try:
        chosen = _indices(which, dynabarn.WORLDS)
    except ValueError as exc:
        raise UsageError(f"qfree benchmark dynabarn: {exc}") from None
    official = dynabarn.official_worlds(root, chosen) if root is not None else {}
    worlds = []
    for n in chosen:
        movers = official[n] if root is not None else dynabarn.world_movers(n, seed)
        scene = dynabarn.movers_scene(f"dynabarn_{n}", movers)
        worlds.append(World(n, scene, dynabarn.OPTIMAL_TIME, float(len(movers)), movers))
    return tuple(worlds)


def _indices(text: str, count: int) -> tuple[int, ...]:
    """``--worlds``: ``all`` or indices below ``count`` (``0,6,10-20``)."""
    if text == "all":
        return tuple(range(count))
    out = barn.indices(text, "all")
    bad = [n for n in out if n >= count]
    if bad or not out:
        raise ValueError(f"--worlds: indices 0 to {count - 1}, got {text!r}")
    return out


@dataclass(frozen=True)
class BarnResult:
    rows: tuple[dict, ...]
    table: str
    ran: int = 0
    resumed: int = 0
    engine: str = ""
    wall_s: float = 0.0
    manifest: dict = field(default_factory=dict, repr=False)

    @property
    def errors(self) -> int:
        return sum(r["outcome"] == Outcome.ERROR for r in self.rows)

    @property
    def exit_code(self) -> int:
        return EXIT_SWEEP_ERRORS if self.errors else EXIT_OK


def run_scene(options: BarnOptions, world: World, run: int) -> Scene:
    """A run's scene: the world's (BARN), or the world with its obstacles started at the run's time in their
    animations (DynaBARN)."""
    if options.benchmark == "barn":
        return world.scene
    t0 = dynabarn.run_start_time(options.seed, world.index, run)
    return dynabarn.movers_scene(f"dynabarn_{world.index}", world.movers, t0)


def jobs_of(options: BarnOptions) -> list[BarnJob]:
    """World by world, run by run, agent by agent."""
    jobs = []
    for w in options.worlds:
        for run in range(options.runs):
            scene = run_scene(options, w, run)
            jobs += [
                barn_job(
                    scene,
                    w.index,
                    run,
                    agent,
                    w.optimal_time,
                    options.seed,
                    options.robot,
                    options.backend,
                    options.camera,
                    by=options.command,
                    map=options.map,
                )
                for agent in options.agents
            ]
    return jobs


def benchmark(options: BarnOptions) -> BarnResult:
    """Run the benchmark: a row appended to ``episodes.csv`` as each run ends; then the runs that did not
    succeed run again with their videos (:attr:`BarnOptions.videos`); at the end the log in canonical order,
    ``<benchmark>.md``, ``<benchmark>.png``, ``report.html`` and ``sweep.json``, renamed into place
    together."""
    from sim.benchmarks.report import report_html
    from sim.benchmarks.table import barn_table, figure  # matplotlib, when the tables are drawn

    out = prepare_dir(options.out)
    jobs = jobs_of(options)
    index = {j.key(): k for k, j in enumerate(jobs)}
    manifest = options.manifest()
    log = Log(output_path(out, "episodes", ".csv"), FIELDS, KEY_FIELDS)

    def record(k: int, result) -> list[str]:
        row = error_row(jobs[k], result.error) if isinstance(result, Failure) else result[0]
        return [csv_line(row, FIELDS)]

    ran = run_logged(
        out,
        manifest,
        "benchmark",
        [log],
        jobs,
        index,
        run_barn_job,
        record,
        workers=options.workers,
        cluster=options.cluster,
        command=options.command,
        resume=options.resume,
        stale=[output_path(out, *f) for f in outputs(options.benchmark)],
    )
    text = ran.text()
    rows = [parse_row(r, INT_FIELDS, TEXT_FIELDS) for r in csv.DictReader(text.splitlines())]
    table = barn_table(rows, options)
    again = _videos(options, jobs, index, rows, out)
    with OutputSet(out) as files:
        files.temp(log.path).write_text(text, newline="")
        difficulty = {w.index: w.difficulty for w in options.worlds}
        kind = options.benchmark
        png = files.temp(output_path(out, kind, ".png"))
        figure(rows, difficulty, png, kind)
        files.temp(output_path(out, kind, ".md")).write_text(table)
        page = report_html(rows, table, png.read_bytes(), manifest, FIELDS, again, out)
        files.temp(output_path(out, "report", ".html")).write_text(page)
        write_state(files, out, manifest, complete=True)
        files.commit()
    return BarnResult(tuple(rows), table, ran.ran, ran.kept, repr(ran.engine), ran.wall_s, manifest)


def _videos(options: BarnOptions, jobs, index, rows, out: Path) -> dict[str, dict]:
    """Run again, with a video, the first :attr:`BarnOptions.videos` runs that did not succeed (collided
    first), on the benchmark's engine; each MP4 under ``out/videos/`` (all or nothing). A video's name to the
    row of the run that recorded it."""
    from sim.benchmarks.report import failed_order, video_name
    from sim.experiments.engines import engine, logged

    if options.backend != "pybullet" or options.videos <= 0:
        return {}
    chosen = failed_order(rows)[: options.videos]
    if not chosen:
        return {}
    redo = [jobs[index[(str(r["world"]), str(r["run"]), r["agent"])]] for r in chosen]
    if options.bag:
        redo = [replace(j, bag=True) for j in redo]
    folder = prepare_dir(out / "videos", "--out (videos)")
    bags = prepare_dir(out / "bags", "--out (bags)") if options.bag else None
    again: dict[str, dict] = {}

    def record(k: int, result) -> None:
        if isinstance(result, Failure) or "mp4" not in result[1]:
            return
        row = parse_row(
            next(csv.DictReader([",".join(FIELDS), csv_line(result[0], FIELDS)])), INT_FIELDS, TEXT_FIELDS
        )
        name = video_name(row)
        if bags is not None and "mcap" in result[1]:
            with OutputSet(bags) as bag:
                bag.temp(bags / Path(name).with_suffix(".mcap").name).write_bytes(result[1]["mcap"])
                bag.commit()
        with OutputSet(folder) as clip:
            clip.temp(folder / name).write_bytes(result[1]["mp4"])
            clip.commit()
        again[name] = row

    runner = engine(options.workers, options.cluster, options.command)
    try:
        logged(run_barn_video, redo, runner, range(len(redo)), 0, record, options.command)
    finally:
        runner.close()
    return again


def world_means(rows, agent: str, column: str, when=lambda r: True) -> dict[int, float]:
    """Each world's mean of ``column`` over the agent's runs that ``when`` keeps (a world it kept none of is
    absent)."""
    by: dict[int, list[float]] = {}
    for r in rows:
        if r["agent"] == agent and r["outcome"] != Outcome.ERROR and when(r):
            by.setdefault(r["world"], []).append(float(r[column]))
    return {n: math.fsum(v) / len(v) for n, v in sorted(by.items())}


def interval(values, resamples: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """The 95 % bootstrap percentile interval of the mean of ``values`` (seeded: the same values, the same
    interval)."""
    v = np.asarray(values, float)
    if len(v) < 2:
        return (float(v.mean()), float(v.mean())) if len(v) else (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    means = v[rng.integers(0, len(v), (resamples, len(v)))].mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return float(lo), float(hi)
