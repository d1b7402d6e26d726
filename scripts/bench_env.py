"""Environment benchmark: one ``qfree/Nav-v0`` step against the same physics substeps alone.

Both on the same freshly built world (scene ``--scene``) with the robot driving: (a) ``env.step`` (24 physics
substeps at 240 Hz with the contact step hook, the lidar ray casts, the observation), (b) 24 bare
``stepSimulation`` calls. Medians of ``--repeats`` runs of ``--steps`` control steps, alternating; prints
steps/s, the ratio and the real-time factor. Optionally times ``qfree compare`` (``--compare``).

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

from sim.bullet import pb  # noqa: E402
from sim.env import CONTROL_HZ, NavEnv  # noqa: E402


def env_steps(scene: str, steps: int) -> float:
    env = NavEnv(scene=scene)
    env.reset(seed=0)
    action = np.array([0.3, 0.2], np.float32)
    t = time.perf_counter()
    for _ in range(steps):
        env.step(action)
    dt = time.perf_counter() - t
    env.close()
    return steps / dt


def bare_steps(scene: str, steps: int) -> float:
    env = NavEnv(scene=scene)
    env.reset(seed=0)
    backend = env.backend
    backend.robot.command(0.15, 0.4)
    sub = round(backend.physics_hz / CONTROL_HZ)
    cid = backend.world.client
    t = time.perf_counter()
    for _ in range(steps):
        for _ in range(sub):
            pb.stepSimulation(physicsClientId=cid)
    dt = time.perf_counter() - t
    env.close()
    return steps / dt


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="rooms_doors")
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--compare", type=int, default=0, help="also time qfree compare on this many scenes")
    ap.add_argument("--out", type=Path, default=ROOT / "bench-out" / "env.md")
    args = ap.parse_args()
    env_rate, bare_rate = [], []
    for _ in range(args.repeats):
        env_rate.append(env_steps(args.scene, args.steps))
        bare_rate.append(bare_steps(args.scene, args.steps))
    e, b = statistics.median(env_rate), statistics.median(bare_rate)
    lines = [
        f"# Environment benchmark ({platform.python_implementation()} {platform.python_version()}, "
        f"{os.cpu_count()} cores, scene {args.scene}, {args.repeats} runs of {args.steps} steps, medians)",
        "",
        "Command: `python scripts/bench_env.py " + " ".join(sys.argv[1:]) + "`",
        "",
        "| measurement | median | runs |",
        "|---|---|---|",
        f"| env.step (24 substeps + contacts + 72-ray lidar + observation) | {e:,.0f} steps/s "
        f"({e / CONTROL_HZ:.0f}x real time) | {', '.join(f'{v:,.0f}' for v in env_rate)} |",
        f"| the same 24 substeps alone | {b:,.0f} steps/s | {', '.join(f'{v:,.0f}' for v in bare_rate)} |",
        f"| cost of an env step / bare substeps | {b / e:.2f}x | |",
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
            f"| `qfree compare` 5 agents x {args.compare} convex-sparse scenes, 2 workers, no video "
            f"| {wall / 60:.1f} min | |"
        )
    text = "\n".join(lines) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
