"""Surprise-prioritised replay (VPG's): which past action a batch replays, and what it records."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from sb3_pushgrasp.actions import ActionCodec
from sb3_pushgrasp.buffers import CompactReplayBuffer
from sb3_pushgrasp.surprise import surprising_slot

CODEC = ActionCodec(("push", "grasp"), 4, 4, 4)
SPACE = spaces.Dict({"color": spaces.Box(0, 255, (3, 4, 4), np.uint8), "height": spaces.Box(0.0, 0.3, (1, 4, 4), np.float32)})


def buffer_of(steps: list[tuple[str, float]]) -> CompactReplayBuffer:
    """A real buffer holding one transition per ``(primitive, reward)``, each on its own frames."""
    buffer = CompactReplayBuffer(len(steps) + 2, SPACE, spaces.Discrete(CODEC.n), device="cpu")
    for k, (primitive, reward) in enumerate(steps):
        obs = {"color": np.full((1, 3, 4, 4), k, np.uint8), "height": np.full((1, 1, 4, 4), 0.01 * k, np.float32)}
        action = CODEC.join(CODEC.primitive_index(primitive), k % 4, k % 16)
        buffer.add(obs, obs, np.array([[action]]), np.array([reward]), np.array([False]), [{}])
    return buffer


def test_the_replayed_slot_has_the_newest_primitive_and_the_other_outcome():
    steps = [("grasp", 1.0), ("push", 0.5), ("grasp", -1.0), ("grasp", 1.0), ("push", -0.1), ("grasp", -1.0)]
    buffer = buffer_of(steps)
    np.random.seed(0)
    for newest, allowed in ((5, {0, 3}), (3, {2, 5}), (4, {1}), (1, {4})):
        drawn = {surprising_slot(buffer, CODEC, newest, len(steps)) for _ in range(40)}
        assert drawn == allowed, (newest, drawn)
    only_failures = buffer_of([("grasp", -1.0), ("push", -0.1), ("grasp", -1.0)])
    assert surprising_slot(only_failures, CODEC, 2, 3) is None  # no grasp that held: nothing to contrast


def test_the_more_surprising_slot_is_replayed_more_often_and_an_untrained_one_most():
    steps = [("grasp", 1.0)] * 4 + [("grasp", -1.0)]
    buffer = buffer_of(steps)
    buffer.surprise[:4, 0] = [0.05, 0.9, 0.3, 0.6]  # ranks: slot 0 < 2 < 3 < 1
    np.random.seed(1)
    counts = np.bincount([surprising_slot(buffer, CODEC, 4, 5) for _ in range(4000)], minlength=5)
    assert counts[0] < counts[2] < counts[3] < counts[1] and counts[4] == 0
    assert np.allclose(counts[[0, 2, 3, 1]] / 4000, np.array([1, 3, 5, 7]) / 16, atol=0.03)  # (2k + 1) / n^2
    buffer.surprise[2, 0] = np.nan  # never trained: counts as the most surprising
    counts = np.bincount([surprising_slot(buffer, CODEC, 4, 5) for _ in range(2000)], minlength=5)
    assert counts.argmax() == 2


def test_learning_with_surprise_replay_records_td_errors_and_replays_the_other_outcome():
    from fake_env import BlockGraspEnv
    from stable_baselines3.common.logger import configure

    from sb3_pushgrasp import PushGraspDQN

    env = BlockGraspEnv(16, 4, block=6)
    model = PushGraspDQN("PushGraspPolicy", env, surprise_replay=True, seed=0, learning_starts=20, buffer_size=60,
                         policy_kwargs=dict(num_rotations=4, backbone="small"))
    model.set_logger(configure(None, []))
    model.learn(40)
    buffer = model.replay_buffer
    assert np.isfinite(buffer.surprise[20:40, 0]).all()  # every action after the warm-up trained at once
    slots, _ = model._batch_slots
    primitive, _, _ = model.codec.split(buffer.actions[slots, 0, 0].astype(np.int64))
    rewarded = buffer.rewards[slots, 0] > 0
    assert primitive[1] == primitive[0] and rewarded[1] != rewarded[0]
    with pytest.raises(ValueError, match=r"surprise_replay .* needs train_on_newest=True"):
        PushGraspDQN("PushGraspPolicy", env, surprise_replay=True, train_on_newest=False)
    from stable_baselines3.common.buffers import DictReplayBuffer

    with pytest.raises(ValueError, match="surprise_replay needs a CompactReplayBuffer, got DictReplayBuffer"):
        PushGraspDQN("PushGraspPolicy", env, surprise_replay=True, replay_buffer_class=DictReplayBuffer,
                     policy_kwargs=dict(num_rotations=4, backbone="small"))
