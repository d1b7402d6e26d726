"""``qfree run``: plan a scene, drive the path in PyBullet, prove it stayed in Q_free, write MP4/PNG/JSON.

The run is deterministic: no randomness is drawn (the seed is recorded for the report's sake and for the
Gymnasium environment), the world is rebuilt from scratch, and the physics step is fixed.
"""

from __future__ import annotations

import contextlib
import hashlib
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
from planner.scene import Scene, load_scene, printable
from sim.controller import PLAIN, PlainPursuit, PursuitConfig, RegulatedPurePursuit
from sim.controller import Path as TrackPath

CONTROL_HZ = 30
"""Controller rate [Hz]; 240 / 30 = 8 physics substeps per control step."""
REACH_TOLERANCE = 0.05
"""The goal counts as reached within this distance [m]."""

EXIT_OK, EXIT_BAD_INPUT, EXIT_NO_PATH, EXIT_CHECK_FAILED = 0, 2, 3, 4
REPORT_FORMAT = "qfree-report/1"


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


def scene_digest(scene: Scene) -> str:
    """SHA-256 of the scene's canonical JSON (sorted keys, no spaces): the same scene gives the same digest
    whatever file it came from."""
    text = json.dumps(scene.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _source(scene: Scene) -> str:
    """Where the scene came from, the same on every machine for a bundled one (``bundled:NAME``)."""
    from planner.scene import scenes_dir

    path = Path(scene.source)
    return f"bundled:{path.stem}" if path.parent == scenes_dir() else scene.source


TRAJECTORY_COLUMNS = ["t", "x", "y", "theta"]
"""Columns of the report's ``trajectory`` rows [s, m, m, rad]."""


def run_scene(
    scene: Scene, out: Path | None, cfg: RunConfig = RunConfig(), progress: bool = False
) -> tuple[dict, int]:
    """Run one scene; returns (report, exit code).

    With ``out``, writes ``<scene>.json``, ``.png`` and (with video) ``.mp4`` into it, all or none: each is
    written under a temporary name and renamed into place when the run is complete (:class:`OutputSet`).
    """
    from sim.outputs import OutputSet, output_path, prepare_dir

    wall0 = time.perf_counter()
    files = None
    if out is not None:
        prepare_dir(out)
        finals = {k: output_path(out, scene.name, f".{k}") for k in ("json", "png", "mp4")}
        files = OutputSet(out)
    with files if files is not None else contextlib.nullcontext():
        planner = Planner.prepare(scene)
        plan = planner.query(scene.start[:2], scene.goal)
        report: dict = {
            "format": REPORT_FORMAT,
            "scene": scene.name,
            "scene_source": _source(scene),
            "scene_sha256": scene_digest(scene),
            "status": plan.status.value,
            "controller": cfg.controller,
            "seed": cfg.seed,
            "versions": versions(),
            "planned_length_m": plan.length if plan.solved else None,
            "waypoints": [[round(x, 9), round(y, 9)] for x, y in plan.waypoints],
        }
        video = None
        if not plan.solved:
            report.update({"reached": False, "passed": False, "checks_run": [], "trajectory": []})
            code = EXIT_NO_PATH
        else:
            video = files.temp(finals["mp4"]) if files is not None and cfg.video else None
            report.update(drive(scene, plan, cfg, progress=progress, video=video))
            ran = ["contacts", "geometry"] + (["camera"] if cfg.video else [])
            ok = (
                report["reached"]
                and report["contacts"] == 0
                and (report["overlap_pixels"] == 0 if cfg.video else True)
                and report["min_clearance_m"] >= 0
            )
            report["passed"] = bool(ok)
            report["checks_run"] = ran
            code = EXIT_OK if ok else EXIT_CHECK_FAILED
        report["trajectory_columns"] = TRAJECTORY_COLUMNS
        report["trajectory"] = report.pop("trajectory")  # the long rows last, after their column names
        report["scene_data"] = scene.to_dict()
        wall = time.perf_counter() - wall0
        report["timing"] = {
            "wall_time_s": wall,
            "realtime_factor": report["sim_time_s"] / wall if report.get("sim_time_s") else None,
        }
        if files is not None:
            traj = np.array(report["trajectory"]) if report["trajectory"] else None
            _write_figure(files.temp(finals["png"]), scene, planner, plan, report, traj)
            files.temp(finals["json"]).write_text(json.dumps(report, indent=1) + "\n")
            files.commit(replaces=list(finals.values()))
    return report, code


def drive(
    scene: Scene, plan: PlanResult, cfg: RunConfig, progress: bool = False, video: Path | None = None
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
            if video is not None:
                writer = Mp4Writer(video, cfg.size, cfg.fps)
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
        except BaseException:
            if writer is not None:
                writer.abort()
            raise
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
        "overlap_pixels": int(max_overlap) if camera is not None else None,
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


def _write_figure(path: Path, scene: Scene, planner: Planner, plan: PlanResult, report: dict, traj) -> None:
    from sim.figures import run_figure

    run_figure(scene, planner, plan, traj, report, path)


def run_command(args) -> int:
    from planner.errors import UsageError
    from sim.robot import MAX_RADIUS, MIN_RADIUS

    scene = load_scene(args.scene)
    if not (MIN_RADIUS <= scene.robot_radius <= MAX_RADIUS):
        raise UsageError(
            f"{scene.source}: robot.radius: qfree run builds robots of {MIN_RADIUS:g} to {MAX_RADIUS:g} m "
            f"radius, got {scene.robot_radius:g} (qfree plan takes any radius)"
        )
    out = args.out if args.out is not None else Path("runs") / scene.name
    if args.fps < 1 or args.fps > CONTROL_HZ:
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
    keys = (
        "scene",
        "status",
        "passed",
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
    )
    print(json.dumps({k: report.get(k) for k in keys} | {"timing": report["timing"]}))
    written = [f"{scene.name}.json", f"{scene.name}.png"] + (
        [f"{scene.name}.mp4"] if cfg.video and report["status"] == "solved" else []
    )
    print(f"wrote {', '.join(written)} in {printable(str(out), 200)}", file=sys.stderr)
    return code
