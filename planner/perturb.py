"""Maps that are wrong: seeded perturbations that make a scene's map differ from its world.

A perturbed scene marks obstacles ``in_map: false`` (in the world, missing from the map) or
``in_world: false`` (a phantom, in the map only); a map obstacle displaced or deformed is the world
obstacle kept with ``in_map: false`` plus its map copy with ``in_world: false``. Operations
(``OP[,OP...]``, applied in order):

- ``unmapped:F``: a fraction F of the world's obstacles missing from the map;
- ``blocker:K``: K obstacles missing from the map placed across the map's optimal path, each where the world
  still has a path (a replan is needed);
- ``phantom:K``: K map-only obstacles closing the narrowest places of the world's optimal path (in
  ``rooms-corridors``: doors the map shows closed);
- ``jitter:S``: every map vertex moved by Gaussian noise of S m;
- ``shift:D``, ``rotate:A``: the whole map mis-registered by D m in a random direction, or A degrees about the
  arena's centre;
- ``no_map``: the map holds no obstacle;
- ``dynamic:K,V``: K moving discs (0.25 m radius, never in a map) that cross the map's optimal path back and
  forth at V m/s, each sweeping 3 m across it at a seeded place along it (30 to 70 % of its length) and
  starting at a seeded point of its sweep, clear of the start and the goal.

Five more operations are not about the map but about the robot's senses and wheels; they leave the scene
as it is and are applied by the episode (:class:`sim.world.noise.Noise`), seeded by its seed:

- ``lidar_noise:S,P``: Gaussian noise of S m on every lidar range, and each ray lost (reading its maximum
  range) with probability P;
- ``odom:S``: the ``pose`` observation drifts by a random walk of S m per square root of metre travelled (the
  goal's distance and bearing are read from that pose);
- ``actuation:G``: each wheel's speed off by a gain error drawn once per episode, uniform in [-G, G];
- ``wheel_noise:S``: each wheel's speed off by a gain error drawn again at every control step, Gaussian with
  S standard deviation (slip, an uneven floor);
- ``delay:T``: every command reaches the wheels T s late (whole control steps; the robot stands until the
  first arrives): a transport delay, where ``latency`` (:mod:`sim.episode.think`) delays the decision.

Deterministic per (scene, operations, seed). The walls are always known.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import LineString, Point, Polygon, box

from planner.errors import UsageError
from planner.scene import Obstacle, Scene

NOISE_OPS = ("lidar_noise", "odom", "actuation", "wheel_noise", "delay")
"""The operations on the robot's senses and wheels (the episode applies them; the scene is unchanged)."""
OPS = ("unmapped", "blocker", "phantom", "jitter", "shift", "rotate", "no_map", "dynamic", *NOISE_OPS)
"""The perturbation operations."""
TWO_VALUES = ("lidar_noise", "dynamic")
"""Operations that take two numbers (``name:A,B``)."""
MAX_COUNT = 50
"""Most blockers or phantoms one operation places [-]."""


@dataclass(frozen=True, slots=True)
class Op:
    name: str
    value: float = 0.0
    value2: float | None = None
    """The second number of a two-number operation (``lidar_noise:S,P``)."""

    def __str__(self) -> str:
        if self.name == "no_map":
            return self.name
        return f"{self.name}:{self.value:g}" + ("" if self.value2 is None else f",{self.value2:g}")

    @property
    def is_noise(self) -> bool:
        return self.name in NOISE_OPS


def _parts(text: str) -> list[str]:
    """The operations' texts: commas separate them, except the one inside ``lidar_noise:S,P``."""
    out: list[str] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        if ":" not in part and out and out[-1].partition(":")[0] in TWO_VALUES and "," not in out[-1]:
            out[-1] = f"{out[-1]},{part}"
        else:
            out.append(part)
    return out


