"""The one episode loop: any registered agent, in the env, with the proofs of Q_free recorded.

``qfree run``, ``qfree compare`` and the tests all run episodes here. An episode has two scenes: the
**world** (what PyBullet, or the kinematic double, simulates, and what the proofs check against) and the
**map** (what a map-using agent such as ``planned`` is given). Here they are two values that may differ; by
default the map is the world.

The loop: make the env on the world with the proofs asked for, reset it with the seed, give the agent the
first observation (and the map if it uses one), then step until the env ends the episode (``success``,
``collision``, ``timeout``) or the agent declares (``loop``, ``declared_unreachable``, ``no_path``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planner.scene import Scene
from sim.agents import REGISTRY, AgentConfig, Body, Given, make_agent, work
from sim.agents.base import believes_arrived
from sim.agents.guard import body_relative
from sim.agents.localise import Localised
from sim.constants import Outcome
from sim.env.nav import NavEnv
from sim.episode.budget import CAP_S, Budget, bounds_hold
from sim.episode.config import EpisodeConfig
from sim.episode.observe import (
    Decision,
    End,
    LocaliserError,
    MemoryTrace,
    Progress,
    Samples,
    Start,
    Step,
    Video,
)
from sim.episode.think import Clock, model_seconds
from sim.output.video import Mp4Writer
from sim.proofs.clearance import clearances
from sim.world.bumper import Bumper
from sim.world.lidar import LidarConfig


@dataclass(slots=True)
class EpisodeResult:
    agent: str
    outcome: Outcome
    steps: int
    sim_time: float
    """Simulated time [s]."""
    path_length: float
    """Length driven [m] (sum of the control-step displacements)."""
    optimal_length: float | None
    """L*: the world's visibility-graph optimum for the robot's radius + margin [m]."""
    final_distance: float
    proofs: dict
    """:meth:`NavEnv.proof_report`: checks_run, contacts, contact_steps, contact_events, min_clearance_m,
    overlap_pixels, frames_checked."""
    trajectory: list[list[float]]
    """One row [t, x, y, theta] per control step, the first at reset [s, m, m, rad]."""
    control_hz: int
    waypoints: list[tuple[float, float]] = field(default_factory=list)
    """The planned agent's path (empty for an agent without one)."""
    hits: list[tuple[float, float]] = field(default_factory=list)
    walked: list[tuple[float, float]] = field(default_factory=list)
    agent_stats: dict = field(default_factory=dict)
    """What the agent reports of itself (``stats()``, if it has one: the hybrid's replans)."""
    first_motion_s: float | None = None
    """Simulated time of the first non-zero action [s] (None: it never moved); with thinking charged, when
    that command was ready."""
    near_s: float = 0.0
    """Simulated time spent within 0.1 m of an obstacle or wall (exact clearance at each control step) [s]."""
    noise: dict | None = None
    """What the spec's noise drew (:meth:`NavEnv.noise_report`), None without noise."""
    timing: dict = field(default_factory=dict)
    """Wall-clock figures (machine-dependent, kept out of every deterministic output): ``reset_ms`` (the
    agent's reset), ``first_motion_ms`` (reset until the first non-zero action), ``act_ms`` (every
    ``act()``), ``act_cpu_ms`` (the CPU time of the thread in every ``act()``), with ``trace_memory``
    ``peak_bytes`` (the most Python memory one call of the agent, its reset or an ``act()``, held at once
    above what was allocated when it began: :mod:`tracemalloc`) and, with ``think="measured"``,
    ``decisions``: each decision's cost [s] and the work it counted (:mod:`sim.agents.work`;
    ``scripts/calibrate_think.py`` fits the model to them)."""
    state_bytes: int = 0
    """The most memory the agent held between decisions, sampled every
    :data:`sim.agents.state.EVERY` decisions and at the end [B] (:func:`sim.agents.state.state_bytes`)."""
    look_ahead_m: float = 0.0
    """The farthest point of a path it committed to, from where it stood, over the same samples [m]."""
    time_limit_s: float | None = None
    """With ``time_limit="theory"`` and an agent whose algorithm bounds its path: the limit its bound gave at
    the end [s] (:mod:`sim.episode.budget`; None: the fixed limit)."""
    localisation: dict | None = None
    """With ``localize``: the filter's ``particles``, sensor ``updates``, and its position error against the
    true pose after every control step (``error_m``, rounded to 0.1 mm) with its ``median_m``, ``p95_m`` and
    ``max_m`` [m]."""
    declared: dict | None = None
    """Where the agent declared its arrival (``arrival="declared"``): ``t_s`` [s] and the true pose's
    ``true_distance_m`` from the goal then [m]; None: it did not declare."""
    clock_start_s: float | None = 0.0
    """When the rules' clock started (:attr:`sim.env.nav.Rules.clock_from`: the BARN Challenge's, once the
    robot had moved 0.1 m) [s]; 0 under qfree's rules; None: it never started."""
    think: dict | None = None
    """With thinking charged (``config.think``, :mod:`sim.episode.think`): its mode, decisions, total cost
    [s], the share of the episode spent thinking, and the p50, p99 and largest decision cost [s]."""

    @property
    def success(self) -> bool:
        return self.outcome == Outcome.SUCCESS

    @property
    def passed(self) -> bool:
        """Reached the goal and every proof that ran holds: no contact, no overlap pixel, clearance >= 0."""
        p = self.proofs
        return (
            self.success
            and p["contacts"] == 0
            and (p["overlap_pixels"] in (None, 0))
            and (p["min_clearance_m"] is None or p["min_clearance_m"] >= 0)
        )


