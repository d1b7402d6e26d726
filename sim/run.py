"""``qfree run``: plan a scene, drive the path in PyBullet, prove it stayed in Q_free, write MP4/PNG/JSON.

The run is deterministic: no randomness is drawn (the seed is recorded for the report's sake and for the
Gymnasium environment), the world is rebuilt from scratch, and the physics step is fixed.
"""

from __future__ import annotations

import json
import math
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.cspace import configuration_space, free_point_test
from planner.plan import Planner, PlanResult
from planner.scene import Scene, load_scene
from sim.controller import PLAIN, PlainPursuit, PursuitConfig, RegulatedPurePursuit
from sim.controller import Path as TrackPath

CONTROL_HZ = 30
"""Controller rate [Hz]; 240 / 30 = 8 physics substeps per control step."""
REACH_TOLERANCE = 0.05
"""The goal counts as reached within this distance [m]."""

EXIT_OK, EXIT_BAD_INPUT, EXIT_NO_PATH, EXIT_CHECK_FAILED = 0, 2, 3, 4


@dataclass(frozen=True, slots=True)
class RunConfig:
    controller: str = "regulated"
    video: bool = True
    fps: int = 30
    size: tuple[int, int] = (640, 480)
    seed: int = 0
    max_time: float | None = None
    """Simulated time budget [s]; default: 3 x planned length / cruise speed + 20 s."""
    pursuit: PursuitConfig | None = None
    """Controller tunables (default: the controller's own)."""


def versions() -> dict:
    import importlib.metadata as md

    def v(pkg: str) -> str:
        try:
            return md.version(pkg)
        except md.PackageNotFoundError:
            return "unknown"

    return {
        "qfree": v("qfree"),
        "python": platform.python_version(),
        "pybullet": v("pybullet"),
        "numpy": v("numpy"),
        "shapely": v("shapely"),
    }


def free_predicate(scene: Scene):
    """``is_free(x, y)`` for the bare footprint (no margin): what the forward collision check tests."""
    return free_point_test(configuration_space(scene, margin=0.0))


def run_scene(
    scene: Scene, out: Path | None, cfg: RunConfig = RunConfig(), progress: bool = False
) -> tuple[dict, int]:
    """Run one scene; returns (report, exit code). Writes ``<scene>.json/.png/.mp4`` into ``out`` if given."""
    wall0 = time.perf_counter()
    planner = Planner.prepare(scene)
    plan = planner.query(scene.start[:2], scene.goal)
    report: dict = {
        "scene": scene.name,
        "status": plan.status.value,
        "controller": cfg.controller,
        "seed": cfg.seed,
        "versions": versions(),
    }
    if not plan.solved:
        report.update({"reached": False, "planned_length_m": None, "trajectory": []})
        if out is not None:
            _write_outputs(out, scene, planner, plan, report, None)
        report["wall_time_s"] = time.perf_counter() - wall0
        if out is not None:
            (out / f"{scene.name}.json").write_text(json.dumps(report, indent=1) + "\n")
        return report, EXIT_NO_PATH
    execution = drive(scene, plan, cfg, progress=progress, out=out)
    report.update(execution)
    report["planned_length_m"] = plan.length
    report["wall_time_s"] = time.perf_counter() - wall0
    report["realtime_factor"] = report["sim_time_s"] / report["wall_time_s"]
    ok = (
        report["reached"]
        and report["contacts"] == 0
        and report["overlap_pixels"] == 0
        and report["min_clearance_m"] >= 0
    )
    report["passed"] = bool(ok)
    if out is not None:
        _write_outputs(out, scene, planner, plan, report, np.array(report["trajectory"]))
        (out / f"{scene.name}.json").write_text(json.dumps(report, indent=1) + "\n")
    return report, EXIT_OK if ok else EXIT_CHECK_FAILED


