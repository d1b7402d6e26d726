"""A polygon robot driven in PyBullet on random scenes it was not tuned on: every episode's three proofs.

Each scene is two rooms joined by a straight corridor, or by a corridor with two bends at junctions where the
robot can turn in place, of a random width between the footprint's width plus margins and its circumscribed
disc's diameter; the footprint is a random rectangle, a notched rectangle (concave) or a T, the start heading
random. The planned agent plans in (x, y, theta) and drives the motions; the row says whether the plan was
needed (the circumscribed disc had no path), and every proof's value.

    python scripts/measure_footprint.py --scenes 12 --seed 0
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.cspace import convex_decomposition  # noqa: E402
from planner.footprint import disc_bounds  # noqa: E402
from planner.scene import parse_scene  # noqa: E402
from sim.episode.config import EpisodeConfig  # noqa: E402
from sim.episode.loop import run_episode  # noqa: E402


def footprint(rng) -> tuple[str, list[tuple[float, float]]]:
    kind = ("rectangle", "notched", "tee")[int(rng.integers(3))]
    back, front = float(rng.uniform(0.12, 0.25)), float(rng.uniform(0.3, 0.6))
    half = float(rng.uniform(0.12, 0.2))
    if kind == "rectangle":
        pts = [(-back, -half), (front, -half), (front, half), (-back, half)]
    elif kind == "notched":  # a notch in the left side, clear of the inscribed disc
        a, b = 0.55 * front, 0.85 * front
        pts = [
            (-back, -half),
            (front, -half),
            (front, half),
            (b, half),
            (b, 0.5 * half),
            (a, 0.5 * half),
            (a, half),
            (-back, half),
        ]
    else:  # a T: a cross bar at the front
        bar = half + float(rng.uniform(0.05, 0.12))
        pts = [
            (-back, -half),
            (0.7 * front, -half),
            (0.7 * front, -bar),
            (front, -bar),
            (front, bar),
            (0.7 * front, bar),
            (0.7 * front, half),
            (-back, half),
        ]
    return kind, pts


def scene(rng, k: int) -> tuple[dict, float]:
    """A scene and its corridor's width [m]."""
    import shapely
    from shapely.geometry import box

    kind, pts = footprint(rng)
    ys = [y for _, y in pts]
    width = max(ys) - min(ys)
    reach = max(math.hypot(x, y) for x, y in pts)
    w = float(rng.uniform(width + 0.15, min(2 * reach, width + 0.45)))
    bends = bool(rng.integers(2))
    room = 4.0
    if bends:
        j = 2 * reach + 0.3  # a junction square the robot turns in
        parts = [
            box(0.2, 0.2, room, room - 0.2),
            box(room, 2 - w / 2, room + 3, 2 + w / 2),
            box(room + 3, 2 - j / 2, room + 3 + j, 2 + j / 2),
            box(room + 3 + j / 2 - w / 2, 2 + j / 2, room + 3 + j / 2 + w / 2, 5.5),
            box(room + 3, 5.5, room + 3 + j, 5.5 + j),
            box(room + 3 + j, 5.5 + j / 2 - w / 2, room + 6 + j, 5.5 + j / 2 + w / 2),
            box(room + 6 + j, 4.0, room + 10 + j, 8.0),
        ]
        xmax, ymax = room + 10.2 + j, 8.2
        goal = [room + 8 + j, 6.0]
    else:
        parts = [
            box(0.2, 0.2, room, room - 0.2),
            box(room, 2 - w / 2, room + 2, 2 + w / 2),
            box(room + 2, 0.2, 2 * room + 2, room - 0.2),
        ]
        xmax, ymax = 2 * room + 2.2, room
        goal = [2 * room, 2.0]
    walls = box(0, 0, xmax, ymax).difference(shapely.union_all(parts))
    pieces = [p for part in shapely.get_parts(walls) for p in convex_decomposition(part)]
    return {
        "format": "qfree-scene/1",
        "name": f"held_out_{k}_{kind}_{'bends' if bends else 'straight'}",
        "bounds": [0, 0, xmax, ymax],
        "robot": {"footprint": [list(p) for p in pts]},
        "margin": 0.05,
        "start": [1.5, 2.0, float(rng.uniform(-math.pi, math.pi))],
        "goal": goal,
        "obstacles": [
            {"name": f"w{i}", "vertices": [[float(x), float(y)] for x, y in p]} for i, p in enumerate(pieces)
        ],
    }, w


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--camera", action="store_true", help="also the camera proof (slower)")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    print(
        "| scene | corridor m | circumscribed disc | outcome | contacts | overlap px | min clearance m | "
        "max lateral m | wall s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    passed = 0
    for k in range(args.scenes):
        data, width = scene(rng, k)
        s = parse_scene(data)
        verdict = disc_bounds(s, s.footprint).verdict
        t0 = time.perf_counter()
        r = run_episode(EpisodeConfig(world=s, camera=args.camera, fps=10))
        p = r.proofs
        passed += r.passed
        print(
            f"| {data['name']} | {width:.3f} | {verdict} | {r.outcome} | {p['contacts']} | "
            f"{p['overlap_pixels']} | "
            f"{p['min_clearance_m']:.4f} | {r.agent_stats.get('max_lateral_m') or 0:.4f} | "
            f"{time.perf_counter() - t0:.1f} |"
        )
    print(
        f"\n{passed} of {args.scenes} passed (reached the goal, 0 contacts, clearance >= 0"
        f"{', 0 overlap pixels' if args.camera else ''})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
