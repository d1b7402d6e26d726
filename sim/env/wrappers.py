"""Wrappers registered around ``qfree/Nav-v0``: one concern each, around the same ``step`` (Gymnasium's
model).
"""

from __future__ import annotations

import gymnasium as gym

from sim.constants import Outcome


class OutcomeAtTimeLimit(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """``info["outcome"]`` is ``"timeout"`` when a wrapper inside this one truncates an episode that the env
    itself still calls ``"running"``: Gymnasium's ``TimeLimit``, which ``gymnasium.make`` adds with the
    registered ``max_episode_steps`` (3000) or the one given to it, counts steps outside the env. The env's
    own limit (``max_steps``) says ``"timeout"`` itself. Registered as ``qfree/Nav-v0``'s additional wrapper,
    so ``make`` puts it outermost."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if truncated and not terminated and info.get("outcome") == Outcome.RUNNING:
            info = {**info, "outcome": Outcome.TIMEOUT}
        return obs, reward, terminated, truncated, info
