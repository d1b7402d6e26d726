"""``qfree run``: one episode of an agent in PyBullet with the three proofs; MP4, PNG and JSON report."""

from __future__ import annotations

import hashlib
import json
import re
import sys
from pathlib import Path

from planner.perturb import describe, perturb
from planner.plan import DISC_CSPACE
from planner.scene import load_scene, printable
from sim.agents import AGENTS, REGISTRY
from sim.cli.args import (
    AGENT_HELP,
    CONTROLLER_HELP,
    FPS_HELP,
    RATE_HELP,
    SCENE_HELP,
    SEED,
    add_cspace,
    add_localize,
    add_max_time,
    add_robot,
    divides_physics,
    perturbations,
    size,
)
from sim.constants import CONTROL_HZ, VIDEO_FPS, VIDEO_SIZE
from sim.control.pursuit import CONTROLLERS

SHOWN = (
    "scene",
    "agent",
    "outcome",
    "status",
    "status_detail",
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
"""The report's fields ``qfree run --json`` prints (with ``timing``) as one JSON line."""


def add(sub) -> None:
    r = sub.add_parser("run", help="drive an agent in PyBullet and prove it stayed in Q_free")
    r.set_defaults(handler=main)
    r.add_argument("scene", help=SCENE_HELP)
    r.add_argument("--agent", choices=AGENTS, default="planned", help=AGENT_HELP)
    r.add_argument(
        "--out",
        type=Path,
        help="output folder (default: runs/<scene>/<run>/, <run> the agent and every non-default option "
        "that changes the run, e.g. planned, planned-plain, bug2-seed3)",
    )
    r.add_argument("--controller", choices=CONTROLLERS, default="regulated", help=CONTROLLER_HELP)
    r.add_argument(
        "--no-video",
        action="store_true",
        help="write no MP4; the camera proof still runs on the frames, rendered but not encoded (default: "
        "an MP4)",
    )
    r.add_argument(
        "--bag",
        action="store_true",
        help="also write <scene>.mcap, the episode as a ROS 2 bag (MCAP) for Foxglove and ros2 bag play: "
        "/tf, /scan, /odom, /cmd_vel, /map, /plan, /footprint, /obstacles, /robot_description and the "
        "proofs (default: no bag)",
    )
    r.add_argument(
        "--json",
        action="store_true",
        help="print the report's main fields as one JSON line (default: one line of text)",
    )
    r.add_argument(
        "--perturb",
        type=perturbations,
        default=(),
        help="make the map wrong, add moving obstacles or noise, seeded by --seed (the operations of "
        "qfree compare --perturb, e.g. shift:0.3,odom:0.02) (default: none)",
    )
    r.add_argument("--fps", type=divides_physics, default=VIDEO_FPS, help=FPS_HELP)
    r.add_argument("--control-hz", type=divides_physics, default=CONTROL_HZ, help=RATE_HELP)
    r.add_argument(
        "--size",
        type=size,
        default=VIDEO_SIZE,
        help=f"video frame WIDTHxHEIGHT [px] (default: {VIDEO_SIZE[0]}x{VIDEO_SIZE[1]})",
    )
    r.add_argument("--seed", type=SEED, default=0, help="the episode's seed (default: %(default)s)")
    add_max_time(r)
    add_cspace(r)
    add_localize(r)
    add_robot(r)


def run_folder(scene: str, args) -> Path:
    """The default output folder of a run: ``runs/<scene>/<run>/``, ``<run>`` the agent and each option that
    changes the run away from its default, so that two different runs of one scene never share a folder."""
    parts = [args.agent]
    if args.robot.endswith(".urdf"):  # a URDF by its file's name, made safe, and its path's digest
        stem = re.sub(r"[^A-Za-z0-9.]+", "-", Path(args.robot).stem)[:30].strip("-.") or "robot"
        parts.append(f"urdf-{stem}-{hashlib.sha256(args.robot.encode()).hexdigest()[:8]}")
    elif args.robot != "disc":
        parts.append(args.robot)
    if args.controller != "regulated" and REGISTRY[args.agent].uses_map:
        parts.append(args.controller)
    if args.localize:
        parts.append("localize")
    if args.cspace != DISC_CSPACE:
        parts.append(args.cspace)
    if args.perturb:
        parts.append("perturb-" + re.sub(r"[^A-Za-z0-9.]+", "-", describe(tuple(args.perturb))).strip("-"))
    if args.seed:
        parts.append(f"seed{args.seed}")
    if args.max_time is not None:
        parts.append(f"max{args.max_time:g}s")
    if args.control_hz != CONTROL_HZ:
        parts.append(f"{args.control_hz}hz")
    run = "-".join(parts)
    if len(run) > 120:  # a long --perturb: cut, with a digest of the whole, so two runs still differ
        run = f"{run[:100]}-{hashlib.sha256(run.encode()).hexdigest()[:12]}"
    return Path("runs") / scene / run


def main(args) -> int:
    from sim.api import verdict  # the simulator, when the command runs
    from sim.episode.config import EpisodeConfig, with_robot
    from sim.episode.report import run_scene
    from sim.world.noise import Noise

    scene = load_scene(args.scene)
    out = args.out if args.out is not None else run_folder(scene.name, args)
    ops = tuple(args.perturb)
    robot = with_robot(scene, args.robot, "qfree run")
    world = robot.pop("world")
    config = EpisodeConfig(
        world=perturb(world, ops, args.seed) if ops else world,
        **robot,
        agent=args.agent,
        seed=args.seed,
        control_hz=args.control_hz,
        max_steps=EpisodeConfig.steps(args.max_time, args.control_hz),
        time_limit="theory" if args.max_time is None else "fixed",
        video=not args.no_video,
        camera=True,
        fps=args.fps,
        size=args.size,
        agent_settings=(("controller", args.controller),),
        noise=Noise.from_ops(ops),
        perturb=describe(ops),
        cspace=args.cspace,
        localize=args.localize,
        by="qfree run",
    )
    report, code = run_scene(config, out, progress=True, bag=args.bag)
    if args.json:
        print(json.dumps({k: report.get(k) for k in SHOWN} | {"timing": report["timing"]}))
    else:
        print(verdict(report, code))
    drove = len(report["trajectory"] or ()) > 1
    written = (
        [f"{scene.name}.json", f"{scene.name}.png"]
        + ([f"{scene.name}.mp4"] if config.video and drove else [])
        + ([f"{scene.name}.mcap"] if args.bag else [])
    )
    print(f"wrote {', '.join(written)} in {printable(str(out), 200)}", file=sys.stderr)
    return code
