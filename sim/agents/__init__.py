"""Navigation agents behind one protocol (:class:`Agent`) and one registry (:data:`REGISTRY`).

Modules, one per family: :mod:`~sim.agents.base` (the protocol, :class:`AgentConfig`, the registry),
:mod:`~sim.agents.scan` (one observation read once), :mod:`~sim.agents.motion` (motion primitives),
:mod:`~sim.agents.follower` (boundary following and loop closing), :mod:`~sim.agents.bug` (Bug0, Bug1,
Bug2), :mod:`~sim.agents.tangent_bug`, :mod:`~sim.agents.planned`, :mod:`~sim.agents.hybrid`,
:mod:`~sim.agents.doubling` (the lost cow), :mod:`~sim.agents.vfh` (the vector field histogram),
:mod:`~sim.agents.subsumption` (Brooks' layers). Pure Python and numpy: the agents run
unchanged in the PyBullet world and in the kinematic test world.
"""

from sim.agents import bug, doubling, hybrid, planned, subsumption, tangent_bug, vfh  # noqa: F401  (each registers its agents)
from sim.agents.base import REGISTRY, Agent, AgentConfig, Given, Status, agent_names, make_agent, register
from sim.agents.bug import ReactiveAgent

AGENTS = agent_names()
"""The registered agents' names, in the registry's order (planned first)."""

__all__ = [
    "AGENTS",
    "REGISTRY",
    "Agent",
    "AgentConfig",
    "Given",
    "ReactiveAgent",
    "Status",
    "agent_names",
    "make_agent",
    "register",
]