def drive(
    scene: Scene, plan: PlanResult, cfg: RunConfig, progress: bool = False, out: Path | None = None
) -> dict:
    """Drive ``plan`` in a fresh World; record the trajectory and the three checks."""
    from sim.checks import ContactMonitor, TopDownCamera, trajectory_clearance
    from sim.robot import Robot, RobotConfig
    from sim.world import PHYSICS_HZ, World

    waypoints = np.array(plan.waypoints)
    if cfg.controller == "plain":
        controller = PlainPursuit(waypoints, cfg.pursuit or PLAIN)
    elif cfg.controller == "regulated":
        controller = RegulatedPurePursuit(
            waypoints, cfg.pursuit or PursuitConfig(), is_free=free_predicate(scene)
        )
    else:
        raise ValueError(f"unknown controller {cfg.controller!r}")
    track = TrackPath(waypoints)
    cruise = controller.cfg.max_speed
    budget = cfg.max_time if cfg.max_time is not None else 3 * plan.length / cruise + 20.0
    substeps = PHYSICS_HZ // CONTROL_HZ
    dt = 1.0 / CONTROL_HZ
    rows: list[list[float]] = []
    cross_track = 0.0
    blocked_for = 0.0
    writer = None
    bar = None
    with World(scene) as world:
        robot = Robot(world, scene.start, RobotConfig(radius=scene.robot_radius))
        monitor = ContactMonitor(robot.id, world.bodies)
        world.subscribe(monitor)
        camera = overlay = None
        if cfg.video:
            from sim.overlay import Overlay
            from sim.video import Mp4Writer

            camera = TopDownCamera(world, robot.id, cfg.size, robot.marker_link)
            overlay = Overlay(camera, scene, waypoints)
            if out is not None:
                out.mkdir(parents=True, exist_ok=True)
                writer = Mp4Writer(out / f"{scene.name}.mp4", cfg.size, cfg.fps)
        if progress:
            from tqdm import tqdm

            bar = tqdm(
                total=round(plan.length, 2),
                unit="m",
                desc=scene.name,
                file=sys.stderr,
                disable=not sys.stderr.isatty(),
                leave=False,
            )
        next_frame = 0.0
        reached = False
        try:
            while world.time <= budget + 1e-9:
                x, y, th = robot.pose()
                rows.append([round(world.time, 6), x, y, th])
                cross_track = max(cross_track, track.distance(np.array([x, y])))
                if math.hypot(x - scene.goal[0], y - scene.goal[1]) <= REACH_TOLERANCE and controller.done:
                    reached = True
                if camera is not None and world.time + 1e-9 >= next_frame:
                    # the robot lies within its radius of its base pose: render only that window
                    rgb, robot_px = camera.render((x, y, scene.robot_radius + 0.02))
                    overlap = camera.check(robot_px)
                    if writer is not None:
                        v, _ = robot.twist()
                        writer.write(overlay.draw(rgb, rows, world.time, v, overlap, monitor))
                    next_frame += 1.0 / cfg.fps
                if reached:
                    break
                cmd = controller.step((x, y, th), dt)
                blocked_for = blocked_for + dt if cmd.blocked else 0.0
                if blocked_for > 3.0:
                    break
                if (
                    controller.done
                    and not reached
                    and math.hypot(x - scene.goal[0], y - scene.goal[1]) > REACH_TOLERANCE
                ):
                    break  # the controller stopped short of the goal
                robot.command(cmd.v, cmd.omega)
                for _ in range(substeps):
                    world.step()
                if bar is not None:
                    bar.update(round(cmd.progress, 2) - bar.n)
        finally:
            if writer is not None:
                writer.close()
            if bar is not None:
                bar.close()
        sim_time = world.time
        events = [e.to_dict() for e in monitor.events]
        min_phys = monitor.min_clearance
        frames = camera.frames_checked if camera is not None else 0
        max_overlap = camera.max_overlap if camera is not None else 0
    poses = np.array(rows)[:, 1:4]
    clearance, _ = trajectory_clearance(scene, poses, scene.robot_radius)
    executed = float(np.sum(np.hypot(*np.diff(poses[:, :2], axis=0).T)))
    return {
        "reached": bool(reached),
        "final_distance_m": math.hypot(rows[-1][1] - scene.goal[0], rows[-1][2] - scene.goal[1]),
        "contacts": len(events),
        "contact_steps": monitor.contact_steps,
        "contact_events": events,
        "overlap_pixels": int(max_overlap),
        "frames_checked": int(frames),
        "min_clearance_m": clearance,
        "min_clearance_physics_m": None if math.isinf(min_phys) else float(min_phys),
        "executed_length_m": executed,
        "max_cross_track_m": cross_track,
        "margin_m": scene.margin,
        "sim_time_s": sim_time,
        "control_hz": CONTROL_HZ,
        "physics_hz": PHYSICS_HZ,
        "trajectory": [[r[0], round(r[1], 6), round(r[2], 6), round(r[3], 6)] for r in rows],
    }


def _write_outputs(out: Path, scene: Scene, planner: Planner, plan: PlanResult, report: dict, traj) -> None:
    from sim.figures import run_figure

    out.mkdir(parents=True, exist_ok=True)
    run_figure(scene, planner, plan, traj, report, out / f"{scene.name}.png")


def run_command(args) -> int:
    scene = load_scene(args.scene)
    out = args.out if args.out is not None else Path("runs") / scene.name
    if args.fps < 1 or args.fps > CONTROL_HZ:
        from planner.errors import UsageError

        raise UsageError(f"qfree run: --fps must be between 1 and the control rate {CONTROL_HZ}")
    cfg = RunConfig(
        controller=args.controller,
        video=not args.no_video,
        fps=args.fps,
        size=args.size,
        seed=args.seed,
        max_time=args.max_time,
    )
    report, code = run_scene(scene, out, cfg, progress=True)
    summary = {
        k: report.get(k)
        for k in (
            "scene",
            "status",
            "reached",
            "contacts",
            "overlap_pixels",
            "frames_checked",
            "min_clearance_m",
            "min_clearance_physics_m",
            "max_cross_track_m",
            "planned_length_m",
            "executed_length_m",
            "sim_time_s",
            "realtime_factor",
        )
    }
    print(json.dumps(summary))
    print(
        f"wrote {out}/{scene.name}.json, .png"
        + ("" if args.no_video or not report.get("planned_length_m") else ", .mp4"),
        file=sys.stderr,
    )
    return code
