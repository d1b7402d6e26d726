"""qfree simulation: the PyBullet world and its kinematic double, the proofs of Q_free, path tracking, the
agents, the Gymnasium env, the episode loop, experiments, and the interfaces to all of it.

Rooms, each a subpackage whose ``__init__`` says what it holds and what it may import, from the bottom up:
:mod:`sim.constants` (a module: the constants and vocabulary), :mod:`sim.world`, :mod:`sim.proofs`,
:mod:`sim.output`, :mod:`sim.control`, :mod:`sim.agents`, :mod:`sim.env`, :mod:`sim.episode`,
:mod:`sim.experiments`; then the interfaces: :mod:`sim.api`, :mod:`sim.check`, :mod:`sim.cli` and
:mod:`sim.pytest_plugin`. A module never imports a room above its own, agents never import the world, the
proofs or the env, and the import graph has no cycle (``tests/test_layering.py``).

The public Python API (:mod:`sim.api`) is importable from here: ``from sim import run, assert_q_free``.

Importing ``sim`` registers ``qfree/Nav-v0`` (Gymnasium has no entry-point discovery); make it as
``gymnasium.make("sim:qfree/Nav-v0")``, which imports ``sim`` first in any process.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import gymnasium as _gym

from sim.constants import MAX_EPISODE_STEPS as _STEPS

if TYPE_CHECKING:
    from sim.api import Contact, Report, assert_q_free, failure_message, load_scene, plan, run

__all__ = ["Contact", "Report", "assert_q_free", "failure_message", "load_scene", "plan", "run"]

if "qfree/Nav-v0" not in _gym.registry:
    # Gymnasium's TimeLimit (which make() adds, with the registered or a given max_episode_steps) truncates
    # outside the env; the outermost wrapper then says "timeout", as the env's own step limit does
    _gym.register(
        id="qfree/Nav-v0",
        entry_point="sim.env:NavEnv",
        max_episode_steps=_STEPS,
        additional_wrappers=(
            _gym.envs.registration.WrapperSpec(
                "OutcomeAtTimeLimit", "sim.env.wrappers:OutcomeAtTimeLimit", {}
            ),
        ),
    )


def __getattr__(name: str):
    """The API's names, imported on first use (``import sim`` stays light)."""
    if name in __all__:
        import sim.api

        return getattr(sim.api, name)
    raise AttributeError(f"module 'sim' has no attribute {name!r}")
