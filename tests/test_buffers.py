"""CompactReplayBuffer: the same samples as SB3's DictReplayBuffer in a fraction of the bytes; targets drawn from it."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import DictReplayBuffer

from sb3_pushgrasp.buffers import CompactReplayBuffer
from sb3_pushgrasp.envs import PushGraspEnv

SIZE = 16
SPACE = spaces.Dict({"color": spaces.Box(0, 255, (3, SIZE, SIZE), np.uint8),
                     "height": spaces.Box(0.0, 0.3, (1, SIZE, SIZE), np.float32)})
ACTIONS = spaces.Discrete(2 * 4 * SIZE * SIZE)


def episodes(count: int, rng: np.random.Generator):
    """SB3-style steps ``(obs, next_obs, action, reward, done, infos)`` with a leading env axis of 1:
    episodes of 1-6 steps, some terminated, some truncated, next_obs of a step = obs of the next."""
    def frame():
        return {"color": rng.integers(0, 256, (1, 3, SIZE, SIZE), dtype=np.uint8),
                "height": rng.random((1, 1, SIZE, SIZE), dtype=np.float32) * 0.3}
    for _ in range(count):
        obs, length, truncated = frame(), int(rng.integers(1, 7)), bool(rng.integers(2))
        for t in range(length):
            nxt, last = frame(), t == length - 1
            infos = [{"TimeLimit.truncated": last and truncated}]
            yield obs, nxt, rng.integers(ACTIONS.n, size=(1, 1)), rng.random(1).astype(np.float32), np.array([last]), infos
            obs = nxt


def filled(buffer_class, buffer_size: int, steps: list) -> DictReplayBuffer:
    buffer = buffer_class(buffer_size, SPACE, ACTIONS, device="cpu")
    for step in steps:
        buffer.add(*step)
    return buffer


@pytest.mark.parametrize("buffer_size", [7, 40, 400])  # wrapped many times, wrapped once, not full
def test_samples_equal_dict_replay_buffer(buffer_size):
    steps = list(episodes(40, np.random.default_rng(0)))
    plain, compact = filled(DictReplayBuffer, buffer_size, steps), filled(CompactReplayBuffer, buffer_size, steps)
    assert (compact.pos, compact.full, compact.size()) == (plain.pos, plain.full, plain.size())
    for seed in range(3):
        np.random.seed(seed)
        expected = plain.sample(8)
        np.random.seed(seed)
        got = compact.sample(8)
        for key in ("color", "height"):
            assert torch.equal(got.observations[key], expected.observations[key])
            assert torch.equal(got.next_observations[key], expected.next_observations[key])
        for field in ("actions", "rewards", "dones"):
            assert torch.equal(getattr(got, field), getattr(expected, field)), field
    # Each observation once: frames = distinct observations still referred to, at most transitions + episodes.
    episodes_held = int(compact.dones.sum()) + 1
    assert compact.frames_stored <= compact.size() + episodes_held


@pytest.mark.parametrize("buffer_size", [7, 400])
def test_a_batch_drawn_ahead_is_the_batch_sample_gives(buffer_size):
    """``draw`` then ``samples_at`` (the DQN draws while the env steps, reads after) makes the calls
    to NumPy's global generator that SB3's ``sample`` makes: the same batch, the same state after."""
    compact = filled(CompactReplayBuffer, buffer_size, list(episodes(40, np.random.default_rng(1))))
    np.random.seed(5)
    expected = compact.sample(6)
    after_sample = np.random.get_state()[1].copy()
    np.random.seed(5)
    slots, envs = compact.draw(6)
    assert np.array_equal(np.random.get_state()[1], after_sample)
    got = compact.samples_at(slots, envs)
    for key in ("color", "height"):
        assert torch.equal(got.next_observations[key], expected.next_observations[key])
    assert torch.equal(got.actions, expected.actions) and torch.equal(got.rewards, expected.rewards)
    newest = (compact.pos - 1) % compact.buffer_size
    np.random.seed(5)
    assert compact.draw(6, newest=newest)[0][0] == newest


def test_pickle_round_trip_and_conversion_of_an_old_buffer():
    steps = list(episodes(10, np.random.default_rng(1)))
    plain, compact = filled(DictReplayBuffer, 20, steps), filled(CompactReplayBuffer, 20, steps)
    for candidate in (pickle.loads(pickle.dumps(compact)), CompactReplayBuffer.from_buffer(plain)):
        np.random.seed(5)
        got = candidate.sample(6)
        np.random.seed(5)
        expected = compact.sample(6)
        assert torch.equal(got.next_observations["height"], expected.next_observations["height"])
        assert torch.equal(got.actions, expected.actions)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="optimize_memory_usage"):
        CompactReplayBuffer(10, SPACE, ACTIONS, optimize_memory_usage=True)
    with pytest.raises(ValueError, match="Dict observation space"):
        CompactReplayBuffer(10, spaces.Box(0, 1, (3,)), ACTIONS)
    with pytest.raises(ValueError, match="compression_level"):
        CompactReplayBuffer(10, SPACE, ACTIONS, compression_level=0)


def test_real_observations_take_a_few_kib_per_transition():
    env = PushGraspEnv(heightmap_size=112, num_rotations=4, camera_image_size=(160, 120), num_objects=5)
    buffer = CompactReplayBuffer(100, env.observation_space, env.action_space, device="cpu")
    obs, _ = env.reset(seed=0)
    for step in range(6):
        action = env.codec.encode("push", step % 4, 56, 40 + 5 * step)
        nxt, reward, terminated, truncated, info = env.step(action)
        batch = lambda o: {k: v[None] for k, v in o.items()}  # noqa: E731
        buffer.add(batch(obs), batch(nxt), np.array([[action]]), np.array([reward]), np.array([terminated or truncated]),
                   [info])
        obs = nxt
    env.close()
    assert buffer.frames_stored == 7  # six steps of one episode: seven observations
    per_transition = (buffer.stored_bytes() - 100 * 44) / 6
    assert per_transition < 64 * 1024 / 4, per_transition  # well under the 64 KiB at 112^2


def test_cached_targets_equal_computed_ones_and_follow_the_target_network() -> None:
    from fake_env import BlockGraspEnv
    from stable_baselines3.common.logger import configure

    from sb3_pushgrasp import PushGraspDQN

    model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(size=16), seed=0, learning_starts=0, batch_size=4,
                         policy_kwargs=dict(num_rotations=4, backbone="small", precision="fp32"))
    model.set_logger(configure(None, []))
    model.learn(12)  # fills the buffer; training steps change the online network only
    buffer = model.replay_buffer
    data = buffer.sample(4)
    ids, every_row = buffer.last_sampled_next_ids, np.ones(4, dtype=bool)

    def cached(rows: np.ndarray) -> torch.Tensor:
        return model._cached_next_values(data.next_observations, ids, rows)

    with torch.inference_mode():
        expected = model._batch_next_values(data.next_observations)
        torch.testing.assert_close(cached(every_row), expected, rtol=1e-5, atol=1e-6)
        reused = model.target_values_reused
        cached(every_row)  # the same frames again: from the cache
        assert model.target_values_reused == reused + 4
        model._n_calls = model.target_update_interval - 1
        model._on_step()  # SB3's target update (through .data), reported by PushGraspDQN
        assert model._target_updates == 1
        computed, expected = model.target_values_computed, model._batch_next_values(data.next_observations)
        torch.testing.assert_close(cached(every_row), expected, rtol=1e-5, atol=1e-6)
        assert model.target_values_computed == computed + len(set(ids.tolist()))
        mixed = np.array([True, False, True, False])
        assert torch.equal(cached(mixed)[~mixed], torch.zeros(2, 1))
        torch.testing.assert_close(cached(mixed)[mixed], expected[mixed], rtol=1e-5, atol=1e-6)
        # A row whose target is its reward alone (every grasp of this env ends its episode) computes nothing.
        model._n_calls = 2 * model.target_update_interval - 1
        model._on_step()
        computed, reused = model.target_values_computed, model.target_values_reused
        assert data.dones.all() and torch.equal(model._targets(data).reshape(-1, 1), data.rewards)
        assert (model.target_values_computed, model.target_values_reused) == (computed, reused)
