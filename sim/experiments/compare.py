"""``qfree compare``: every agent on every scene (paired), episodes.csv, summary.md, charts, MP4s.

Outcomes: ``success``, ``timeout``, ``loop`` (Bug0 back at an earlier hit point), ``declared_unreachable``,
``no_path`` (the planned agent's planner found none), ``collision`` (stuck in contact for 5 s).

Bug bounds (Lumelsky & Stepanov 1987), for a robot that passes between two bodies only where its half-width
plus margin fits and follows boundaries at up to ``follow_distance``: the obstacles it meets are the connected
parts of the bodies grown by that half-width, nearest to its hit points; p_i bounds the walk around one (its
ring's length, plus 2 pi times the extra following distance for an outer ring) and n_i is the number of times
the M-line crosses its ring (:func:`met_rings`). Bug1: length <= D + 1.5 sum p_i; Bug2: length <= D + 0.5
sum n_i p_i.

Success rates carry a 95 % Wilson interval; SPL follows Anderson et al. 2018.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field, replace
from pathlib import Path

from planner.errors import UsageError
from planner.perturb import describe
from planner.plan import DISC_CSPACE
from planner.scene import Scene, load_scene, printable, scene_digest
from sim.agents.base import localised_problem
from sim.constants import CONTROL_HZ, EXIT_OK, EXIT_SWEEP_ERRORS, LIDAR_RANGE, Outcome
from sim.episode.config import robot_problem, with_robot
from sim.experiments.engines import Failure, csv_line, run_job
from sim.experiments.report import report_html
from sim.experiments.rows import FIELDS, KEY_FIELDS, Job, drawn, error_row, job, key_of, parse_row
from sim.experiments.runner import Log, run_logged, write_state
from sim.experiments.summary import charts, summary
from sim.output.files import OutputSet, output_path, prepare_dir

OUTPUTS = (("summary", ".md"), ("compare", ".png"), ("report", ".html"))
"""The files a sweep writes when it ends, beside its log (``episodes.csv``) and state (``sweep.json``)."""


@dataclass(frozen=True, slots=True)
class CompareOptions:
    """What ``qfree compare`` runs: every agent on every scene, paired, and where it writes.

    Checked when built (one line, a :class:`~planner.errors.UsageError`): known agents, none twice, at least
    one scene, robots the agents can drive, no two episodes with one key."""

    agents: tuple[str, ...]
    scenes: tuple[tuple[str, Scene, int], ...]
    """(family, scene, seed) of each scene (the family is ``bundled`` or ``file`` for named scenes)."""
    out: Path = Path("compare-out")
    backend: str = "pybullet"
    control_hz: int = CONTROL_HZ
    lidar_range: float = LIDAR_RANGE
    max_steps: int | None = None
    """Every episode ends after this many control steps (None: a bounded agent, Bug1, Bug2 or planned, at
    the limit its path bound gives, :mod:`sim.episode.budget`; any other at 300 s)."""
    perturb: tuple = ()
    """Perturbations (:func:`planner.perturb.parse_ops`) of every scene, each seeded by its scene's seed."""
    cspace: str = DISC_CSPACE
    video: bool = True
    """Record each episode's MP4 under ``out/videos/``."""
    bag: bool = False
    """Record each episode as a ROS 2 bag under ``out/bags/`` (:mod:`sim.episode.bag`)."""
    workers: int = 1
    """Worker processes of the crash-safe pool (unused with ``cluster``)."""
    cluster: str | None = None
    """A Dask cluster: ``local:K`` or a scheduler's ``tcp://HOST:PORT``."""
    resume: bool = False
    """Keep the episodes already in ``out``'s log (the same sweep) and run the rest."""
    robot: str = "disc"
    """The robot every episode drives (:data:`sim.world.spec.PROFILES`; ``disc``: each scene's own), with
    its footprint, limits and lidar (whose range replaces ``lidar_range``)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "out", Path(self.out))  # a str is a path too
        object.__setattr__(self, "agents", tuple(self.agents))
        if not self.agents:
            raise UsageError("qfree compare: --agents: name at least one agent")
        for a in self.agents:
            problem = localised_problem(a)
            if problem:
                raise UsageError(f"qfree compare: --agents: {problem}")
            if self.agents.count(a) > 1:
                raise UsageError(f"qfree compare: --agents: {a} is named twice")
        if not self.scenes:
            raise UsageError("qfree compare: --scenes: name at least one scene")
        if self.robot != "disc" and self.lidar_range != LIDAR_RANGE:
            raise UsageError(
                "qfree compare: --lidar-range and --robot both give the lidar's range: the robot's lidar is "
                "its profile's; give one"
            )
        for _, scene, _ in self.scenes:
            problem = robot_problem(scene, "qfree compare")
            if problem:
                raise UsageError(problem)
            with_robot(scene, self.robot, "qfree compare")  # one line if it cannot drive or fit

    @classmethod
    def of_family(cls, family: str, episodes: int, seed: int, **options) -> CompareOptions:
        """``episodes`` scenes of a generated family, the i-th drawn with seed ``seed + i``, those a ``robot``
        profile does not fit passed over (:func:`~sim.experiments.rows.drawn`)."""
        robot = options.get("robot", "disc")
        scenes = drawn(family, episodes, seed, robot, "qfree compare")
        return cls(scenes=tuple((family, scene, seed + i) for i, scene in scenes), **options)

    @classmethod
    def of_scenes(cls, names, seed: int = 0, **options) -> CompareOptions:
        """Bundled scenes or scene files by name or path, each with ``seed``."""
        scenes = tuple(
            ("bundled" if "/" not in s and not s.endswith(".json") else "file", load_scene(s), seed)
            for s in names
            if s
        )
        return cls(scenes=scenes, **options)

    def manifest(self) -> dict:
        """What decides the sweep's rows, as ``sweep.json`` holds it (``--resume`` refuses another's)."""
        return {
            "agents": list(self.agents),
            "scenes": [[fam, scene.name, seed, scene_digest(scene)] for fam, scene, seed in self.scenes],
            "backend": self.backend,
            "control_hz": self.control_hz,
            "max_steps": self.max_steps,
            "time_limit": "theory" if self.max_steps is None else "fixed",
            "lidar_range": self.lidar_range,
            "perturb": describe(tuple(self.perturb)),
            "cspace": self.cspace,
            "video": self.video,
            "fields": FIELDS,
            "robot": self.robot,
        } | ({"bag": True} if self.bag else {})


@dataclass(frozen=True)
class Sweep:
    """What a comparison gave: its rows (``episodes.csv``'s order, typed), its summary table, what ran."""

    rows: tuple[dict, ...]
    summary: str
    """``summary.md``'s text."""
    manifest: dict = field(repr=False)
    ran: int = 0
    """Episodes run by this call [-]."""
    resumed: int = 0
    """Episodes kept from an earlier run of the same sweep [-]."""
    engine: str = ""
    wall_s: float = 0.0

    @property
    def errors(self) -> int:
        """Episodes that gave no result (outcome ``error``) [-]."""
        return sum(r["outcome"] == Outcome.ERROR for r in self.rows)

    @property
    def exit_code(self) -> int:
        return EXIT_SWEEP_ERRORS if self.errors else EXIT_OK


def jobs_of(options: CompareOptions, videos: Path | None, bags: Path | None = None) -> list[Job]:
    """One job per (scene, agent), scenes then agents; its video under ``videos`` (None: no video), its bag
    under ``bags`` (None: no bag)."""
    jobs = []
    for family, scene, seed in options.scenes:
        for a in options.agents:
            video = None if videos is None else output_path(videos, f"{scene.name}-{a}", ".mp4")
            bag = None if bags is None else output_path(bags, f"{scene.name}-{a}", ".mcap")
            made = job(
                a,
                scene,
                family,
                seed,
                options.backend,
                video,
                options.max_steps,
                options.control_hz,
                perturb=options.perturb,
                lidar_range=options.lidar_range,
                cspace=options.cspace,
                time_limit="theory" if options.max_steps is None else "fixed",
                robot=options.robot,
            )
            jobs.append(made if bag is None else replace(made, bag=bag))
    return jobs


def _kept(j: Job) -> bool:
    """Whether a logged episode's files are all still there (else ``--resume`` runs it again)."""
    return all(Path(str(f)).exists() for f in (j.video, j.bag) if f is not None)


def compare(options: CompareOptions) -> Sweep:
    """Run the sweep: one crash-safe, resumable task an episode (:func:`sim.experiments.engines.sweep`), a
    row appended to ``episodes.csv`` as each finishes; at the end the log in canonical order, ``summary.md``,
    ``compare.png``, ``report.html`` and ``sweep.json``, renamed into place together."""
    out = prepare_dir(options.out)
    videos = prepare_dir(out / "videos", "--out (videos)") if options.video else None
    bags = prepare_dir(out / "bags", "--out (bags)") if options.bag else None
    jobs = jobs_of(options, videos, bags)
    index: dict[tuple, int] = {}
    for k, j in enumerate(jobs):
        if index.setdefault(key_of(j), k) != k:
            raise UsageError(
                f"qfree compare: --scenes: two scenes are named {printable(repr(j.config.world.name))}"
                f" (an episode is keyed by family, scene, seed, agent and map error)"
            )
    manifest = options.manifest()
    log = Log(output_path(out, "episodes", ".csv"), FIELDS, KEY_FIELDS)

    def record(k: int, result) -> list[str]:
        if isinstance(result, Failure):
            row, blobs = error_row(jobs[k], result.error), {}
        else:
            row, blobs, _ = result
        for kind, folder, final in (("mp4", videos, jobs[k].video), ("mcap", bags, jobs[k].bag)):
            if kind in blobs and folder is not None:  # the files first: a row has its video and bag
                with OutputSet(folder) as clip:
                    clip.temp(Path(str(final))).write_bytes(blobs[kind])
                    clip.commit()
        return [csv_line(row, FIELDS)]

    ran = run_logged(
        out,
        manifest,
        "sweep",
        [log],
        jobs,
        index,
        run_job,
        record,
        workers=options.workers,
        cluster=options.cluster,
        command="qfree compare",
        resume=options.resume,
        keep=None if videos is None and bags is None else lambda k: _kept(jobs[k]),  # a lost video reruns
        stale=[output_path(out, *f) for f in OUTPUTS],
    )
    text = ran.text()
    rows = [parse_row(r) for r in csv.DictReader(text.splitlines())]
    table = summary(rows)
    with OutputSet(out) as files:
        files.temp(log.path).write_text(text, newline="")
        chart = files.temp(output_path(out, "compare", ".png"))
        charts(rows, chart)
        files.temp(output_path(out, "summary", ".md")).write_text(table)
        files.temp(output_path(out, "report", ".html")).write_text(
            report_html(rows, table, chart.read_bytes(), manifest, [j.video for j in jobs], out)
        )
        write_state(files, out, manifest, complete=True)
        files.commit()
    return Sweep(
        rows=tuple(rows),
        summary=table,
        manifest=manifest,
        ran=ran.ran,
        resumed=ran.kept,
        engine=repr(ran.engine),
        wall_s=ran.wall_s,
    )
