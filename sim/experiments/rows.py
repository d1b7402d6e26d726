"""One CSV row per episode: its columns, the job that runs it, and the measures that need the episode's
geometry (the Bug bounds, the lost cow's search ratio).

Bug bounds (Lumelsky & Stepanov 1987), for a robot that passes between two bodies only where its half-width
plus margin fits and follows boundaries at up to ``follow_distance``: the obstacles it meets are the connected
parts of the bodies grown by that half-width, nearest to its hit points; p_i bounds the walk around one (its
ring's length, plus 2 pi times the extra following distance for an outer ring) and n_i is the number of times
the M-line crosses its ring (:func:`sim.episode.budget.met_rings`). Bug1: length <= D + 1.5 sum p_i; Bug2:
length <= D + 0.5 sum n_i p_i. SPL follows Anderson et al. 2018.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.errors import UsageError
from planner.generate import generate_scene
from planner.perturb import describe
from planner.perturb import perturb as apply
from planner.plan import DISC_CSPACE
from planner.scene import Scene
from sim.agents import AgentConfig, Body
from sim.agents.base import LOCALISED, split_localised
from sim.agents.guard import body_relative
from sim.constants import CONTROL_HZ, LIDAR_RANGE, SWEEP_VIDEO_SIZE, Outcome
from sim.episode.budget import bounds_hold, bug_bounds, met_rings  # noqa: F401  (met_rings: re-exported)
from sim.episode.config import EpisodeConfig, with_robot
from sim.episode.loop import EpisodeResult, run_episode
from sim.output.files import OutputSet
from sim.world.noise import Noise

FIELDS = [
    "family",
    "scene",
    "seed",
    "map_error",
    "agent",
    "robot",
    "outcome",
    "path_length",
    "optimal_length",
    "path_ratio",
    "spl",
    "contacts",
    "contact_steps",
    "overlap_pixels",
    "min_clearance",
    "checks_run",
    "near_time",
    "first_motion",
    "replans",
    "sim_time",
    "steps",
    "bug1_bound",
    "bug1_bound_held",
    "bug2_bound",
    "bug2_bound_held",
    "search_ratio",
    "error",
]
"""The CSV's columns. ``min_clearance`` is the exact geometric clearance of the footprint over the episode
[m], signed (negative: an overlap); ``overlap_pixels`` is empty when no video (camera) was recorded;
``search_ratio`` is the lost cow's W/|x| on a long-wall scene (:func:`wall_search`), else empty; ``error`` is
the one-line reason of an episode whose outcome is ``error`` (it raised, or its worker died, twice)."""


KEY_FIELDS = ("family", "scene", "seed", "agent", "map_error")
"""The columns that name an episode: one row each in a sweep, the key ``--resume`` skips by."""


INT_FIELDS = frozenset({"seed", "contacts", "contact_steps", "overlap_pixels", "replans", "steps"})


BOOL_FIELDS = frozenset({"bug1_bound_held", "bug2_bound_held"})


TEXT_FIELDS = frozenset({"family", "scene", "map_error", "agent", "robot", "outcome", "checks_run", "error"})


@dataclass(frozen=True, slots=True)
class Job:
    """One row of a sweep: an episode, the family it was drawn from, and where its video goes."""

    config: EpisodeConfig
    family: str
    map_error: str = ""
    """The perturbations that made the scene's map wrong (``""``: the map is the world)."""
    video: Path | None = None
    """Where the episode's MP4 is written (None: no video)."""
    trace_memory: bool = False
    """Trace its memory (:func:`sim.episode.loop.run_episode`'s ``trace_memory``: the same episode, slower
    act() calls)."""
    bag: Path | None = None
    """Where the episode's ROS 2 bag is written (:mod:`sim.episode.bag`; None: no bag)."""


DRAWS = 10
"""How many scenes of a family a sweep with a ``robot`` profile draws at most for each it runs [-]."""


def drawn(family: str, episodes: int, seed: int, robot: str, by: str) -> list[tuple[int, Scene]]:
    """The first ``episodes`` scenes of a generated family that ``robot`` fits (:func:`fits`: a family's
    starts and goals are drawn for qfree's disc), each with its draw's index (drawn with seed ``seed + i``);
    the others are passed over, the next drawn in their place, up to :data:`DRAWS` times ``episodes`` draws
    (a :class:`~planner.errors.UsageError` naming ``by`` if too few fit). The disc takes every scene
    drawn."""
    scenes: list[tuple[int, Scene]] = []
    i = 0
    while len(scenes) < episodes:
        if i >= DRAWS * episodes:
            raise UsageError(
                f"{by}: --robot {robot}: it fits (start and goal, with the margin) only "
                f"{len(scenes)} of {i} {family} scenes drawn from seed {seed}"
            )
        scene = generate_scene(family, seed, i)
        if robot == "disc" or fits(scene, robot):
            scenes.append((i, scene))
        i += 1
    return scenes