def parse_ops(text: str, where: str = "--perturb") -> tuple[Op, ...]:
    """``"unmapped:0.25,blocker:1"`` as operations; a malformed one is a :class:`UsageError` naming it."""
    ops = []
    for part in _parts(text):
        name, _, arg = part.partition(":")
        if name not in OPS:
            raise UsageError(f"{where}: unknown perturbation {name!r} (choose from {', '.join(OPS)})")
        if name == "no_map":
            if arg:
                raise UsageError(f"{where}: no_map takes no value, got {part!r}")
            ops.append(Op(name))
            continue
        if name in TWO_VALUES:
            first, comma, second = arg.partition(",")
            if not comma:
                raise UsageError(f"{where}: {name} needs two numbers, as in {name}:0.02,0.05, got {part!r}")
            value, value2 = _number(where, name, first, part), _number(where, name, second, part)
            if name == "dynamic":
                if value != int(value) or value > MAX_COUNT:
                    raise UsageError(
                        f"{where}: dynamic's count is a whole number from 0 to {MAX_COUNT}, got {value:g}"
                    )
                if not 0 < value2 <= 2.0:
                    raise UsageError(
                        f"{where}: dynamic's speed is more than 0 and at most 2 m/s, got {value2:g}"
                    )
                ops.append(Op(name, value, value2))
                continue
            if value > 1.0:
                raise UsageError(f"{where}: {name}'s range noise is at most 1 m, got {value:g}")
            if value2 >= 1.0:
                raise UsageError(f"{where}: {name}'s dropout is a probability below 1, got {value2:g}")
            ops.append(Op(name, value, value2))
            continue
        value = _number(where, name, arg, part)
        if name == "odom" and value > 1.0:
            raise UsageError(f"{where}: odom is at most 1 m per square root of metre, got {value:g}")
        if name in ("actuation", "wheel_noise") and value > 0.5:
            raise UsageError(f"{where}: {name} is a gain error of at most 0.5, got {value:g}")
        if name == "delay" and value > 2.0:
            raise UsageError(f"{where}: delay is at most 2 s, got {value:g}")
        if name == "unmapped" and value > 1:
            raise UsageError(f"{where}: unmapped is a fraction from 0 to 1, got {value:g}")
        if name in ("blocker", "phantom") and (value != int(value) or value > MAX_COUNT):
            raise UsageError(f"{where}: {name} is a whole number from 0 to {MAX_COUNT}, got {value:g}")
        if name in ("jitter", "shift") and value > 10.0:
            raise UsageError(f"{where}: {name} is at most 10 m, got {value:g}")
        if name == "rotate" and value > 180:
            raise UsageError(f"{where}: rotate is at most 180 degrees, got {value:g}")
        ops.append(Op(name, value))
    return tuple(ops)


def _number(where: str, name: str, arg: str, part: str) -> float:
    try:
        value = float(arg)
    except ValueError:
        raise UsageError(f"{where}: {name} needs a number, as in {name}:1, got {part!r}") from None
    if not math.isfinite(value) or value < 0:
        raise UsageError(f"{where}: {name} needs a finite number >= 0, got {arg!r}")
    return value


def describe(ops: tuple[Op, ...]) -> str:
    """The operations as one string (``"unmapped:0.25,blocker:1"``; ``""`` for none)."""
    return ",".join(str(o) for o in ops)


def perturb(scene: Scene, ops: tuple[Op, ...] | str, seed: int) -> Scene:
    """The scene with its map perturbed by ``ops``; deterministic per (scene, ops, seed)."""
    if isinstance(ops, str):
        ops = parse_ops(ops)
    from planner.scene import parse_scene

    source = scene.source
    for k, op in enumerate(o for o in ops if not o.is_noise):  # noise leaves the scene as it is
        rng = np.random.default_rng([seed, k, zlib.crc32(f"{scene.name}/{op}".encode())])
        if op.name == "dynamic":
            scene = _dynamic(scene, op.value, float(op.value2 or 0.0), rng)
        else:
            scene = _APPLY[op.name](scene, op.value, rng)
    return parse_scene(scene.to_dict(), source)  # the perturbed scene is a valid scene file


# --------------------------------------------------------------------------------------------------
# the operations


def _unmapped(scene: Scene, fraction: float, rng) -> Scene:
    real = [i for i, o in enumerate(scene.obstacles) if o.in_world and o.in_map]
    drop = set(rng.permutation(real)[: math.floor(fraction * len(real) + 0.5)].tolist()) if real else set()
    return replace(
        scene,
        obstacles=tuple(replace(o, in_map=False) if i in drop else o for i, o in enumerate(scene.obstacles)),
    )


def _no_map(scene: Scene, _value: float, _rng) -> Scene:
    kept = tuple(replace(o, in_map=False) for o in scene.obstacles if o.in_world)
    return replace(scene, obstacles=kept)


