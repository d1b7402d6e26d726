"""How well the simulated robot tracks commanded (v, omega): steady-state error per command.

Spawns the robot in an empty arena, ramps each command in over 1 s, lets it settle for 2 s, then measures
forward speed (displacement projected on the heading) and turn rate over 2 s, from base-frame poses.

    python scripts/measure_tracking.py
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim.robot import RobotConfig, steady_state_twist  # noqa: E402

COMMANDS = [(0.4, 0.0), (0.5, -0.5), (0.3, 1.0), (0.2, 0.6), (0.0, 1.5), (0.15, 2.0)]


def main() -> int:
    half = RobotConfig().track / 2
    print("| command v [m/s] | omega [rad/s] | wheels | measured v | error | measured omega | error |")
    print("|---|---|---|---|---|---|---|")
    for v, omega in COMMANDS:
        v_m, w_m = steady_state_twist(v, omega)
        wheels = "counter-rotating" if abs(omega) * half > v > 0 else ("spin" if v == 0 else "both forward")
        ev = f"{100 * (v_m - v) / v:+.1f} %" if v else f"{v_m:+.3f} m/s"
        ew = f"{100 * (w_m - omega) / omega:+.1f} %" if omega else f"{w_m:+.4f} rad/s"
        print(f"| {v} | {omega} | {wheels} | {v_m:.4f} | {ev} | {w_m:.4f} | {ew} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
