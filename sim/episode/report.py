"""An episode's report (``qfree run``'s JSON, the Python API's :class:`~sim.api.Report`) and its files: plan
the scene's L*, run the episode with the three proofs, write MP4/PNG/JSON all or none.

The run is deterministic: no randomness is drawn (the seed is recorded for the report's sake and for the
Gymnasium environment), the world is rebuilt from scratch, and the physics step is fixed.
"""

from __future__ import annotations

import contextlib
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from planner.footprint import inscribed_radius
from planner.optimum import optimum
from planner.plan import PlanResult
from planner.rotation import plan_footprint
from planner.scene import Scene, scene_digest
from sim.agents import REGISTRY
from sim.constants import DECLARED, EXIT_CHECK_FAILED, EXIT_NO_PATH, EXIT_OK, MAX_EPISODE_S, PHYSICS_HZ
from sim.control.pursuit import TrackedPath
from sim.episode.config import EpisodeConfig
from sim.episode.loop import EpisodeResult, executed_length, run_episode
from sim.output.figures import drawn_disc_cspace, run_figure
from sim.output.files import OutputSet, output_dir, output_path
from sim.output.progress import advance, episode_bar
from sim.output.provenance import versions

REPORT_FORMAT = "qfree-report/1"
"""The report's format name."""
TRAJECTORY_COLUMNS = ["t", "x", "y", "theta"]
"""Columns of the report's ``trajectory`` rows [s, m, m, rad]."""
OUTPUTS = ("json", "png", "mp4", "mcap")
"""The files a run writes, by suffix (the MP4 with a video, the ROS 2 bag with ``bag``)."""


def exit_code(report: dict) -> int:
    """What ``qfree run`` exits with for a report: 0 passed, 3 no path (or declared unreachable, with no
    contact), 4 the goal not reached or a proof failed."""
    if report["passed"]:
        return EXIT_OK
    if report["outcome"] in DECLARED and report["contacts"] == 0:
        return EXIT_NO_PATH
    return EXIT_CHECK_FAILED


def run_scene(
    config: EpisodeConfig, out: Path | None = None, progress: bool = False, bag: bool = False
) -> tuple[dict, int]:
    """Run one episode (:func:`sim.episode.loop.run_episode`), make its report; returns (report, exit code).

    With ``out``, writes ``<scene>.json``, ``.png``, (with ``config.video``) ``.mp4`` and (with ``bag``) the
    episode's ROS 2 bag ``.mcap`` (:mod:`sim.episode.bag`) into it, all or none:
    each is written under a temporary name and renamed into place when the run is complete
    (:class:`~sim.output.files.OutputSet`). Without ``out`` nothing is written (a video config still runs the
    camera proof). ``progress``: a bar of simulated time on a terminal.
    """
    scene = config.world
    if bag and out is None:
        raise ValueError("run_scene: a bag is written into the run's folder: give out")
    wall0 = time.perf_counter()
    folder = output_dir(out) if out is not None else contextlib.nullcontext()
    with folder, OutputSet(out) if out is not None else contextlib.nullcontext() as files:
        if out is not None:
            finals = {k: output_path(out, scene.name, f".{k}") for k in OUTPUTS}
        world = scene.as_world()
        optimal = optimum(world, config.cspace)
        video = files.temp(finals["mp4"]) if files is not None and config.video else None
        bag_to = files.temp(finals["mcap"]) if bag else None
        if config.video and video is None:  # nothing to write to: the camera proof alone
            config = replace(config, video=False, camera=True)
        bar = None
        if progress:
            limit = MAX_EPISODE_S if config.max_steps is None else config.max_steps / config.control_hz
            bar = episode_bar(f"{scene.name} [{config.agent}]", limit)
        try:
            result = run_episode(
                config,
                video,
                progress=None if bar is None else lambda t: advance(bar, t),
                bag_to=bag_to,
                bag_name=finals["mcap"].name if bag else None,
            )
        finally:
            if bar is not None:
                bar.close()
        report = make_report(config, optimal, result)
        code = exit_code(report)
        wall = time.perf_counter() - wall0
        report["timing"] = {
            "wall_time_s": wall,
            "realtime_factor": report["sim_time_s"] / wall if report["sim_time_s"] else None,
        }
        if files is not None:
            drove = result.steps > 0
            traj = np.array(report["trajectory"]) if drove else None
            # the figure draws the disc's C-obstacles (a polygon's turn with it)
            drawn = drawn_disc_cspace(world) if scene.footprint is None else None
            run_figure(scene, drawn, _shown_plan(optimal, result), traj, report, files.temp(finals["png"]))
            files.temp(finals["json"]).write_text(json.dumps(report, indent=1) + "\n")
            if not drove and video is not None:
                files.forget(video)  # nothing driven: no video
            files.commit(replaces=list(finals.values()))
    return report, code