BUMP_FOLLOW = 0.03
"""An agent with a bump ring follows a boundary this far beyond its skirt (Bug0, Bug1 and Bug2 on two seeds
of ``convex-sparse`` and ``concave-traps``, kinematic: 9 of 12 goals, against 6 of 12 following at the
lidar's 0.42 m from the centre) [m]."""


def arrived(agent, obs: dict, cfg: AgentConfig) -> bool:
    """Whether ``agent`` declares its arrival on ``obs``: its own ``arrived`` (an agent that keeps its own
    estimate of its pose), else what its odometry says (:func:`sim.agents.base.believes_arrived`, with the
    ``cfg`` it was made with: an agent of the bare protocol has no ``cfg`` of its own)."""
    own = getattr(agent, "arrived", None)
    return bool(own(obs)) if own is not None else believes_arrived(obs, cfg.body)


def agent_config(env: NavEnv, config: EpisodeConfig) -> AgentConfig:
    """The agent's body, sensor and rates from the env, with the config's overrides."""
    body = Body(
        radius=config.world.robot_radius,
        footprint=config.world.footprint,
        angles=tuple(env.sensed_angles.tolist()),
        range_max=env.sensed_range(config.world.robot_radius),
        lidar_mount=env.lidar.mount if env.bumper is None else (0.0, 0.0),
        sensor=config.sensor,
        max_speed=env.limits.max_speed,
        max_omega=env.limits.max_omega,
        max_accel=env.robot.limits.max_accel,
        dt=env.dt,
        goal_tolerance=env.limits.goal_tolerance,
        goal_heading=config.world.goal_heading if config.world.footprint is not None else None,
        heading_tolerance=env.limits.heading_tolerance,
    )
    touch = {}
    if config.sensor == "bump":  # the boundary is followed at the skirt, where the switches feel it
        touch = {"follow_distance": Bumper().skirt(config.world.robot_radius) + BUMP_FOLLOW}
    settings = {"cspace": config.cspace} | touch | dict(config.agent_settings)
    made = AgentConfig(body=body)
    return made.with_overrides(settings | body_relative(made, settings))


