"""PushGraspDQN and plain DQN with PushGraspPolicy on the real PyBullet env, at a tiny size."""

from __future__ import annotations

import gymnasium as gym
import pytest
from stable_baselines3 import DQN

from sb3_pushgrasp import PushGraspDQN, PushGraspPolicy
from sb3_pushgrasp.profiles import PROFILES

ENV_KWARGS = dict(heightmap_size=32, num_rotations=4, camera_image_size=(160, 120), num_objects=3)
POLICY_KWARGS = dict(num_rotations=4, backbone="small", input_zoom=2, rotation_chunk=4)


@pytest.mark.parametrize("algorithm", [PushGraspDQN, DQN])
def test_learns_a_few_steps_on_the_env_and_round_trips(tmp_path, algorithm):
    env = gym.make("PushGrasp-v0", **ENV_KWARGS)
    model = algorithm(PushGraspPolicy, env, policy_kwargs=POLICY_KWARGS, learning_starts=4, batch_size=2,
                      buffer_size=20, seed=0)
    model.learn(8)
    assert model.num_timesteps == 8 and model._n_updates > 0
    obs, _ = env.reset(seed=3)
    action, _ = model.predict(obs, deterministic=True)
    assert 0 <= int(action) < env.action_space.n
    model.save(tmp_path / "model.zip")
    loaded = algorithm.load(tmp_path / "model.zip", env=env)
    assert isinstance(loaded.policy, PushGraspPolicy)
    assert int(loaded.predict(obs, deterministic=True)[0]) == int(action)
    env.close()


def test_profiles_fit_their_env():
    for profile in PROFILES.values():
        assert profile.env_kwargs["num_rotations"] == profile.policy_kwargs["num_rotations"]
        assert profile.env_kwargs["heightmap_size"] == profile.heightmap_size