def make_report(config: EpisodeConfig, optimal: PlanResult, result: EpisodeResult) -> dict:
    """The JSON report of an episode (``qfree-report/1``: the reference's table of fields), but ``timing``."""
    scene = config.world
    p = result.proofs
    drove = result.steps > 0
    return {
        "format": REPORT_FORMAT,
        "scene": scene.name,
        "scene_source": scene.source,
        "scene_sha256": scene_digest(scene),
        "agent": config.agent,
        "localize": config.localize,
        "outcome": result.outcome,
        "status": optimal.status.value,
        "status_detail": optimal.detail,
        "controller": config.controller if REGISTRY[config.agent].uses_map else None,
        "seed": config.seed,
        "perturb": config.perturb or None,
        "versions": versions(),
        "optimal_length_m": optimal.length if optimal.solved else None,
        "cspace": optimal.cspace,
        "planned_length_m": _length(result.waypoints) if result.waypoints else None,
        "waypoints": [[round(x, 9), round(y, 9)] for x, y in result.waypoints],
        "passed": bool(result.passed and drove),
        "checks_run": p["checks_run"] if drove else [],
        "reached": result.success,
        "final_distance_m": result.final_distance,
        "declared_arrival": result.declared,
        "localisation": result.localisation,
        "contacts": p["contacts"],
        "contact_steps": p["contact_steps"],
        "contact_events": p["contact_events"],
        "min_clearance_physics_m": p["min_clearance_physics_m"],
        "overlap_pixels": p["overlap_pixels"],
        "frames_checked": p["frames_checked"],
        "min_clearance_m": p["min_clearance_m"],
        "geometry_first_overlap": p["geometry_first_overlap"],
        "camera_first_overlap": p["camera_first_overlap"],
        "executed_length_m": executed_length(result.trajectory),
        "max_cross_track_m": _cross_track(result) if result.waypoints else None,
        "margin_m": scene.margin,
        "sim_time_s": result.sim_time,
        "time_limit_s": result.time_limit_s,
        "control_hz": config.control_hz,
        "physics_hz": PHYSICS_HZ,
        "robot": _robot(scene, result) | {"profile": config.robot} | _body(config),
        "trajectory_columns": TRAJECTORY_COLUMNS,
        "trajectory": result.trajectory,
        "scene_data": scene.to_dict(),
    }


def _robot(scene: Scene, result: EpisodeResult) -> dict:
    """The report's robot: a disc's radius, or a footprint's polygon with its reference plan (the motions,
    the orientation resolution and what its status means) and the agent's own plan's figures."""
    if scene.footprint is None:
        return {"kind": "disc", "radius_m": scene.robot_radius}
    world = scene.as_world()
    plan = plan_footprint(world, world.footprint, world.goal_heading)  # L*'s, cached
    return {
        "kind": "footprint",
        "footprint": [list(v) for v in scene.footprint],
        "inscribed_radius_m": inscribed_radius(scene.footprint),
        "circumscribed_radius_m": scene.robot_radius,
        "goal_heading": scene.goal_heading,
        "plan": {k: v for k, v in plan.to_dict().items() if k != "timing"},
        "agent": dict(result.agent_stats),
    }


def _body(config) -> dict:
    """For a robot other than qfree's disc, which body was simulated: ``urdf``, its own file's links and
    joints in PyBullet (:class:`sim.world.robot.LoadedRobot`), ``generated``, qfree's PyBullet robot built on
    its footprint, or ``footprint``, the kinematic world's polygon."""
    if config.robot == "disc":
        return {}
    spec = config.robot_spec
    if config.backend != "pybullet":
        return {"body": "footprint"}
    return {"body": "urdf" if spec.urdf is not None and spec.simulate_urdf else "generated"}


def _length(waypoints) -> float:
    w = np.asarray(waypoints, float)
    return float(np.sum(np.hypot(*np.diff(w, axis=0).T))) if len(w) > 1 else 0.0


def _cross_track(result: EpisodeResult) -> float:
    """Largest distance of the trajectory's rows from the agent's planned path [m]."""
    track = TrackedPath(np.array(result.waypoints))
    return max(track.distance(np.array(row[1:3])) for row in result.trajectory)


def _shown_plan(optimal: PlanResult, result: EpisodeResult) -> PlanResult:
    """The path the figure draws: the agent's own plan if it has one, else the world's optimum."""
    if not result.waypoints:
        return optimal
    return replace(optimal, waypoints=tuple(result.waypoints), length=_length(result.waypoints))