def run_episode(
    config: EpisodeConfig,
    video_to: Path | None = None,
    progress=None,
    trace_memory: bool = False,
    observers=(),
    bag_to: Path | None = None,
    bag_name: str | None = None,
) -> EpisodeResult:
    """Run one episode; ``progress`` (optional) is called with the simulated time after every step.

    With ``config.video`` the MP4 is written to ``video_to``, complete when this returns, and removed if it
    raises; with ``bag_to`` a ROS 2 bag of the episode is written there the same way
    (:class:`sim.episode.bag.Bag`; ``bag_name``: the file's name once renamed into place, which the bag
    records). With ``trace_memory``, :mod:`tracemalloc` traces the episode from just
    before the agent's reset and ``timing["peak_bytes"]`` is the most one call of the agent (its reset or an
    act()) held at once above what was allocated when the call began (the episode is the same; its act()
    times are not: tracing slows Python's allocations). ``observers``: more
    :class:`~sim.episode.observe.EpisodeObserver` s, told of the episode after qfree's own.
    """
    if config.video and video_to is None:
        raise ValueError("run_episode: the config records a video: say where it goes (video_to)")
    kinematic_video = config.video and config.backend != "pybullet"
    video = None
    if config.video:
        fps = config.fps if not kinematic_video else config.control_hz
        video = Video(Mp4Writer(video_to, config.size, fps), render=kinematic_video)
    bounded = (
        config.time_limit == "theory"
        and Budget.applies(config.agent)
        and bounds_hold(config.world.as_world(), config.noise.odom_sigma)
    )
    max_steps = round(CAP_S * config.control_hz) if bounded else config.max_steps  # the bound ends it sooner
    watch = _Watch(
        memory=MemoryTrace() if trace_memory else None,
        samples=Samples(),
        errors=LocaliserError() if config.localize else None,
    )
    told = [o for o in (watch.memory, video, watch.samples, watch.errors) if o is not None]
    if progress is not None:
        told.append(Progress(progress))
    if bag_to is not None:
        from sim.episode.bag import Bag  # rosbags is imported only by a run that writes a bag

        told.append(Bag(bag_to, bag_name))
    told.extend(observers)
    env = _env_of(config, None if video is None else video.sink, kinematic_video, max_steps)
    try:
        return _Episode(config, env, bounded, told, watch).run()
    except BaseException:
        for observer in told:
            observer.aborted()
        raise
    finally:
        env.close()


@dataclass(slots=True)
class _Watch:
    """qfree's own observers whose findings are fields of the :class:`EpisodeResult`."""

    memory: MemoryTrace | None
    samples: Samples
    errors: LocaliserError | None


def _env_of(config: EpisodeConfig, sink, kinematic_video: bool, max_steps: int | None) -> NavEnv:
    """The env an episode runs in: the true world, the config's sensors, backend, proofs and noise; its
    camera's frames go to ``sink`` (PyBullet), or it renders them for the video to write (kinematic)."""
    return NavEnv(
        scene=config.world.as_world(),
        lidar=None
        if config.sensor == "bump"
        else LidarConfig(rays=config.lidar_rays, range_max=config.lidar_range, fov=config.lidar_fov),
        bumper=Bumper() if config.sensor == "bump" else None,
        backend=config.backend,
        render_mode="rgb_array" if kinematic_video else None,
        size=config.size,
        max_steps=max_steps,
        control_hz=config.control_hz,
        proofs=config.proofs,
        fps=config.fps,
        frame_sink=sink,
        noise=config.noise,
        cspace=config.cspace,
        label=f"{config.world.name} [{config.agent}]",
        arrival=config.arrival,
        robot=config.robot_spec,
        rules=config.rules,
        optimum=config.optimum,
    )