def _optimal_path(scene: Scene) -> LineString | None:
    from planner.plan import prepare

    result = prepare(scene).query(scene.start[:2], scene.goal)
    return LineString(result.waypoints) if result.solved and result.length > 0 else None


def _blocker(scene: Scene, count: float, rng) -> Scene:
    """Unmapped slabs across the map's optimal path, each where the world keeps a path."""
    from planner.plan import Status, prepare

    added: list[Obstacle] = []
    r = scene.robot_radius + scene.margin
    for k in range(int(count)):
        current = replace(scene, obstacles=scene.obstacles + tuple(added))
        path = _optimal_path(current.as_map())
        if path is None:
            break
        for _ in range(30):
            s = float(rng.uniform(0.3, 0.7)) * path.length
            p = path.interpolate(s)
            a, b = path.interpolate(max(0.0, s - 0.05)), path.interpolate(min(path.length, s + 0.05))
            heading = math.atan2(b.y - a.y, b.x - a.x)
            half = r + 0.2 + float(rng.uniform(0.0, 0.3))  # wider than the robot's C-space disc
            slab = affinity.rotate(box(-0.1, -half, 0.1, half), heading, origin=(0, 0), use_radians=True)
            slab = _inside(scene, affinity.translate(slab, p.x, p.y))
            if (
                slab is None
                or slab.distance(Point(scene.start[:2])) < r + 0.3
                or slab.distance(Point(scene.goal)) < r + 0.3
            ):
                continue
            candidate = Obstacle(f"blocker{k}", _ring(slab), 0.5, in_map=False)
            world = replace(current, obstacles=current.obstacles + (candidate,)).as_world()
            if prepare(world).query(world.start[:2], world.goal).status is Status.SOLVED:
                added.append(candidate)
                break
    return replace(scene, obstacles=scene.obstacles + tuple(added))


DYNAMIC_RADIUS = 0.25
"""Radius of a ``dynamic`` disc [m]."""
DYNAMIC_SWEEP = 3.0
"""Length of a ``dynamic`` disc's sweep across the path [m]."""


def _dynamic(scene: Scene, count: float, speed: float, rng) -> Scene:
    """Moving discs crossing the map's optimal path (in the world, never in a map)."""
    from planner.scene import Motion

    path = _optimal_path(scene.as_map())
    if path is None:
        return scene
    xmin, ymin, xmax, ymax = scene.bounds
    rad = DYNAMIC_RADIUS
    clear = scene.robot_radius + rad + 0.3
    added: list[Obstacle] = []
    ring = [(rad * math.cos(a), rad * math.sin(a)) for a in np.arange(12) * (2 * math.pi / 12)]
    for k in range(int(count)):
        for _ in range(30):
            s = float(rng.uniform(0.3, 0.7)) * path.length
            p = path.interpolate(s)
            a, b = path.interpolate(max(0.0, s - 0.05)), path.interpolate(min(path.length, s + 0.05))
            heading = math.atan2(b.y - a.y, b.x - a.x)
            nx, ny = -math.sin(heading), math.cos(heading)
            half = DYNAMIC_SWEEP / 2
            ends = [(p.x - half * nx, p.y - half * ny), (p.x + half * nx, p.y + half * ny)]
            ends = [
                (min(max(x, xmin + rad), xmax - rad), min(max(y, ymin + rad), ymax - rad)) for x, y in ends
            ]
            sweep = LineString(ends)
            if (
                sweep.length < 1.0
                or sweep.distance(Point(scene.start[:2])) < clear
                or sweep.distance(Point(scene.goal)) < clear
            ):
                continue
            begin = sweep.interpolate(float(rng.uniform(0.0, 1.0)) * sweep.length)
            waypoints = ((begin.x, begin.y), ends[1], ends[0])  # from a seeded point, then back and forth
            verts = tuple((round(begin.x + x, 6), round(begin.y + y, 6)) for x, y in ring)
            motion = Motion(tuple((round(x, 6), round(y, 6)) for x, y in waypoints), speed)
            added.append(Obstacle(f"dynamic{k}", verts, 0.5, in_map=False, motion=motion))
            break
    return replace(scene, obstacles=scene.obstacles + tuple(added))


