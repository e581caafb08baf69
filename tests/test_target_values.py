"""PushGraspDQN(next_values="acted"): VPG's stored labels (sb3_pushgrasp/target_values.py)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import torch
from fake_env import BlockGraspEnv
from stable_baselines3.common.buffers import DictReplayBuffer
from stable_baselines3.common.logger import configure

from sb3_pushgrasp import PushGraspDQN

SMALL = dict(num_rotations=4, backbone="small", precision="fp32")


def acted_model(block: int = 4) -> PushGraspDQN:
    env = BlockGraspEnv(size=16, block=block, end_on_failure=False)  # a failed grasp goes on: bootstrapped
    model = PushGraspDQN("PushGraspPolicy", env, seed=0, learning_starts=2, batch_size=4, next_values="acted",
                         exploration_initial_eps=0.0, exploration_final_eps=0.0, policy_kwargs=SMALL)
    model.set_logger(configure(None, []))
    return model


def online_max(model: PushGraspDQN, observations: dict[str, torch.Tensor]) -> torch.Tensor:
    """max_a' Q(s', a'; theta) of a batch in eval mode, ``(B,)``, the whole batch in one forward."""
    model.q_net.set_training_mode(False)
    with torch.no_grad():
        return model.q_net(observations).max(dim=1).values


def test_acted_values_are_the_online_networks_and_kept() -> None:
    model = acted_model()
    model.learn(10)
    buffer = model.replay_buffer
    filled = slice(0, buffer.pos)
    bootstrapped = buffer.rewards[filled, 0] == 0
    trained = np.arange(buffer.pos) >= model.learning_starts - 1  # each trained on as the newest row
    assert np.isfinite(buffer.acted_values[filled, 0][bootstrapped & trained]).all()

    data = model._sample(4)
    slots, envs = model._batch_slots
    buffer.acted_values[slots, envs] = np.nan  # as if never trained on: computed now, by the online network
    computed = model.target_values_computed
    targets = model._targets(data)
    expected = data.rewards.reshape(-1) + (1 - data.dones.reshape(-1)) * model.gamma * online_max(
        model, data.next_observations)
    torch.testing.assert_close(targets, expected, rtol=1e-5, atol=1e-6)
    assert model.target_values_computed - computed == len(set(zip(slots.tolist(), envs.tolist(), strict=True)))

    with torch.no_grad():  # the online network learns on: the stored values stay
        next(model.q_net.parameters()).add_(0.5)
    reused = model.target_values_reused
    torch.testing.assert_close(model._targets(data), targets)
    assert model.target_values_reused == reused + int((data.dones == 0).sum())
    assert not torch.allclose(online_max(model, data.next_observations), expected - data.rewards.reshape(-1))


def test_the_newest_rows_maps_choose_the_next_action() -> None:
    model = acted_model(block=0)  # no block, no grasp holds: one episode, every target bootstrapped
    model.learn(6)
    assert model._stashed_maps is not None  # the last train step's newest row went on into _last_obs
    step, observation, maps = model._stashed_maps
    assert step == model.num_timesteps
    action, _ = model.predict(observation, deterministic=False)  # eps 0: greedy through the stash
    assert int(action[0]) == int(maps.argmax()) and model._stashed_maps is None

    forwards, computed = [], model.target_values_computed
    model.q_net.register_forward_hook(lambda *_: forwards.append(1))
    model.learn(6, reset_num_timesteps=False)
    # One forward for the first choice (its stash went to predict above), then one per value computed:
    # each newest row's, which the next choice reuses.
    assert model.target_values_computed - computed >= 6
    assert len(forwards) == 1 + model.target_values_computed - computed, len(forwards)
    other = {key: value.copy() for key, value in model._last_obs.items()}
    other["height"][:] = 0.0
    model._stashed_maps = (model.num_timesteps, model._last_obs, torch.zeros(1, model.action_space.n))
    model.predict(other, deterministic=False)  # not the stashed observation: computed anew
    assert len(forwards) == 7


def test_the_target_rule_is_unchanged_and_bad_options_are_named() -> None:
    env = BlockGraspEnv(size=16)
    with pytest.raises(ValueError, match="unknown next_values 'vpg'; allowed: target, acted"):
        PushGraspDQN("PushGraspPolicy", env, next_values="vpg", policy_kwargs=SMALL)
    with pytest.raises(ValueError, match="double_q"):
        PushGraspDQN("PushGraspPolicy", env, next_values="acted", double_q=True, policy_kwargs=SMALL)
    with pytest.raises(ValueError, match="next_values='acted' needs a CompactReplayBuffer, got DictReplayBuffer"):
        PushGraspDQN("PushGraspPolicy", env, next_values="acted", replay_buffer_class=DictReplayBuffer,
                     policy_kwargs=SMALL)


def test_stored_values_survive_the_buffer_file_and_old_buffers_get_none(tmp_path) -> None:
    model = acted_model()
    model.learn(6)
    path = tmp_path / "buffer.pkl"
    model.save_replay_buffer(path)
    values = model.replay_buffer.acted_values.copy()
    model.load_replay_buffer(path)
    np.testing.assert_array_equal(model.replay_buffer.acted_values, values)
    state = dict(model.replay_buffer.__dict__)
    del state["acted_values"]  # a buffer saved before next_values existed
    old = pickle.loads(pickle.dumps(model.replay_buffer))
    old.__setstate__(state)
    assert old.acted_values.shape == values.shape and np.isnan(old.acted_values).all()


def test_the_gradient_step_during_the_env_step_changes_nothing_learnt() -> None:
    finals = []
    for overlap in (False, True):
        model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(size=16, end_on_failure=False), seed=3, learning_starts=2,
                             batch_size=4, next_values="acted", overlap_env_step=overlap, policy_kwargs=SMALL)
        model.set_logger(configure(None, []))
        model.learn(10)
        assert model._pending_step is None and model._n_updates == 8
        finals.append((model.replay_buffer.actions[:10].copy(), [p.detach().clone() for p in model.q_net.parameters()]))
    np.testing.assert_array_equal(finals[0][0], finals[1][0])  # the same actions, step for step
    for plain, overlapped in zip(finals[0][1], finals[1][1], strict=True):
        assert torch.equal(plain, overlapped)
