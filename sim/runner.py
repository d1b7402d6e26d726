"""``qfree run``: plan a scene, drive the path in PyBullet, prove it stayed in Q_free, write MP4/PNG/JSON.

The run is deterministic: no randomness is drawn (the seed is recorded for the report's sake and for the
Gymnasium environment), the world is rebuilt from scratch, and the physics step is fixed.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.errors import EXIT_CHECK_FAILED, EXIT_NO_PATH, EXIT_OK
from planner.plan import DISC_CSPACE, Planner, PlanResult
from planner.scene import Scene, load_scene, printable
from sim.agents import REGISTRY
from sim.controller import Path as TrackPath
from sim.controller import PursuitConfig
from sim.env import CONTROL_HZ
from sim.episode import EpisodeResult, EpisodeSpec, executed_length, run_episode
from sim.provenance import versions

REPORT_FORMAT = "qfree-report/1"


@dataclass(frozen=True, slots=True)
class RunConfig:
    agent: str = "planned"
    """A registered agent (``sim.agents.REGISTRY``)."""
    controller: str = "regulated"
    """The planned agent's path tracker."""
    video: bool = True
    """Write the MP4 (with ``out``); it needs the camera, so it turns the camera proof on."""
    camera: bool = False
    """Run the camera proof even without video (video always runs it)."""
    fps: int = 30
    """Camera frames (and MP4 frames) per simulated second; divides the physics rate."""
    size: tuple[int, int] = (640, 480)
    seed: int = 0
    max_time: float | None = None
    """Simulated time budget [s]; default: the env's 300 s."""
    pursuit: PursuitConfig | None = None
    """Controller tunables (default: the controller's own)."""
    control_hz: int = CONTROL_HZ
    agent_settings: tuple[tuple[str, object], ...] = ()
    """Other :class:`~sim.agents.AgentConfig` overrides."""
    cspace: str = DISC_CSPACE
    """How L* and the planned agent draw the disc's C-obstacles: ``polygonal`` or ``exact``."""


