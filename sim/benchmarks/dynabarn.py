"""DynaBARN's worlds, made by its generator's method: moving cylinders on polynomial trajectories across a
walled arena (Nair et al., "DynaBARN: Benchmarking Metric Ground Navigation in Dynamic Environments", SSRR
2022; the generator github.com/aninair1905/DynaBARN, ``create_plugin_polynomial.py`` and
``polynomial_fit.py``; the arena, start and goal from the BARN Challenge's ``run.py`` and its
``jackal_helper/worlds/DynaBARN/world_N.world``).

The challenge's 60 worlds keep their obstacles' trajectories in compiled Gazebo plugins, which
:func:`official_worlds` reads (:mod:`sim.benchmarks.plugins`) from a clone of the challenge's repository;
without one, these are worlds *from the same distribution*, drawn by the same method, seeded:

- The arena: walls 0.5 m thick at x = -10 (y from -10 to 10) and y = +/-10 (x from -10 to 10), open to +x;
  the robot starts at (11, 0) heading 3.14 rad (``run.py``'s INIT_POSITION) and its goal is (-9, 0), 20 m
  ahead; the same success (1 m), collision and time-limit rules as BARN (:mod:`sim.benchmarks.barn`).
- A world's tier is its index's: worlds 0-19 easy (5 to 14 obstacles), 20-39 medium (15 to 19), 40-59 hard
  (20 to 24), as the official worlds have them (their ``<plugin>`` counts).
- An obstacle is a 0.5 m-radius cylinder, 1 m tall (the 16-gon that contains it), whose trajectory is the
  generator's (:func:`trajectory`): a polynomial of a random order through ``order + 1`` random integer points
  of [-10, 10]^2, sampled at ten x from -10 to 10 and where it crosses the arena's edges, kept inside the
  arena, from one edge to another (either way); each stretch at a speed drawn from the tier's speeds (0.1 m/s
  apart) with a normal weight about the trajectory's mean speed. It loops as the plugin's animation does:
  after the last keyframe it starts again from the first.
- The tiers' speeds (easy 0.5-0.9 m/s, medium 1.0-1.4, hard 1.5-1.9) are those between the keyframes of the
  challenge's 600 plugins (``scripts/dynabarn_keyframes.py`` reads them); the orders (easy 1-2, medium 3-5,
  hard 4-6) and the speed spread are estimates from polynomial fits of those keyframes (the generator's
  order and spread are command-line arguments that no file records).
- Gazebo interpolates an animation's keyframes with a spline; qfree goes straight between them.
- A run's obstacles are where their animations are at a time drawn per run from [0, :data:`START_SPREAD`):
  the challenge starts its clock seconds after the world has loaded (a 5 s wait, the reset, the navigation
  stack's start), so no two runs meet the obstacles in the same place.
- The optimal time is 20 m over 2 m/s, 10 s (:data:`OPTIMAL_TIME`). The challenge's ``run.py`` computes it
  from ``GOAL_POSITION[0] - INIT_POSITION[0]``, a negative length, which makes every success score 0.125;
  qfree scores with the 10 s.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.errors import SceneError
from planner.scene import FORMAT, Motion, Scene, parse_scene, printable

START = (11.0, 0.0, 3.14)
"""Where every run starts (x, y [m], heading [rad]): ``run.py``'s INIT_POSITION for worlds 300 to 359."""
GOAL = (-9.0, 0.0)
"""The goal: the start plus ``run.py``'s GOAL_POSITION (-20, 0) [m]."""
OPTIMAL_TIME = 10.0
"""The straight 20 m over 2 m/s [s]."""
HALF = 10.0
"""The arena is [-10, 10]^2 [m]; its walls are centred on x = -10 and y = +/-10."""
WALL = 0.5
"""The walls' thickness [m]."""
RADIUS = 0.5
"""A moving cylinder's radius [m]."""
HEIGHT = 1.0
"""The walls' and the cylinders' height [m]."""
SIDES = 16
"""A cylinder is the regular 16-gon that contains it (0.01 m beyond the circle at its corners)."""
WORLDS = 60
START_SPREAD = 10.0
"""A run's obstacles start at their animations' time drawn from [0, this) [s]."""
SAMPLES = 10
"""The generator samples the polynomial at this many x from -10 to 10."""
STREAM = 7
"""The seed stream's id (distinct from :mod:`planner.generate`'s families)."""


