"""Navigation agents behind one protocol (:class:`Agent`) and one registry (:data:`REGISTRY`).

Modules, one per family: :mod:`~sim.agents.base` (the protocol, the :class:`Body`, the registry),
:mod:`~sim.agents.config` (:class:`AgentConfig`: the body and each behaviour's gains, composed),
:mod:`~sim.agents.scan` (one observation read once; a long scan's boundaries by
:mod:`~sim.agents._boundary_kernel`, compiled), :mod:`~sim.agents.motion` (motion primitives),
:mod:`~sim.agents.follower` (boundary following and loop closing), :mod:`~sim.agents.guard` (the footprint
guard a polygon robot's agents drive behind), :mod:`~sim.agents.bug` (Bug0, Bug1,
Bug2), :mod:`~sim.agents.tangent_bug`, :mod:`~sim.agents.planned`, :mod:`~sim.agents.hybrid`
(and its mover watch, :mod:`~sim.agents.movers`), :mod:`~sim.agents.doubling` (the lost cow),
:mod:`~sim.agents.vfh` (the vector field histogram), :mod:`~sim.agents.subsumption` (Brooks' layers),
:mod:`~sim.agents.localise` (Monte Carlo localisation on the agent's map, ``--localize``),
:mod:`~sim.agents.work` (the work a decision counted, for ``--think model``), :mod:`~sim.agents.state` (the
state an agent keeps and its look-ahead, measured).
Python, numpy, shapely and one numba kernel: the agents run unchanged in the PyBullet world and in the
kinematic test world.

What this room may import: :mod:`planner`, :mod:`sim.constants` and :mod:`sim.control` (path tracking),
never the world, the env or the proofs (an agent knows the world only through its observations and its map:
the same agent runs in both worlds). A test holds every module to it.
"""

from sim.agents import bug, doubling, hybrid, planned, subsumption, tangent_bug, vfh  # noqa: F401  (each registers its agents)
from sim.agents.base import (
    REGISTRY,
    Agent,
    AgentSpec,
    Body,
    Given,
    agent_names,
    register,
)
from sim.agents.bug import ReactiveAgent
from sim.agents.config import AgentConfig, make_agent

AGENTS = agent_names()
"""The registered agents' names, in the registry's order (planned first)."""

__all__ = [
    "AGENTS",
    "REGISTRY",
    "Agent",
    "AgentConfig",
    "AgentSpec",
    "Body",
    "Given",
    "ReactiveAgent",
    "agent_names",
    "make_agent",
    "register",
]
