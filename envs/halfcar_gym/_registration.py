"""Registers ``halfcar_gym/HalfCar-v0`` with Gymnasium when :mod:`halfcar_gym` is imported."""

import gymnasium

ENV_ID = "halfcar_gym/HalfCar-v0"

if ENV_ID not in gymnasium.registry:
    # No max_episode_steps here: the environment truncates itself (kwarg max_episode_steps), so
    # make() adds no TimeLimit wrapper; make(..., max_episode_steps=n) still adds one.
    gymnasium.register(
        ENV_ID,
        entry_point="halfcar_gym.envs.half_car:HalfCarEnv",
        vector_entry_point="halfcar_gym.envs.vector:HalfCarVectorEnv",
    )
