"""qfree simulation: PyBullet world, robot, controller, sensors, verification, Gymnasium env.

Importing ``sim`` registers ``qfree/Nav-v0`` (Gymnasium has no entry-point discovery); make it as
``gymnasium.make("sim:qfree/Nav-v0")``, which imports ``sim`` first in any process.
"""

import gymnasium as _gym

from sim.limits import MAX_EPISODE_STEPS as _STEPS

if "qfree/Nav-v0" not in _gym.registry:
    _gym.register(id="qfree/Nav-v0", entry_point="sim.env:NavEnv", max_episode_steps=_STEPS)
