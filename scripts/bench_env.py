"""Environment benchmark: one ``qfree/Nav-v0`` step against the same physics substeps alone.

Both on the same freshly built world (scene ``--scene``) with the robot driving: (a) ``env.step`` (24
physics substeps at 240 Hz with the contact step hook, the lidar, the observation), (b) 24 bare
``stepSimulation`` calls. Then the same pair 0.12 m from a wall, driving along it slowly and at full speed:
the env polls contacts after every substep at which the robot, from its clearance and a bound on its speed,
could be touching (far from obstacles, or slowly, it proves no contact can start within the step and polls
once; at full speed near the wall it polls most substeps). Each run
times (a) then (b) back to back and gives one ratio; the report is the median of ``--repeats`` ratios (a
shared machine drifts; paired ratios cancel most of it), with steps/s and the real-time factor.

    python scripts/bench_env.py                       # writes bench-out/env.md
    python scripts/bench_env.py --compare 50          # also 5 agents x 50 generated scenes on 2 workers
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim.agents import AGENTS  # noqa: E402
from sim.constants import CONTROL_HZ  # noqa: E402
from sim.env.nav import NavEnv  # noqa: E402
from sim.world.bullet import pb  # noqa: E402


def wall_scene():
    """A 13 m wall with the robot 0.30 m from it (0.12 m clearance), facing along it."""
    from planner.scene import parse_scene

    return parse_scene(
        {
            "format": "qfree-scene/1",
            "name": "along_a_wall",
            "bounds": [0, 0, 14, 4],
            "robot": {"radius": 0.18},
            "margin": 0.05,
            "start": [0.6, 1.7, 0.0],
            "goal": [13, 1.7],
            "obstacles": [{"vertices": [[0.5, 2.0], [13.5, 2.0], [13.5, 2.2], [0.5, 2.2]]}],
        }
    )


def paired(scene, steps: int, action) -> tuple[float, float]:
    """Median time [s] of one ``env.step`` and of its 24 bare substeps, sampled interleaved.

    Two envs on the same scene, both robots driving the same command: each control step times
    ``env.step`` on the first, then 24 ``stepSimulation`` calls on the second. Interleaving and medians
    over single steps keep a shared machine's bursts out of the ratio.
    """
    env, bare = NavEnv(scene=scene), NavEnv(scene=scene)
    env.reset(seed=0)
    bare.reset(seed=0)
    act = np.array(action, np.float32)
    bare.backend.robot.command(action[0] * bare.limits.max_speed, action[1] * bare.limits.max_omega)
    sub = round(bare.backend.physics_hz / CONTROL_HZ)
    cid = bare.backend.world.client
    t_env, t_bare = [], []
    clock = time.perf_counter
    for _ in range(steps):
        t0 = clock()
        env.step(act)
        t1 = clock()
        for _ in range(sub):
            pb.stepSimulation(physicsClientId=cid)
        t2 = clock()
        t_env.append(t1 - t0)
        t_bare.append(t2 - t1)
    env.close()
    bare.close()
    return statistics.median(t_env), statistics.median(t_bare)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="rooms_doors")
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--compare", type=int, default=0, help="also time qfree compare on this many scenes")
    ap.add_argument("--out", type=Path, default=ROOT / "bench-out" / "env.md")
    args = ap.parse_args()
    rows = []
    for label, scene, action, steps in (
        ("driving in the open", args.scene, (0.3, 0.2), args.steps),
        ("0.12 m from a wall, along it at 0.075 m/s", wall_scene(), (0.15, 0.0), 600),
        ("0.12 m from a wall, along it at 0.5 m/s (most substeps polled)", wall_scene(), (1.0, 0.0), 200),
    ):
        runs = [paired(scene, steps, action) for _ in range(args.repeats)]
        ratios = [e / b for e, b in runs]
        e = statistics.median(r[0] for r in runs)
        rows.append(
            f"| {label} | {1 / e:,.0f} steps/s ({1 / e / CONTROL_HZ:.0f}x real time) "
            f"| {statistics.median(ratios):.2f}x | {', '.join(f'{v:.2f}' for v in ratios)} |"
        )
    lines = [
        f"# Environment benchmark ({platform.python_implementation()} {platform.python_version()}, "
        f"{os.cpu_count()} cores, scene {args.scene}, {args.repeats} runs of {args.steps} steps)",
        "",
        "Command: `python scripts/bench_env.py " + " ".join(sys.argv[1:]) + "`",
        "",
        "env.step = 24 physics substeps + contact polling + 72-ray lidar + observation; the ratio is its",
        "median time over the median time of the same 24 substeps alone, sampled interleaved (runs: median).",
        "",
        "| env.step | rate (median) | cost / bare substeps | per run |",
        "|---|---|---|---|",
        *rows,
    ]
    if args.compare:
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [
                sys.executable,
                "-m",
                "sim.cli",
                "compare",
                "--family",
                "convex-sparse",
                "--episodes",
                str(args.compare),
                "--seed",
                "0",
                "--workers",
                "2",
                "--no-video",
                "--out",
                tmp,
            ]
            t = time.perf_counter()
            subprocess.run(cmd, check=True, cwd=ROOT, capture_output=True)
            wall = time.perf_counter() - t
        lines.append(
            f"| `qfree compare` {len(AGENTS)} agents x {args.compare} convex-sparse scenes, 2 workers, "
            "no video "
            f"| {wall / 60:.1f} min | |"
        )
    text = "\n".join(lines) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
