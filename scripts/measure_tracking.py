"""How well the simulated robot tracks commanded (v, omega): steady-state error per command.

Spawns the robot in an empty arena, ramps each command in over 1 s, lets it settle for 2 s, then measures
forward speed (displacement projected on the heading) and turn rate over 2 s, from base-frame poses.

    python scripts/measure_tracking.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.scene import parse_scene  # noqa: E402
from sim.robot import Robot, RobotConfig  # noqa: E402
from sim.world import World  # noqa: E402

COMMANDS = [(0.4, 0.0), (0.5, -0.5), (0.3, 1.0), (0.2, 0.6), (0.0, 1.5), (0.15, 2.0)]
EMPTY = {
    "format": "qfree-scene/1",
    "name": "empty",
    "bounds": [-15, -15, 15, 15],
    "start": [0, 0, 0.3],
    "goal": [1, 1],
    "obstacles": [],
}


def measure(v: float, omega: float) -> tuple[float, float]:
    with World(parse_scene(EMPTY)) as world:
        robot = Robot(world, (0.0, 0.0, 0.3), RobotConfig())
        for k in range(720):
            a = min(1.0, k / 240)
            robot.command(v * a, omega * a)
            world.step()
        poses = []
        for _ in range(480):
            world.step()
            poses.append(robot.pose())
    poses = np.array(poses)
    heading = np.unwrap(poses[:, 2])
    steps = np.diff(poses[:, :2], axis=0)
    v_m = float(np.sum(steps[:, 0] * np.cos(heading[:-1]) + steps[:, 1] * np.sin(heading[:-1]))) / 2.0
    return v_m, float(heading[-1] - heading[0]) / 2.0


def main() -> int:
    half = RobotConfig().track / 2
    print("| command v [m/s] | omega [rad/s] | wheels | measured v | error | measured omega | error |")
    print("|---|---|---|---|---|---|---|")
    for v, omega in COMMANDS:
        v_m, w_m = measure(v, omega)
        wheels = "counter-rotating" if abs(omega) * half > v > 0 else ("spin" if v == 0 else "both forward")
        ev = f"{100 * (v_m - v) / v:+.1f} %" if v else f"{v_m:+.3f} m/s"
        ew = f"{100 * (w_m - omega) / omega:+.1f} %" if omega else f"{w_m:+.4f} rad/s"
        print(f"| {v} | {omega} | {wheels} | {v_m:.4f} | {ev} | {w_m:.4f} | {ew} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