def _phantom(scene: Scene, count: float, rng) -> Scene:
    """Map-only discs closing the narrowest places of the world's optimal path."""
    path = _optimal_path(scene.as_world())
    if path is None:
        return scene
    world = scene.as_world()
    xmin, ymin, xmax, ymax = scene.bounds
    solid = shapely.union_all(
        [o.polygon for o in world.obstacles]
        + [box(xmin - 1, ymin - 1, xmax + 1, ymax + 1).difference(box(*scene.bounds))]
    )
    r = scene.robot_radius + scene.margin
    samples = [path.interpolate(d) for d in np.arange(0.0, path.length, 0.05)]
    ends = (Point(scene.start[:2]), Point(scene.goal))
    candidates = sorted(
        (solid.distance(p), i)
        for i, p in enumerate(samples)
        if min(p.distance(e) for e in ends) > 2 * r + 0.3
    )
    added: list[Obstacle] = []
    used: list[Point] = []
    for clearance, i in candidates:
        if len(added) >= int(count):
            break
        p = samples[i]
        if any(p.distance(u) < 1.0 for u in used):
            continue
        jitter = float(rng.uniform(0.0, 0.05))
        disc = _inside(scene, p.buffer(clearance + 0.1 + jitter, quad_segs=4))
        if disc is None or any(disc.distance(e) < r for e in ends):
            continue
        used.append(p)
        added.append(Obstacle(f"phantom{len(added)}", _ring(disc), 0.5, in_world=False))
    return replace(scene, obstacles=scene.obstacles + tuple(added))


def _displace(scene: Scene, move, suffix: str) -> Scene:
    """Each map obstacle replaced by ``move(polygon)``: the world keeps the original (``in_map`` false)."""
    out: list[Obstacle] = []
    for o in scene.obstacles:
        if not o.in_map:
            out.append(o)
            continue
        moved = _inside(scene, move(o.polygon))
        if o.in_world:
            out.append(replace(o, in_map=False))
        if moved is not None:
            out.append(
                Obstacle(f"{o.name[: 60 - len(suffix)]}.{suffix}", _ring(moved), o.height, in_world=False)
            )
    return replace(scene, obstacles=tuple(out))


def _jitter(scene: Scene, sigma: float, rng) -> Scene:
    def move(poly: Polygon):
        pts = np.asarray(poly.exterior.coords)[:-1]
        moved = Polygon(pts + rng.normal(0.0, sigma, pts.shape))
        return moved if moved.is_valid and moved.area > 0 else moved.convex_hull

    return _displace(scene, move, "jitter")


def _shift(scene: Scene, distance: float, rng) -> Scene:
    angle = float(rng.uniform(0, 2 * math.pi))
    dx, dy = distance * math.cos(angle), distance * math.sin(angle)
    return _displace(scene, lambda p: affinity.translate(p, dx, dy), "shift")


def _rotate(scene: Scene, degrees: float, rng) -> Scene:
    xmin, ymin, xmax, ymax = scene.bounds
    centre = ((xmin + xmax) / 2, (ymin + ymax) / 2)
    sign = 1.0 if rng.random() < 0.5 else -1.0
    return _displace(scene, lambda p: affinity.rotate(p, sign * degrees, origin=centre), "rotate")


_APPLY = {
    "unmapped": _unmapped,
    "blocker": _blocker,
    "phantom": _phantom,
    "jitter": _jitter,
    "shift": _shift,
    "rotate": _rotate,
    "no_map": _no_map,
}


def _inside(scene: Scene, poly) -> Polygon | None:
    """The largest piece of ``poly`` inside the bounds, simplified to a valid simple polygon (or None)."""
    clipped = poly.intersection(box(*scene.bounds))
    parts = [g for g in shapely.get_parts(clipped) if isinstance(g, Polygon) and g.area > 1e-4 * scene.scale]
    if not parts:
        return None
    best = max(parts, key=lambda g: g.area)
    return Polygon(best.exterior).simplify(1e-6 * scene.scale)


def _ring(poly: Polygon) -> tuple[tuple[float, float], ...]:
    pts = np.asarray(shapely.geometry.polygon.orient(poly, 1.0).exterior.coords)[:-1]
    return tuple((round(float(x), 9), round(float(y), 9)) for x, y in pts)