def scene_digest(scene: Scene) -> str:
    """SHA-256 of the scene's canonical JSON (sorted keys, no spaces): the same scene gives the same digest
    whatever file it came from."""
    text = json.dumps(scene.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


TRAJECTORY_COLUMNS = ["t", "x", "y", "theta"]
"""Columns of the report's ``trajectory`` rows [s, m, m, rad]."""


def run_scene(
    scene: Scene,
    out: Path | None,
    cfg: RunConfig = RunConfig(),
    progress: bool = False,
    agent_map: Scene | None = None,
) -> tuple[dict, int]:
    """Run one agent on one scene through :func:`sim.episode.run_episode`; returns (report, exit code).

    ``scene`` is the world; ``agent_map`` what a map-using agent is given (default: the world). With ``out``,
    writes ``<scene>.json``, ``.png`` and (with video) ``.mp4`` into it, all or none: each is written under a
    temporary name and renamed into place when the run is complete (:class:`OutputSet`).
    """
    from sim.outputs import OutputSet, output_path, prepare_dir
    from sim.world import PHYSICS_HZ

    wall0 = time.perf_counter()
    files = None
    if out is not None:
        prepare_dir(out)
        finals = {k: output_path(out, scene.name, f".{k}") for k in ("json", "png", "mp4")}
        files = OutputSet(out)
    with files if files is not None else contextlib.nullcontext():
        from planner.plan import explained, prepare

        motion_plan = None
        if scene.footprint is not None:  # planned in (x, y, theta); the figure draws no disc C-obstacles
            planner = None
            optimal, motion_plan = footprint_optimum(scene.as_world())
        else:
            planner = Planner.prepare(scene.as_world())  # the figure draws its C-obstacles
            optimal = (planner if cfg.cspace == "polygonal" else prepare(scene.as_world(), cfg.cspace)).query(
                scene.start[:2], scene.goal
            )
            optimal = explained(optimal, scene.as_world())
        video = files.temp(finals["mp4"]) if files is not None and cfg.video else None
        settings = dict(cfg.agent_settings) | {"controller": cfg.controller, "pursuit": cfg.pursuit}
        steps = None if cfg.max_time is None else max(1, math.ceil(cfg.max_time * cfg.control_hz - 1e-9))
        spec = EpisodeSpec(
            world=scene,
            agent=cfg.agent,
            map=agent_map,
            seed=cfg.seed,
            control_hz=cfg.control_hz,
            max_steps=steps,
            geometry=True,
            camera=cfg.video or cfg.camera,
            video=video,
            fps=cfg.fps,
            size=cfg.size,
            agent_settings=tuple(settings.items()),
            cspace=cfg.cspace,
        )
        bar = None
        if progress:
            from sim.limits import MAX_EPISODE_S
            from sim.progress import advance, episode_bar

            limit = MAX_EPISODE_S if steps is None else steps / cfg.control_hz
            bar = episode_bar(f"{scene.name} [{cfg.agent}]", limit)
        try:
            result = run_episode(spec, progress=None if bar is None else lambda t: advance(bar, t))
        finally:
            if bar is not None:
                bar.close()
        p = result.proofs
        planned = REGISTRY[cfg.agent].uses_map
        drove = result.steps > 0
        report: dict = {
            "format": REPORT_FORMAT,
            "scene": scene.name,
            "scene_source": scene.source,
            "scene_sha256": scene_digest(scene),
            "agent": cfg.agent,
            "outcome": result.outcome,
            "status": optimal.status.value,
            "status_detail": optimal.detail,
            "controller": cfg.controller if planned else None,
            "seed": cfg.seed,
            "versions": versions(),
            "optimal_length_m": optimal.length if optimal.solved else None,
            "cspace": optimal.cspace,
            "planned_length_m": _length(result.waypoints) if result.waypoints else None,
            "waypoints": [[round(x, 9), round(y, 9)] for x, y in result.waypoints],
            "passed": bool(result.passed and drove),
            "checks_run": p["checks_run"] if drove else [],
            "reached": result.success,
            "final_distance_m": result.final_distance,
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
            "control_hz": cfg.control_hz,
            "physics_hz": PHYSICS_HZ,
            "robot": _robot(scene, motion_plan, result),
            "trajectory_columns": TRAJECTORY_COLUMNS,
            "trajectory": result.trajectory,
            "scene_data": scene.to_dict(),
        }
        if report["passed"]:
            code = EXIT_OK
        elif result.outcome in ("no_path", "declared_unreachable") and p["contacts"] == 0:
            code = EXIT_NO_PATH
        else:
            code = EXIT_CHECK_FAILED
        wall = time.perf_counter() - wall0
        report["timing"] = {
            "wall_time_s": wall,
            "realtime_factor": report["sim_time_s"] / wall if report["sim_time_s"] else None,
        }
        if files is not None:
            traj = np.array(report["trajectory"]) if drove else None
            shown = _shown_plan(optimal, result)
            _write_figure(files.temp(finals["png"]), scene, planner, shown, report, traj)
            files.temp(finals["json"]).write_text(json.dumps(report, indent=1) + "\n")
            if not drove and video is not None:
                files.forget(video)  # nothing driven: no video
            files.commit(replaces=list(finals.values()))
    return report, code


def footprint_optimum(scene: Scene):
    """A footprint scene's reference plan in (x, y, theta) (:func:`planner.rotation.plan_footprint`), as the
    :class:`PlanResult` the report and figure read (its drive ends as waypoints; ``cspace`` "footprint"),
    and the plan itself."""
    from planner.plan import PlanStats, invalid_reason
    from planner.rotation import plan_footprint

    plan = plan_footprint(scene, scene.footprint, scene.goal_heading)
    drives = [(m.x, m.y) for m in plan.motions if m.kind == "drive"]
    waypoints = (tuple(scene.start[:2]), *drives) if drives else ()
    t = plan.timing
    stats = PlanStats(0, 0, 0, plan.expanded, t.get("slices_s", 0.0), 0.0, t.get("search_s", 0.0))
    detail = invalid_reason(scene, plan.status, footprint=scene.footprint, heading=scene.goal_heading)
    result = PlanResult(
        plan.status, waypoints, plan.length, "slices", "astar", stats, cspace="footprint", detail=detail
    )
    return result, plan


def _robot(scene: Scene, plan, result: EpisodeResult) -> dict:
    """The report's robot: a disc's radius, or a footprint's polygon with its reference plan (the motions,
    the orientation resolution and what its status means) and the agent's own plan's figures."""
    if scene.footprint is None:
        return {"kind": "disc", "radius_m": scene.robot_radius}
    from planner.footprint import inscribed_radius

    return {
        "kind": "footprint",
        "footprint": [list(v) for v in scene.footprint],
        "inscribed_radius_m": inscribed_radius(scene.footprint),
        "circumscribed_radius_m": scene.robot_radius,
        "goal_heading": scene.goal_heading,
        "plan": {k: v for k, v in plan.to_dict().items() if k != "timing"},
        "agent": dict(result.agent_stats),
    }


def _length(waypoints) -> float:
    w = np.asarray(waypoints, float)
    return float(np.sum(np.hypot(*np.diff(w, axis=0).T))) if len(w) > 1 else 0.0


def _cross_track(result: EpisodeResult) -> float:
    """Largest distance of the trajectory's rows from the agent's planned path [m]."""
    track = TrackPath(np.array(result.waypoints))
    return max(track.distance(np.array(row[1:3])) for row in result.trajectory)


def _shown_plan(optimal: PlanResult, result: EpisodeResult) -> PlanResult:
    """The path the figure draws: the agent's own plan if it has one, else the world's optimum."""
    if not result.waypoints:
        return optimal
    from dataclasses import replace

    return replace(optimal, waypoints=tuple(result.waypoints), length=_length(result.waypoints))


def _write_figure(
    path: Path, scene: Scene, planner: Planner | None, plan: PlanResult, report: dict, traj
) -> None:
    from sim.figures import run_figure

    run_figure(scene, planner, plan, traj, report, path)


def run_command(args) -> int:
    from planner.errors import UsageError
    from sim.limits import robot_problem

    scene = load_scene(args.scene)
    problem = robot_problem(scene, "qfree run", [args.agent])
    if problem:
        raise UsageError(problem)
    out = args.out if args.out is not None else Path("runs") / scene.name
    cfg = RunConfig(
        agent=args.agent,
        controller=args.controller,
        video=not args.no_video,
        fps=args.fps,
        size=args.size,
        seed=args.seed,
        max_time=args.max_time,
        control_hz=args.control_hz,
        cspace=args.cspace,
    )
    report, code = run_scene(scene, out, cfg, progress=True)
    keys = (
        "scene",
        "agent",
        "outcome",
        "status",
        "passed",
        "reached",
        "contacts",
        "overlap_pixels",
        "frames_checked",
        "min_clearance_m",
        "min_clearance_physics_m",
        "max_cross_track_m",
        "optimal_length_m",
        "planned_length_m",
        "executed_length_m",
        "sim_time_s",
    )
    print(json.dumps({k: report.get(k) for k in keys} | {"timing": report["timing"]}))
    written = [f"{scene.name}.json", f"{scene.name}.png"] + (
        [f"{scene.name}.mp4"] if cfg.video and report["trajectory"] and len(report["trajectory"]) > 1 else []
    )
    print(f"wrote {', '.join(written)} in {printable(str(out), 200)}", file=sys.stderr)
    return code