def fits(scene: Scene, robot: str) -> bool:
    """Whether ``robot`` fits the scene: at its start (:func:`~sim.episode.config.with_robot`), and at its
    start and goal with the scene's margin, as the footprint planner holds it to (its plan is not an invalid
    start or goal; a scene with no way through is kept: that is an outcome)."""
    from planner.plan import Status
    from planner.rotation import plan_footprint

    try:
        world = with_robot(scene, robot, "the draw")["world"]
    except UsageError:
        return False
    if world.footprint is None:
        return True
    plan = plan_footprint(world.as_map(), world.footprint, world.goal_heading)
    return plan.status not in (Status.INVALID_START, Status.INVALID_GOAL)


def job(
    agent: str,
    scene: Scene,
    family: str,
    seed: int,
    backend: str = "pybullet",
    video: Path | None = None,
    max_steps: int | None = None,
    control_hz: int = CONTROL_HZ,
    agent_settings: tuple = (),
    perturb: tuple = (),
    lidar_range: float = LIDAR_RANGE,
    cspace: str = DISC_CSPACE,
    time_limit: str = "fixed",
    robot: str = "disc",
) -> Job:
    """A :class:`Job` of one agent on one scene, its map perturbed by ``perturb`` (seeded by ``seed``); an
    agent named with ``+loc`` (``planned+loc``) localises on its map. A ``robot`` profile other than
    ``disc`` brings its footprint, limits and lidar (its range, not ``lidar_range``)."""
    agent, localize = split_localised(agent)
    if perturb:
        scene = apply(scene, tuple(perturb), seed)
    fields = with_robot(scene, robot, "qfree compare")
    config = EpisodeConfig(
        **{"lidar_range": lidar_range} | fields,
        agent=agent,
        seed=seed,
        backend=backend,
        control_hz=control_hz,
        max_steps=max_steps,
        geometry=True,
        video=video is not None,
        size=SWEEP_VIDEO_SIZE,
        agent_settings=tuple(agent_settings),
        noise=Noise.from_ops(perturb),
        perturb=describe(tuple(perturb)),
        cspace=cspace,
        localize=localize,
        time_limit=time_limit,
        by="qfree compare",
    )
    return Job(config, family, describe(tuple(perturb)), video)


def episode_row(job: Job) -> dict:
    """One episode of one agent through :func:`sim.episode.loop.run_episode`; returns its CSV row (and writes
    its MP4, all or nothing, if the job has a video)."""
    return row_of(job, episode(job))


def episode(job: Job) -> EpisodeResult:
    """One episode of one agent (its MP4 and its bag written all or nothing if the job has them)."""
    if job.video is None and job.bag is None:
        return run_episode(job.config, trace_memory=job.trace_memory)
    with OutputSet(Path(job.video or job.bag).parent) as files:
        video = None if job.video is None else files.temp(Path(job.video))
        bag = None if job.bag is None else files.temp(Path(job.bag))
        name = None if job.bag is None else Path(job.bag).name
        r = run_episode(job.config, video, trace_memory=job.trace_memory, bag_to=bag, bag_name=name)
        files.commit()
    return r


