"""What a ROS 2 bag costs a run: :func:`sim.episode.loop.run_episode` (PyBullet, the three proofs' contact
and geometric checks, no video) with and without ``bag_to``, and, against ``--baseline DIR`` (a checkout of
another commit), what the same runs without a bag cost there.

Each case runs ``--repeats`` rounds; a round is a fresh interpreter of this checkout (the episode once
untimed, for the imports, numba's cache and rosbags' serialisers, then once without and once with a bag)
followed by one of the baseline's (the same, without a bag), so the machine's noise falls on every mode
alike; the medians and their ratios are reported, with the bag's size and the one-off cost of importing
rosbags that a ``qfree run --bag`` process pays once::

    python scripts/bench_bag.py --repeats 5 --baseline /path/to/other/checkout

Writes ``bench-out/bag.md`` with the command, the commit and the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sim.output.provenance import machine, short_commit  # noqa: E402

CASES = (
    ("u_trap", "planned", "disc"),
    ("rooms_doors", "hybrid", "disc"),
    ("cylinder-field:0", "hybrid", "jackal"),
)
"""(scene, agent, robot): a bundled scene or ``family:seed`` of a generated one."""

WORKER = r"""
import json, sys, tempfile, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from planner.generate import generate_scene
from planner.scene import load_scene
from sim.episode.config import EpisodeConfig, with_robot
from sim.episode.loop import run_episode

scene_ref, agent, robot, repeats, modes = sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]), sys.argv[6]
if ":" in scene_ref:
    family, seed = scene_ref.split(":")
    scene = generate_scene(family, int(seed), 0)
else:
    scene = load_scene(scene_ref)
config = EpisodeConfig(**with_robot(scene, robot), agent=agent, camera=False)
t0 = time.perf_counter()
if "bag" in modes:
    import sim.episode.bag  # noqa: F401
imported = time.perf_counter() - t0
out = {m: [] for m in modes.split(",")}
size = steps = 0
with tempfile.TemporaryDirectory() as tmp:
    for k in range(repeats + 1):
        for mode in out:
            bag = Path(tmp) / f"{k}-{mode}.mcap" if mode == "bag" else None
            t = time.perf_counter()
            r = run_episode(config, bag_to=bag) if bag is not None else run_episode(config)
            wall = time.perf_counter() - t
            if k:  # the first round warms up
                out[mode].append(wall)
            if bag is not None:
                size = bag.stat().st_size
            steps = r.steps
print(json.dumps({"times": out, "steps": steps, "bag_bytes": size, "import_s": imported}))
"""


def _run(root: Path, case, repeats: int, modes: str) -> dict:
    scene, agent, robot = case
    cmd = [sys.executable, "-c", WORKER, str(root), scene, agent, robot, str(repeats), modes]
    env = {**os.environ, "PYTHONPATH": str(root)}
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tempfile.gettempdir())
    if done.returncode:
        raise SystemExit(f"error: {scene} in {root}: {done.stderr.strip().splitlines()[-1]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _commit(root: Path) -> str:
    out = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True)
    return out.stdout.decode().strip() or "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="timed runs of each mode (default: %(default)s)")
    ap.add_argument(
        "--baseline", type=Path, default=None, help="a checkout of another commit to run without a bag"
    )
    ap.add_argument(
        "--scenes", default=",".join(c[0] for c in CASES), help="the cases to run, by scene (default: all)"
    )
    ap.add_argument("--out", type=Path, default=ROOT / "bench-out", help="(default: bench-out)")
    args = ap.parse_args(argv)
    rows = []
    for case in (c for c in CASES if c[0] in args.scenes.split(",")):
        times: dict[str, list[float]] = {"plain": [], "bag": [], "base": []}
        for _ in range(args.repeats):
            mine = _run(ROOT, case, 1, "plain,bag")
            times["plain"] += mine["times"]["plain"]
            times["bag"] += mine["times"]["bag"]
            if args.baseline:
                times["base"] += _run(args.baseline, case, 1, "plain")["times"]["plain"]
        plain, bag = (statistics.median(times[m]) for m in ("plain", "bag"))
        other = statistics.median(times["base"]) if args.baseline else None
        rows.append((case, mine, plain, bag, other))
    command = "python scripts/bench_bag.py " + " ".join(argv if argv is not None else sys.argv[1:])
    against = f", the baseline at commit {_commit(args.baseline)}" if args.baseline else ""
    lines = [
        "# What a ROS 2 bag costs a run",
        "",
        f"`{command}` at commit {short_commit()} on {machine()}{against}: medians of "
        f"{args.repeats} rounds, PyBullet, no video, no camera.",
        "",
        "| scene | agent | robot | steps | without a bag [s] | with a bag [s] | bag / without | bag [MB] |"
        + (" baseline without [s] | this / baseline |" if args.baseline else ""),
        "|---|---|---|---|---|---|---|---|" + ("---|---|" if args.baseline else ""),
    ]
    for (scene, agent, robot), mine, plain, bag, other in rows:
        line = (
            f"| {scene} | {agent} | {robot} | {mine['steps']} | {plain:.3f} | {bag:.3f} | "
            f"{bag / plain:.2f} | {mine['bag_bytes'] / 1e6:.2f} |"
        )
        if other is not None:
            line += f" {other:.3f} | {plain / other:.3f} |"
        lines.append(line)
    imports = statistics.median(m["import_s"] for _, m, *_ in rows)
    lines += ["", f"Importing rosbags and its message types, once a process: {imports:.2f} s (median)."]
    text = "\n".join(lines) + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bag.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
