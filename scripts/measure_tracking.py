"""How well the simulated robot tracks commanded (v, omega): steady-state error per command.

Spawns the robot in an empty arena, ramps each command in over 1 s, lets it settle for 2 s, then measures
forward speed (displacement projected on the heading) and turn rate over 2 s, from base-frame poses.

    python scripts/measure_tracking.py                 # the default disc robot (0.18 m)
    python scripts/measure_tracking.py --footprint     # the 0.6 x 0.3 m rectangle of long_robot_corridor
    python scripts/measure_tracking.py --footprint "x,y;x,y;..."
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim.world.robot import RobotConfig, steady_state_twist  # noqa: E402

COMMANDS = [(0.4, 0.0), (0.5, -0.5), (0.3, 1.0), (0.2, 0.6), (0.0, 1.5), (0.15, 2.0)]


RECT = ((-0.15, -0.15), (0.45, -0.15), (0.45, 0.15), (-0.15, 0.15))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--footprint", nargs="?", const="", default=None, help="a polygon robot (default: RECT)")
    args = ap.parse_args()
    cfg = RobotConfig()
    if args.footprint is not None:
        fp = RECT
        if args.footprint:
            fp = tuple(tuple(float(c) for c in p.split(",")) for p in args.footprint.split(";"))
        cfg = RobotConfig(radius=max(math.hypot(x, y) for x, y in fp), footprint=fp)
        print(f"footprint {fp}: track {cfg.track:.3f} m, inscribed radius {cfg.inner:.3f} m\n")
    half = cfg.track / 2
    print("| command v [m/s] | omega [rad/s] | wheels | measured v | error | measured omega | error |")
    print("|---|---|---|---|---|---|---|")
    for v, omega in COMMANDS:
        v_m, w_m = steady_state_twist(v, omega, cfg)
        wheels = "counter-rotating" if abs(omega) * half > v > 0 else ("spin" if v == 0 else "both forward")
        ev = f"{100 * (v_m - v) / v:+.1f} %" if v else f"{v_m:+.3f} m/s"
        ew = f"{100 * (w_m - omega) / omega:+.1f} %" if omega else f"{w_m:+.4f} rad/s"
        print(f"| {v} | {omega} | {wheels} | {v_m:.4f} | {ev} | {w_m:.4f} | {ew} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