def row_of(job: Job, r: EpisodeResult) -> dict:
    """The CSV row of an episode's result."""
    spec = job.config
    optimal, path = r.optimal_length, r.path_length
    p = r.proofs
    row = {
        "family": job.family,
        "scene": spec.world.name,
        "seed": spec.seed,
        "map_error": job.map_error,
        "agent": spec.agent + (LOCALISED if spec.localize else ""),
        "robot": spec.robot,
        "outcome": r.outcome,
        "path_length": round(path, 6),
        "optimal_length": None if optimal is None else round(optimal, 6),
        "path_ratio": None if not (r.success and optimal) else round(path / optimal, 6),
        "spl": (round(optimal / max(path, optimal), 6) if r.success and optimal else 0.0),
        "contacts": p["contacts"],
        "contact_steps": p["contact_steps"],
        "overlap_pixels": p["overlap_pixels"],
        "min_clearance": None if p["min_clearance_m"] is None else round(p["min_clearance_m"], 6),
        "checks_run": "+".join(p["checks_run"]),
        "near_time": round(r.near_s, 3),
        "first_motion": None if r.first_motion_s is None else round(r.first_motion_s, 3),
        "replans": r.agent_stats.get("replans"),
        "sim_time": round(r.sim_time, 3),
        "steps": r.steps,
    }
    settings = dict(spec.agent_settings)
    made = AgentConfig(body=Body(footprint=spec.world.footprint))
    cfg = made.with_overrides(settings | body_relative(made, settings))  # the following distance it drove
    met = r.hits + r.walked[::10]  # the points of the boundaries followed
    world = spec.world.as_world()
    still = bounds_hold(world, spec.noise.odom_sigma)
    b1, b2 = bug_bounds(world, met, cfg.follow.follow_distance, world.robot_radius + cfg.scan.pass_margin)
    row["bug1_bound"] = round(b1, 6) if spec.agent == "bug1" and still else None
    row["bug1_bound_held"] = (path <= b1) if spec.agent == "bug1" and r.success and still else None
    row["bug2_bound"] = round(b2, 6) if spec.agent == "bug2" and still else None
    row["bug2_bound_held"] = (path <= b2) if spec.agent == "bug2" and r.success and still else None
    search = wall_search(world, r.trajectory)
    row["search_ratio"] = None if search is None else round(search[0] / search[1], 6)
    return row


LONG_WALL_BAND = 0.8
"""On a long-wall scene the search begins at the first trajectory row this near the wall's face [m]."""


def wall_search(world: Scene, trajectory) -> tuple[float, float] | None:
    """The lost cow's (W, |x|) on a long-wall scene: W is the walk along the wall (the sum of |dx| over the
    trajectory's rows) from the first row within ``LONG_WALL_BAND`` of the wall's face until the first row
    whose x has reached the opening's near edge, x that edge's offset from the start's foot point. None for
    another scene, or a trajectory that never reached the opening along the wall."""
    from planner.generate import long_wall_gate

    names = {o.name for o in world.obstacles}
    if not {"fence_a", "fence_b"} <= names or not trajectory:
        return None
    gate = long_wall_gate(world)
    face = min(y for o in world.obstacles if o.name == "fence_a" for _, y in o.vertices)
    foot = world.start[0]
    rows = np.asarray(trajectory, float)
    near = np.flatnonzero(rows[:, 2] >= face - LONG_WALL_BAND)
    if not len(near):
        return None
    rows = rows[near[0] :]
    reached = np.flatnonzero(math.copysign(1.0, gate) * (rows[:, 1] - foot) >= abs(gate))
    if not len(reached) or np.any(rows[: reached[0] + 1, 2] > face):  # along the wall, not round its back
        return None
    walk = float(np.sum(np.abs(np.diff(rows[: reached[0] + 1, 1]))))
    return walk, abs(gate)


def error_row(job: Job, error: str) -> dict:
    """The row of an episode that gave no result: its key, outcome ``error`` and the reason."""
    spec = job.config
    return {
        "family": job.family,
        "scene": spec.world.name,
        "seed": spec.seed,
        "map_error": job.map_error,
        "agent": spec.agent + (LOCALISED if spec.localize else ""),
        "robot": spec.robot,
        "outcome": Outcome.ERROR,
        "error": error,
    }


def parse_row(
    values: dict[str, str], ints: frozenset[str] = INT_FIELDS, texts: frozenset[str] = TEXT_FIELDS
) -> dict:
    """A row read back from episodes.csv with its types: what :func:`row_of` made (empty cells are None;
    ``ints``: the whole-number columns, ``texts`` the text ones; any other is a number, or a truth value
    in :data:`BOOL_FIELDS`)."""
    row: dict = {}
    for f, v in values.items():
        if f in texts:
            row[f] = v
        elif v == "":
            row[f] = None
        elif f in ints:
            row[f] = int(v)
        elif f in BOOL_FIELDS:
            row[f] = v == "True"
        else:
            row[f] = float(v)
    return row


def key_of(job: Job) -> tuple[str, ...]:
    """An episode's key as its CSV cells read (:data:`KEY_FIELDS`)."""
    spec = job.config
    agent = spec.agent + (LOCALISED if spec.localize else "")
    return (job.family, spec.world.name, str(spec.seed), agent, job.map_error)
