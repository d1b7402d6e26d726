"""How far the simulated robot slides off the arc its command describes when it speeds up: the robot at rest
in an empty arena, commanded straight ahead at its top speed, its speed raised by at most ``dv`` each control
step (``dv`` its top speed: at once); its sideways slide and its heading's change, from the true poses, after
0.1 s and 0.6 s::

    python scripts/measure_grip.py --robot jackal --dv 0.4,0.6,0.8,2.0

The footprint guard (:data:`sim.agents.guard.GRIP`) speeds a robot up at most at the rate this shows its
tyres hold.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from sim.env.nav import NavEnv  # noqa: E402
from sim.output.provenance import machine, short_commit  # noqa: E402
from sim.world.spec import profile  # noqa: E402

STEPS = 6
"""Control steps driven (0.6 s at 10 Hz) [-]."""


def slide(robot: str, dv: float) -> tuple[float, float, float, float]:
    """(slide after one step, heading change after one step, slide after STEPS, heading change after STEPS)
    [m, rad, m, rad]."""
    spec = profile(robot)
    top = spec.limits.max_speed
    scene = {
        "format": "qfree-scene/1",
        "name": "open",
        "units": "m",
        "margin": 0.05,
        "bounds": [-5, -5, 5, 5],
        "start": [0, 0, 1.2],
        "goal": [4, 4],
        "obstacles": [],
        "robot": {"profile": robot},
    }
    env = NavEnv(scene, robot=robot)
    try:
        obs, _ = env.reset(seed=0)
        x0, y0, t0 = (float(q) for q in obs["pose"])
        out = []
        for k in range(STEPS):
            v = min(top, dv * (k + 1))
            obs, *_ = env.step(np.array([v / top, 0.0], np.float32))
            x, y, t = (float(q) for q in obs["pose"])
            lateral = -(x - x0) * math.sin(t0) + (y - y0) * math.cos(t0)
            out.append((abs(lateral), abs(math.remainder(t - t0, math.tau))))
    finally:
        env.close()
    return (*out[0], *out[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="jackal", help="a robot profile (default: %(default)s)")
    ap.add_argument(
        "--dv", default="0.4,0.6,0.8,2.0", help="speed steps [m/s], ','-separated (default: %(default)s)"
    )
    args = ap.parse_args(argv)
    command = "python scripts/measure_grip.py " + " ".join(argv if argv is not None else sys.argv[1:])
    lines = [
        f"`{command}` at commit {short_commit()} on {machine()}.",
        "",
        "| speed step [m/s per 0.1 s] | slide at 0.1 s [mm] | heading change at 0.1 s [rad]"
        " | slide at 0.6 s [mm] | heading change at 0.6 s [rad] |",
        "|---|---|---|---|---|",
    ]
    for dv in (float(q) for q in args.dv.split(",")):
        a, b, c, d = slide(args.robot, dv)
        lines.append(f"| {dv:g} | {1000 * a:.1f} | {b:.3f} | {1000 * c:.1f} | {d:.3f} |")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