@dataclass(frozen=True, slots=True)
class Tier:
    """One of DynaBARN's three tiers: obstacles per world, polynomial orders, speeds [m/s] (low, high
    exclusive, 0.1 m/s apart) and the spread of a trajectory's speeds about its mean [m/s]."""

    name: str
    obstacles: tuple[int, int]
    orders: tuple[int, int]
    speeds: tuple[float, float]
    spread: tuple[float, float] = (0.05, 0.2)

    def speed_grid(self) -> np.ndarray:
        lo, hi = self.speeds
        return np.array([round(lo + 0.1 * k, 1) for k in range(round((hi - lo) / 0.1))])


TIERS = (
    Tier("easy", (5, 14), (1, 2), (0.5, 1.0)),
    Tier("medium", (15, 19), (3, 5), (1.0, 1.5)),
    Tier("hard", (20, 24), (4, 6), (1.5, 2.0)),
)


def tier_of(world: int) -> Tier:
    """Worlds 0-19 easy, 20-39 medium, 40-59 hard."""
    return TIERS[min(world // 20, 2)]


def _on_edge(p) -> bool:
    return abs(p[0]) == HALF or abs(p[1]) == HALF


def _edge_point(rng: np.random.Generator) -> tuple[float, float]:
    """A random point on the arena's edge, as the generator draws one."""
    r = float(rng.uniform(-HALF, HALF))
    side = HALF if rng.integers(2) else -HALF
    return (side, r) if rng.integers(2) else (r, side)


def _crossings(poly: np.poly1d, level: float) -> list[float]:
    """Where ``poly`` is ``level``: its roots, if all are real (the generator keeps none otherwise)."""
    roots = (poly - level).roots
    return [] if np.any(np.imag(roots)) else [float(x) for x in np.real(roots)]


def trajectory(rng: np.random.Generator, order: int) -> list[tuple[float, float]]:
    """One obstacle's waypoints by the generator's method (``get_random_traj_points``): ``order + 1`` random
    integer points (drawn again until their x are distinct, so the fit is exact), the polynomial through
    them, sampled at :data:`SAMPLES` x, at those points and where it meets the arena's edges, the points
    inside the arena in
    order of x, between two points on its edge (random ones where the curve meets fewer than two), either
    way."""
    while True:
        xs = rng.integers(-10, 11, order + 1).astype(float)
        ys = rng.integers(-10, 11, order + 1).astype(float)
        if len(set(xs.tolist())) == order + 1:
            break
    poly = np.poly1d(np.polyfit(xs, ys, order))
    grid = np.linspace(-HALF, HALF, SAMPLES)
    pts = list(zip(grid.tolist(), poly(grid).tolist(), strict=True))
    pts += list(zip(xs.tolist(), ys.tolist(), strict=True))  # the points it was fitted through
    pts += [(x, HALF) for x in _crossings(poly, HALF)] + [(x, -HALF) for x in _crossings(poly, -HALF)]
    pts += [(HALF, float(poly(HALF))), (-HALF, float(poly(-HALF)))]
    inside = [p for p in pts if -HALF <= p[0] <= HALF and -HALF <= p[1] <= HALF]
    inside = sorted(dict.fromkeys(inside), key=lambda p: p[0])
    edge = [p for p in inside if _on_edge(p)]
    middle = [p for p in inside if not _on_edge(p)]
    while len(edge) < 2:
        edge.append(_edge_point(rng))
    edge.sort(key=lambda p: p[0])
    way = [edge[0], *middle, edge[-1]]
    if rng.integers(2):
        way.reverse()
    return way


def keyframe_times(rng: np.random.Generator, way, tier: Tier) -> list[float]:
    """Each waypoint's time (``calc_time``): a mean speed and a spread drawn for the trajectory, then each
    stretch at a speed of the tier's grid, weighted by the normal density about the mean."""
    mean = round(float(rng.uniform(*tier.speeds)), 1)
    spread = round(float(rng.uniform(*tier.spread)), 2)
    grid = tier.speed_grid()
    weight = np.exp(-0.5 * ((grid - mean) / spread) ** 2)
    weight /= weight.sum()
    times = [0.0]
    for a, b in zip(way[:-1], way[1:], strict=True):
        times.append(times[-1] + math.dist(a, b) / float(rng.choice(grid, p=weight)))
    return times


@dataclass(frozen=True, slots=True)
class Mover:
    """One obstacle's keyframes: waypoints [m] and their times [s]."""

    waypoints: tuple[tuple[float, float], ...]
    times: tuple[float, ...]

    def at(self, t: float) -> tuple[float, float]:
        """Where it is at animation time ``t`` (looped) [m]: the scene's keyframed motion
        (:class:`planner.scene.Motion`) from its first keyframe."""
        dx, dy = Motion(self.waypoints, 0.0, self.times).at(t)
        x0, y0 = self.waypoints[0]
        return x0 + dx, y0 + dy

    def started_at(self, t0: float) -> tuple[list[tuple[float, float]], list[float]]:
        """The same loop seen from animation time ``t0``: keyframes from where it is then, through the rest
        of the loop, the jump back to the first keyframe, to where it was at ``t0`` again."""
        period = self.times[-1]
        t0 = t0 % period
        here = self.at(t0)
        after = [(p, t - t0) for p, t in zip(self.waypoints, self.times, strict=True) if t > t0]
        before = [(p, t + period - t0) for p, t in zip(self.waypoints, self.times, strict=True) if t <= t0]
        keys = [(here, 0.0), *after, *before, (here, period)]
        return [p for p, _ in keys], [t for _, t in keys]


def world_movers(world: int, seed: int = 0) -> tuple[Mover, ...]:
    """A world's obstacles, drawn from ``numpy.random.Generator(PCG64([seed, world, STREAM]))``."""
    tier = tier_of(world)
    rng = np.random.Generator(np.random.PCG64([seed, world, STREAM]))
    count = int(rng.integers(tier.obstacles[0], tier.obstacles[1] + 1))
    movers = []
    for _ in range(count):
        way = trajectory(rng, int(rng.integers(tier.orders[0], tier.orders[1] + 1)))
        times = keyframe_times(rng, way, tier)
        movers.append(Mover(tuple((_r(x), _r(y)) for x, y in way), tuple(_r(t) for t in times)))
    return tuple(movers)


def _r(x: float) -> float:
    return round(float(x), 4)


def _cylinder(centre) -> list[list[float]]:
    reach = RADIUS / math.cos(math.pi / SIDES)
    return [
        [
            _r(centre[0] + reach * math.cos(2 * math.pi * (k + 0.5) / SIDES)),
            _r(centre[1] + reach * math.sin(2 * math.pi * (k + 0.5) / SIDES)),
        ]
        for k in range(SIDES)
    ]


def _box(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def walls() -> list[dict]:
    """The arena's three walls as obstacles."""
    h, w = HALF, WALL / 2
    return [
        {"name": "back_wall", "vertices": _box(-h - w, -h, -h + w, h), "height": HEIGHT},
        {"name": "top_wall", "vertices": _box(-h, h - w, h, h + w), "height": HEIGHT},
        {"name": "bottom_wall", "vertices": _box(-h, -h - w, h, -h + w), "height": HEIGHT},
    ]


BOUNDS = (-HALF - RADIUS - 0.1, -HALF - RADIUS - 0.1, START[0] + 1.0, HALF + RADIUS + 0.1)
"""The scene's bounds: the arena, the cylinders' reach beyond its edges, and the start outside it [m]."""


def dynabarn_scene(world: int, seed: int = 0, start_time: float = 0.0, robot: str = "jackal") -> Scene:
    """World ``world`` of the distribution (seeded by ``seed``) as a qfree scene, its obstacles where their
    animations are at ``start_time``."""
    return movers_scene(f"dynabarn_{world}", world_movers(world, seed), start_time, robot)


def movers_scene(name: str, movers, start_time: float = 0.0, robot: str = "jackal") -> Scene:
    """The arena with ``movers`` (:class:`Mover`), each where its animation is at ``start_time``, as a qfree
    scene named ``name``."""
    obstacles = walls()
    for k, m in enumerate(movers):
        way, times = m.started_at(start_time)
        obstacles.append(
            {
                "name": f"mover_{k}",
                "vertices": _cylinder(way[0]),
                "height": HEIGHT,
                "in_map": False,
                "motion": {"waypoints": [[_r(x), _r(y)] for x, y in way], "times": [_r(t) for t in times]},
            }
        )
    return parse_scene(
        {
            "format": FORMAT,
            "name": name,
            "bounds": list(BOUNDS),
            "robot": {"profile": robot},
            "start": list(START),
            "goal": list(GOAL),
            "obstacles": obstacles,
        },
        source=name,
    )


_PLUGIN = re.compile(r"""<plugin\s+name=['"][^'"]*['"]\s+filename=['"]([^'"]*)['"]""")
_SAFE_PLUGIN = re.compile(r"[A-Za-z0-9_]{1,64}\.so")
_RADIUS = re.compile(r"<radius>\s*([^<]*?)\s*</radius>")
MAX_WORLD_BYTES = 4 << 20
"""A DynaBARN world file larger than this is refused before it is read [B]."""


def official_worlds(root: Path, which: tuple[int, ...]) -> dict[int, tuple[Mover, ...]]:
    """The challenge's own DynaBARN worlds ``which`` under ``root`` (a clone of its repository:
    ``jackal_helper/worlds/DynaBARN/world_N.world`` and the plugins they name in ``jackal_helper/plugins``),
    each as its cylinders' keyframes (:func:`sim.benchmarks.plugins.keyframes`). A world file's XML is not
    well formed (``<pose frame=>``, as Gazebo's lenient parser takes it), so its plugins and radii are read
    as text: a plugin name that is not a plain ``NAME.so``, a missing plugin, or a cylinder that is not
    0.5 m is a one-line :class:`~planner.errors.SceneError` naming the file."""
    from sim.benchmarks.plugins import keyframes

    root = Path(root)
    folder, plugins = root / "jackal_helper" / "worlds" / "DynaBARN", root / "jackal_helper" / "plugins"
    if not folder.is_dir() or not plugins.is_dir():
        raise SceneError(printable(str(root), 200), "PATH", "no jackal_helper/worlds/DynaBARN or its plugins")
    out = {}
    for n in which:
        path = folder / f"world_{n}.world"
        source = printable(str(path), 200)
        try:
            if path.stat().st_size > MAX_WORLD_BYTES:
                raise SceneError(source, "world", f"larger than {MAX_WORLD_BYTES >> 20} MiB")
            text = path.read_text(encoding="utf-8", errors="replace")
        except OSError as exc:
            raise SceneError(source, "world", f"cannot be read ({exc.strerror})") from None
        radii = set(_RADIUS.findall(text))
        if any(r.strip() not in ("0.5", "0.50", "0.500", "0.5000") for r in radii):
            raise SceneError(
                source, "radius", f"a cylinder of radius {sorted(radii)}: qfree reads 0.5 m ones"
            )
        movers = []
        for name in _PLUGIN.findall(text):
            if not _SAFE_PLUGIN.fullmatch(name):
                raise SceneError(source, "plugin", f"{printable(name, 60)!r} is not a plain NAME.so")
            keys = keyframes(plugins / name)
            way = tuple((_r(x), _r(y)) for x, y in keys[:, 1:])
            movers.append(Mover(way, tuple(_r(t) for t in keys[:, 0])))
        if not movers:
            raise SceneError(source, "world", "names no obstacle plugin (not a DynaBARN world)")
        out[n] = tuple(movers)
    return out


def run_start_time(seed: int, world: int, run: int) -> float:
    """A run's start time in the obstacles' animations, uniform in [0, :data:`START_SPREAD`) [s]."""
    rng = np.random.Generator(np.random.PCG64([seed, world, run, STREAM]))
    return _r(float(rng.uniform(0.0, START_SPREAD)))