class _Episode:
    """One episode's loop: the agent decides (when its thinking is done), the env steps, the endings are
    checked in the env's order; the observers are told of each; what it measured on the way becomes the
    :class:`EpisodeResult`."""

    def __init__(self, config: EpisodeConfig, env: NavEnv, bounded: bool, observers: list, watch: _Watch):
        self.config, self.env, self.observers, self.watch = config, env, observers, watch
        self.obs, self.info = env.reset(seed=config.seed)
        self.made_with = agent_config(env, config)
        agent = make_agent(config.agent, self.made_with)
        self.agent = Localised(agent) if config.localize else agent
        self.budget = Budget(env.scene, config.agent, self.agent.cfg) if bounded else None
        self.limit_s = None
        self.clock = Clock(env.dt) if config.think != "none" else None
        self.before = work.snapshot()
        self.act_ms: list[float] = []
        self.act_cpu_ms: list[float] = []
        self.filtering = 0.0  # the localiser's updates since the last decision [s of CPU]
        self.traced: list[tuple[float, dict]] = []  # measured: each decision's wall clock and counted work
        self.first_motion_s = self.first_motion_ms = None
        self.steps = 0
        self.outcome = self.declared = None
        self.command = np.zeros(2, np.float32)  # what the robot executes while the agent thinks
        self._reset_agent()

    def _tell(self, event: str, *args) -> None:
        for observer in self.observers:
            getattr(observer, event)(*args)

    def _reset_agent(self) -> None:
        config, agent = self.config, self.agent
        given = config.agent_map if REGISTRY[config.agent].uses_map else None
        self._tell("calling")
        self.t0 = time.perf_counter()
        agent.reset(self.obs, Given(map=given, seed=config.seed))
        self.reset_ms = 1000 * (time.perf_counter() - self.t0)
        self._tell("returned")
        # the agent's own plan at the start, if it has one (an agent that replans shows its first)
        self.waypoints = [(float(x), float(y)) for x, y in getattr(agent, "waypoints", ())]
        self.env.show_path(self.waypoints or None)
        start = Start(
            config=config,
            env=self.env,
            world=self.env.scene,
            robot=config.robot_spec,
            agent_map=given,
            agent=agent,
            agent_config=self.made_with,
            plan=tuple(self.waypoints),
            obs=self.obs,
            dt=self.env.dt,
        )
        self._tell("reset", start)

    def run(self) -> EpisodeResult:
        while True:
            if self.agent.status != Outcome.RUNNING:
                self.outcome = Outcome(self.agent.status)  # what the agent declared
                break
            if self.clock is None or self.clock.free(self.steps):
                self._decide()
            if self._step():
                break
        self.env.flush_frames()
        proofs = self.env.proof_report()
        self._tell("ended", End(self.outcome, self.steps, self.steps * self.env.dt, proofs, self.agent))
        return self._result(proofs)

    def _decide(self) -> None:
        """The agent's decision on the current observation: its times, its state and, with thinking charged,
        when its command is ready."""
        config, agent, clock = self.config, self.agent, self.clock
        self._tell("calling")
        c1, t1 = time.thread_time(), time.perf_counter()
        action = agent.act(self.obs)
        wall = time.perf_counter() - t1
        cpu = time.thread_time() - c1
        self._tell("returned")
        self.act_cpu_ms.append(1000 * (cpu + self.filtering))
        self.filtering = 0.0
        self.act_ms.append(1000 * wall)
        self._tell("decided", Decision(len(self.act_ms) - 1, self.steps, self.obs, action, agent))
        if clock is None:
            self.command, ready = action, self.steps * self.env.dt
        else:
            done = work.since(self.before)
            if config.think == "model":
                cost = model_seconds(done)
            else:  # measured: the call, and the first time the reset with it
                cost = wall + (self.reset_ms / 1000 if not clock.costs else 0.0)
                self.traced.append((cost, done))
            ready = clock.decided(self.steps, action, cost + config.latency)
            self.before = work.snapshot()
        if self.first_motion_s is None and np.any(np.asarray(action) != 0):
            self.first_motion_s, self.first_motion_ms = ready, 1000 * (time.perf_counter() - self.t0)

    def _step(self) -> bool:
        """One control step of the env; whether the episode ended there."""
        config, agent, env = self.config, self.agent, self.env
        if self.clock is not None:
            due = self.clock.due(self.steps)
            if due is not None:
                self.command = due
        self.obs, _, terminated, truncated, self.info = env.step(self.command)
        self.steps += 1
        estimate = self.obs["pose"]
        if config.localize:
            c1 = time.thread_time()
            estimate = agent.localised(self.obs)["pose"]  # the filter's update on this observation
            self.filtering += time.thread_time() - c1  # the CPU of the decision that reads it
        self._tell(
            "stepped",
            Step(
                index=self.steps,
                t=self.info["sim_time"],
                pose=tuple(env.trail[-1][1:4]),
                estimate=tuple(float(q) for q in estimate),
                obs=self.obs,
                command=np.asarray(self.command),
                contacts=self.info["contact_onsets"],
                status=str(agent.status),
                info=self.info,
            ),
        )
        if config.arrival == "declared" and arrived(agent, self.obs, self.made_with):
            # the agent says it is there: the truth says whether it is (before any other ending, as the env
            # puts success first)
            self.declared = {
                "t_s": round(self.steps * env.dt, 6),
                "true_distance_m": float(self.info["goal_distance"]),
            }
            self.outcome = Outcome.SUCCESS if self.info["at_goal"] else Outcome.FALSE_ARRIVAL
            return True
        if terminated or truncated:
            self.outcome = Outcome(
                self.info["outcome"]
            )  # success, collision or timeout, as the env ends them
            return True
        if self.budget is not None:
            self.limit_s = self.budget.limit_s(agent)
            if self.limit_s is not None and self.steps * env.dt >= self.limit_s - 1e-9:
                self.outcome = Outcome.TIMEOUT  # past what its theory allows
                return True
        return False

    def _result(self, proofs: dict) -> EpisodeResult:
        config, agent, env, steps, watch = self.config, self.agent, self.env, self.steps, self.watch
        x, y = env.trail[-1][1:3]
        return EpisodeResult(
            agent=config.agent,
            outcome=self.outcome,
            steps=steps,
            sim_time=steps * env.dt,
            path_length=float(self.info["path_length"]),
            optimal_length=self.info["optimal_path_length"],
            final_distance=math.hypot(x - config.world.goal[0], y - config.world.goal[1]),
            proofs=proofs,
            trajectory=[[round(t, 6), round(a, 6), round(b, 6), round(c, 6)] for t, a, b, c in env.trail],
            control_hz=config.control_hz,
            waypoints=self.waypoints,
            hits=list(agent.hits),
            walked=list(agent.walked),
            agent_stats=dict(agent.stats()) if hasattr(agent, "stats") else {},
            first_motion_s=self.first_motion_s,
            near_s=_near_time(env.scene, env.trail, env.dt),
            noise=env.noise_report(),
            timing={
                "reset_ms": self.reset_ms,
                "first_motion_ms": self.first_motion_ms,
                "act_ms": self.act_ms,
                "act_cpu_ms": self.act_cpu_ms,
            }
            | ({"peak_bytes": watch.memory.peak} if watch.memory is not None else {})
            | ({"decisions": self.traced} if self.traced else {}),
            think=None if self.clock is None else self.clock.summary(steps * env.dt) | {"mode": config.think},
            time_limit_s=self.limit_s if self.budget is not None else None,
            state_bytes=watch.samples.held,
            look_ahead_m=watch.samples.ahead,
            declared=self.declared,
            localisation=watch.errors.report(agent) if watch.errors is not None else None,
            clock_start_s=env.clock_start,
        )


NEAR = 0.1
"""An episode's time "near an obstacle" counts control steps with a clearance under this [m]."""


def _near_time(world: Scene, trail, dt: float) -> float:
    if len(trail) < 2:
        return 0.0
    rows = np.asarray(trail, float)[1:]
    c = clearances(world, rows[:, 1:4], world.robot_radius, rows[:, 0], world.footprint, exact_below=NEAR)
    return float(np.count_nonzero(c < NEAR)) * dt


def executed_length(trajectory) -> float:
    """Length of a trajectory's rows [m]."""
    if len(trajectory) < 2:
        return 0.0
    xy = np.asarray(trajectory, float)[:, 1:3]
    return float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
