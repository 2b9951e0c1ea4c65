"""Gymnasium environments (the optional ``gym`` extra: ``pip install 'safezone[gym]'``).

``import safezone`` registers ``safezone/Navigation-v0`` when gymnasium is installed::

    import gymnasium as gym
    import safezone  # noqa: F401

    env = gym.make("safezone/Navigation-v0", scenario="default")
"""

from __future__ import annotations

import gymnasium

ENV_ID = "safezone/Navigation-v0"


def register_envs() -> None:
    """Register ``safezone/Navigation-v0`` (idempotent)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="safezone.envs.navigation:NavigationEnv")


register_envs()
