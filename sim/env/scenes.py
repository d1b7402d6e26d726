"""Which scene each reset of the env simulates: a fixed one, one a family draws, or one the reset names; on a
fixed scene, the start (and goal) drawn from the free space when the env asks for it."""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import replace
from pathlib import Path

import numpy as np

from planner.cspace import configuration_space, free_point_test
from planner.generate import generate_scene
from planner.scene import Scene, load_scene, parse_scene
from sim.world.robot import robot_problem
from sim.world.spec import dress

RESET_OPTIONS = frozenset({"scene"})
"""The keys ``reset(options=...)`` understands."""
DRAWS = 10_000
"""A random start or goal is drawn at most this many times before the scene is said to have no free space."""


def as_scene(spec, check: bool = True) -> Scene:
    """A scene from a bundled name or path, a ``qfree-scene/1`` dict, or a Scene; anything else is refused."""
    if isinstance(spec, Scene):
        scene = spec
    elif isinstance(spec, dict):
        scene = parse_scene(spec, "<scene dict>")
    elif isinstance(spec, str | Path):
        scene = load_scene(spec)
    else:
        raise TypeError(
            f"a scene is a bundled name, a path, a scene dict or a Scene, got {type(spec).__name__}"
        )
    if (
        check and scene.footprint is not None
    ):  # a disc of any radius runs; the CLI refuses what it cannot build
        problem = robot_problem(scene, "qfree/Nav-v0")
        if problem:
            raise ValueError(problem)
    return scene


class SceneSource:
    """The env's scenes: ``fixed`` (validated when the env is made, not at its first reset) or, without it,
    one of ``family`` per reset seed; ``random_start`` / ``random_goal`` redraw a fixed scene's start pose
    and goal uniformly from the robot's free space with the env's generator (the free-space tests of the last
    16 scenes kept)."""

    def __init__(self, fixed, family: str | None, random_start: bool, random_goal: bool, robot=None) -> None:
        self.robot = robot
        """Every scene is dressed in this robot's shape (:func:`sim.world.spec.dress`; None: its own)."""
        self.fixed = None if fixed is None else self.dressed(as_scene(fixed, check=not self._own))
        self.family = family
        self.random_start = bool(random_start)
        self.random_goal = bool(random_goal)
        self._free: OrderedDict[str, object] = OrderedDict()

    def pick(self, rng: np.random.Generator, seed: int | None, options: dict | None) -> Scene:
        """The scene of a reset with ``seed`` and ``options`` (a family's draws its seed from ``rng`` when the
        reset gives none)."""
        if options is not None:
            if not isinstance(options, dict):
                raise TypeError(f"options must be a dict, got {type(options).__name__}")
            unknown = sorted(set(options) - RESET_OPTIONS)
            if unknown:
                raise ValueError(f"unknown reset option(s) {unknown} (known: {sorted(RESET_OPTIONS)})")
        chosen = (options or {}).get("scene")
        if chosen is not None:
            scene = self.dressed(as_scene(chosen, check=not self._own))
        elif self.fixed is not None:
            scene = self.fixed
        else:
            scene_seed = seed if seed is not None else int(rng.integers(0, 2**31 - 1))
            return self.dressed(generate_scene(self.family, scene_seed, 0))
        scene = scene.as_world()  # the world is simulated; an agent's map is its own business
        if self.random_start or self.random_goal:
            scene = self._randomised(scene, rng)
        return scene

    def dressed(self, scene: Scene) -> Scene:
        """``scene`` in the robot's shape, checked to be one the simulator builds (a one-line ValueError)."""
        if not self._own:
            return scene
        scene = dress(scene, self.robot)
        problem = robot_problem(scene, f"qfree/Nav-v0 with the {self.robot.name} robot", spec=self.robot)
        if problem:
            raise ValueError(problem)
        return scene

    @property
    def _own(self) -> bool:
        """A robot of its own dresses every scene (and checks it then), not qfree's disc."""
        return self.robot is not None and self.robot.name != "disc"

    def _randomised(self, scene: Scene, rng: np.random.Generator) -> Scene:
        """The scene with its start pose (and goal) drawn from the free space with ``rng``."""
        key = repr(scene.to_dict())
        if key not in self._free:
            self._free[key] = free_point_test(configuration_space(scene))
            while len(self._free) > 16:
                self._free.popitem(last=False)
        is_free = self._free[key]
        xmin, ymin, xmax, ymax = scene.bounds

        def draw() -> tuple[float, float]:
            for _ in range(DRAWS):
                x, y = rng.uniform((xmin, ymin), (xmax, ymax))
                if is_free(float(x), float(y)):
                    return float(x), float(y)
            raise ValueError(f"scene {scene.name!r}: no free configuration found in {DRAWS} draws")

        start = scene.start
        if self.random_start:
            x, y = draw()
            start = (x, y, float(rng.uniform(-math.pi, math.pi)))
        goal = draw() if self.random_goal else scene.goal
        return replace(scene, start=start, goal=goal)
