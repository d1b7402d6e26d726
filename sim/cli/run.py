"""``qfree run``: one episode of an agent in PyBullet with the three proofs; MP4, PNG and JSON report."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from planner.scene import load_scene, printable
from sim.agents import AGENTS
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
    divides_physics,
    size,
)
from sim.constants import CONTROL_HZ, VIDEO_FPS, VIDEO_SIZE
from sim.control.pursuit import CONTROLLERS

SHOWN = (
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
"""The report's fields ``qfree run`` prints (with ``timing``) as one JSON line."""


def add(sub) -> None:
    r = sub.add_parser("run", help="drive an agent in PyBullet and prove it stayed in Q_free")
    r.set_defaults(handler=main)
    r.add_argument("scene", help=SCENE_HELP)
    r.add_argument("--agent", choices=AGENTS, default="planned", help=AGENT_HELP)
    r.add_argument("--out", type=Path, help="output folder (default: runs/<scene>/)")
    r.add_argument("--controller", choices=CONTROLLERS, default="regulated", help=CONTROLLER_HELP)
    r.add_argument(
        "--no-video", action="store_true", help="write no MP4 and run no camera proof (default: both)"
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


def main(args) -> int:
    from sim.episode.config import EpisodeConfig  # the simulator, when the command runs
    from sim.episode.report import run_scene

    scene = load_scene(args.scene)
    out = args.out if args.out is not None else Path("runs") / scene.name
    config = EpisodeConfig(
        world=scene,
        agent=args.agent,
        seed=args.seed,
        control_hz=args.control_hz,
        max_steps=EpisodeConfig.steps(args.max_time, args.control_hz),
        video=not args.no_video,
        fps=args.fps,
        size=args.size,
        agent_settings=(("controller", args.controller),),
        cspace=args.cspace,
        localize=args.localize,
        by="qfree run",
    )
    report, code = run_scene(config, out, progress=True)
    print(json.dumps({k: report.get(k) for k in SHOWN} | {"timing": report["timing"]}))
    drove = len(report["trajectory"] or ()) > 1
    written = [f"{scene.name}.json", f"{scene.name}.png"] + (
        [f"{scene.name}.mp4"] if config.video and drove else []
    )
    print(f"wrote {', '.join(written)} in {printable(str(out), 200)}", file=sys.stderr)
    return code
