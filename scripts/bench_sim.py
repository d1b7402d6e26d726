"""Simulation benchmark: contact polling against bare stepping, and ``qfree run`` real-time factors.

1. The same world (robot + 20 obstacles, 240 Hz) stepped with bare ``stepSimulation`` and with the World's
   step hook running the ContactMonitor (contacts every step, distance queries every 8 steps), while the
   robot drives; steps/s for each, medians of ``--repeats`` runs, in one process, alternating.
2. The real ``qfree run`` code path (``sim.episode.report.run_scene``) on the default scene, with 640x480
   video at
   30 fps and with no video: real-time factor = simulated time / wall time, medians of ``--repeats`` runs;
   beside it, the time the same runs spent inside ``stepSimulation`` (timed around each call): the
   physics' own limit for that episode, simulated time / physics time, which no run can beat.

    python scripts/bench_sim.py            # writes bench-out/sim.md
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.generate import generate_scene  # noqa: E402
from planner.scene import load_scene, parse_scene  # noqa: E402
from sim.episode.config import EpisodeConfig  # noqa: E402
from sim.episode.report import run_scene  # noqa: E402
from sim.proofs.contacts import ContactMonitor  # noqa: E402
from sim.world.bullet import pb  # noqa: E402
from sim.world.physics import World  # noqa: E402
from sim.world.robot import Robot, RobotConfig  # noqa: E402

DEFAULT_SCENE = "u_trap"


def twenty_obstacle_scene():
    base = generate_scene("convex-dense", 1, 0)
    d = base.to_dict()
    d["obstacles"] = d["obstacles"][:20]
    d["name"] = "bench-20-obstacles"
    return parse_scene(d)


def steps_per_second(scene, polled: bool, steps: int) -> float:
    with World(scene) as world:
        robot = Robot(world, scene.start, RobotConfig(radius=scene.robot_radius))
        if polled:
            world.subscribe(ContactMonitor(robot.id, world.bodies))
        robot.command(0.3, 0.4)
        cid = world.client
        t = time.perf_counter()
        if polled:
            for _ in range(steps):
                world.step()
        else:
            for _ in range(steps):
                pb.stepSimulation(physicsClientId=cid)
        return steps / (time.perf_counter() - t)


@contextlib.contextmanager
def timed_physics():
    """``stepSimulation`` timed around each call while the block runs; yields a one-item list, the seconds
    spent in it (reset it to 0 to time a new stretch)."""
    spent = [0.0]
    step = pb.stepSimulation

    def timed(*args, **kwargs):
        t = time.perf_counter()
        try:
            return step(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t

    pb.stepSimulation = timed
    try:
        yield spent
    finally:
        pb.stepSimulation = step


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--scene", default=DEFAULT_SCENE)
    ap.add_argument("--out", type=Path, default=ROOT / "bench-out" / "sim.md")
    args = ap.parse_args()

    scene = twenty_obstacle_scene()
    bare, polled = [], []
    for _ in range(args.repeats):  # alternate so drifts in machine load hit both
        bare.append(steps_per_second(scene, False, args.steps))
        polled.append(steps_per_second(scene, True, args.steps))
    b, p = statistics.median(bare), statistics.median(polled)

    run_scene_obj = load_scene(args.scene)
    rtf_video, rtf_plain, limit = [], [], []
    with tempfile.TemporaryDirectory() as tmp, timed_physics() as physics_s:
        for _ in range(args.repeats):
            rep, _ = run_scene(
                EpisodeConfig(world=run_scene_obj, video=True, fps=30, size=(640, 480)), Path(tmp)
            )
            rtf_video.append(rep["timing"]["realtime_factor"])
            physics_s[0] = 0.0
            rep, _ = run_scene(EpisodeConfig(world=run_scene_obj), Path(tmp))
            rtf_plain.append(rep["timing"]["realtime_factor"])
            limit.append(rep["sim_time_s"] / physics_s[0])
    sim_time = rep["sim_time_s"]
    lines = [
        f"# Simulation benchmark ({platform.python_implementation()} {platform.python_version()}, "
        f"{os.cpu_count()} cores, pybullet {pb.getAPIVersion()}, {args.repeats} runs each, medians)",
        "",
        "Command: `python scripts/bench_sim.py " + " ".join(sys.argv[1:]) + "`",
        "",
        "| measurement | median | runs |",
        "|---|---|---|",
        f"| bare stepSimulation, robot + 20 obstacles | {b:,.0f} steps/s | "
        f"{', '.join(f'{v:,.0f}' for v in bare)} |",
        f"| with contact polling (every step) + clearance (every 8) | {p:,.0f} steps/s | "
        f"{', '.join(f'{v:,.0f}' for v in polled)} |",
        f"| polling overhead | {100 * (1 - p / b):.1f} % slower | |",
        f"| `qfree run {args.scene}` 640x480 video at 30 fps | "
        f"{statistics.median(rtf_video):.1f}x real time | "
        f"{', '.join(f'{v:.2f}' for v in rtf_video)} |",
        f"| `qfree run {args.scene} --no-video` | {statistics.median(rtf_plain):.1f}x real time | "
        f"{', '.join(f'{v:.1f}' for v in rtf_plain)} |",
        f"| its physics alone (simulated / time in stepSimulation, same runs) | "
        f"{statistics.median(limit):.1f}x real time | {', '.join(f'{v:.1f}' for v in limit)} |",
        "",
        f"The run of `{args.scene}` simulates {sim_time:.1f} s; real-time factor = simulated / wall time of "
        "the run (planning, world building and video encoding included; the PNG figure and the JSON report, "
        "written after the clock stops, are not).",
    ]
    text = "\n".join(lines) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
