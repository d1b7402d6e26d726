"""Cluttered worlds (the cylinder-field family, BARN-like): the planned agent with an exact map never stops
falsely. Its forward check and its path agree on what is free: a sensed point that its map explains is the
map check's (which the path's margin keeps clear), only what the map lacks is kept clear of."""

from __future__ import annotations

from planner.generate import generate_scene
from sim.constants import Outcome
from sim.episode.config import EpisodeConfig
from sim.episode.loop import run_episode


def test_the_planned_agent_threads_a_cylinder_field_it_once_declared_blocked():
    """cylinder-field seed 7 scene 3, episode seed 10 (a sweep's fourth episode): the forward check kept
    0.21 m from the lidar's points on mapped cylinders while the path keeps 0.23 m from them less the
    tracking error; at 0.209 m it stopped, and declared `blocked` 2.6 m into a 15.4 m path."""
    scene = generate_scene("cylinder-field", 7, 3)
    result = run_episode(EpisodeConfig(scene, video=False, seed=10))
    assert result.outcome is Outcome.SUCCESS and result.proofs["contacts"] == 0


def test_every_agent_setting_is_defined_once():
    """A field named twice in a dataclass's body is one field with the later default: the planned agent's
    tolerance for what its map explains, first written as a second ``explained``, silently set the hybrid's
    0.15 m to 0.03 m. Each name of AgentConfig is defined once (ruff's PIE794 checks the same at commit)."""
    import ast
    import inspect

    from sim.agents.base import AgentConfig

    tree = ast.parse(inspect.getsource(AgentConfig))
    names = [n.target.id for n in tree.body[0].body if isinstance(n, ast.AnnAssign)]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
    assert AgentConfig().explained == 0.15 and AgentConfig().map_explains == 0.03
