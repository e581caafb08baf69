"""The evaluation protocol's failure memory: no action tried again, with its neighbours, in a scene
it did not change; on scripted Q maps, then a real env and model at test sizes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from sb3_pushgrasp.envs.push_grasp_env import change_threshold_pixels
from sb3_pushgrasp.experiments.failure_memory import NEIGHBOUR_RADIUS, NEIGHBOUR_ROTATIONS, FailureMemory, GreedyActor

SHAPE = (2, 4, 32, 32)
RESOLUTION = 0.448 / 32  # the default workspace at 32 x 32: 14 mm per pixel, so the radius is 1.43 px


def _q_with_peak(primitive: int, rotation: int, row: int, col: int) -> np.ndarray:
    q = np.random.default_rng(0).uniform(0.0, 0.5, SHAPE)
    q[primitive, rotation, row, col] = 2.0
    return q


def test_an_action_that_changed_nothing_is_masked_with_its_neighbours_until_the_scene_changes():
    memory = FailureMemory(SHAPE, RESOLUTION)
    q, height = _q_with_peak(1, 0, 10, 31), np.zeros((32, 32))
    first = memory.choose(q, height)
    assert first == np.ravel_multi_index((1, 0, 10, 31), SHAPE)
    second = memory.choose(q, height)  # the same height map: the first action changed nothing
    assert second != first
    # masked: grasps at rotations 3, 0, 1 (wrapping), pixels within 1.43 px of (10, 31), clipped at the edge
    masked = np.argwhere(memory.masked)
    assert sorted(set(masked[:, 1])) == [0, 1, 3] and set(masked[:, 0]) == {1}
    assert len(masked) == 3 * 6  # rows 9-11 x columns 30-31 at each of the three rotations
    assert np.abs(masked[:, 2:] - [10, 31]).max() <= NEIGHBOUR_RADIUS / RESOLUTION
    assert not memory.masked[np.unravel_index(second, SHAPE)]
    changed = height.copy()
    changed.reshape(-1)[:change_threshold_pixels(32) + 1] = 0.05  # enough pixels rose by 5 cm
    assert memory.choose(q, changed) == first and not memory.masked.any()


def test_the_memory_accumulates_forgets_at_reset_and_never_leaves_no_action():
    memory = FailureMemory((1, 2, 4, 4), 0.448 / 4)  # 11 cm pixels: a tried action masks only its own pixel
    q, height = np.arange(32, dtype=float).reshape(1, 2, 4, 4), np.zeros((4, 4))
    tried = [memory.choose(q, height) for _ in range(16)]  # each masks its pixel at both rotations
    assert sorted(tried) == list(range(16, 32))  # the 16 pixels, best first, at the better rotation
    assert memory.choose(q, height) == 31 and memory.masked.all()  # everything masked: the plain argmax again
    memory.reset()
    assert not memory.masked.any() and memory.choose(q, height) == 31


@pytest.mark.parametrize("shape, resolution", [((2, 4, 32), 0.01), ((2, 4, 32, 16), 0.01), (SHAPE, 0.0)])
def test_bad_memory_settings_are_named(shape, resolution):
    with pytest.raises(ValueError, match=r"shape must be|resolution must be"):
        FailureMemory(shape, resolution)


def test_the_greedy_actor_never_repeats_what_changed_nothing_in_a_real_episode():
    import sb3_pushgrasp  # noqa: F401  (registers the ids)
    from sb3_pushgrasp import PushGraspDQN

    env = gym.make("PushGrasp-v0", heightmap_size=32, num_rotations=4, camera_image_size=(160, 120), num_objects=3)
    model = PushGraspDQN("PushGraspPolicy", env, seed=0, policy_kwargs=dict(num_rotations=4, backbone="small"))
    bare, actor = GreedyActor(model, env, memory=False), GreedyActor(model, env)
    obs, _ = env.reset(seed=3)
    assert actor(obs) == bare(obs) == int(model.predict(obs, deterministic=True)[0])  # nothing tried yet
    actor.reset()
    codec, unchanged = env.unwrapped.codec, 0
    previous = None
    for _ in range(8):
        action = actor(obs)
        if previous is not None:
            before, after = codec.decode(previous), codec.decode(action)
            close = (after.primitive == before.primitive and np.hypot(after.row - before.row, after.col - before.col)
                     <= NEIGHBOUR_RADIUS / env.unwrapped.world.grid.resolution
                     and min((after.rotation - before.rotation) % 4, (before.rotation - after.rotation) % 4)
                     <= NEIGHBOUR_ROTATIONS)
            assert not close, f"{after} repeats {before} in a scene it did not change"
        obs, _, terminated, truncated, info = env.step(action)
        nothing = info["changed_pixels"] <= env.unwrapped.change_threshold and not info["grasp_success"]
        unchanged += nothing
        previous = action if nothing else None
        if terminated or truncated:
            break
    env.close()
    assert unchanged >= 1  # the untrained policy did meet a scene it left unchanged


def test_predict_carries_the_memory_in_its_state_as_the_evaluation_protocol_acts():
    """A user's own loop, ``model.predict(obs, state, episode_start, deterministic=True)`` with the
    state passed back, takes exactly the evaluation protocol's actions; without a state it is the
    plain argmax."""
    import sb3_pushgrasp  # noqa: F401  (registers the ids)
    from sb3_pushgrasp import PushGraspDQN

    env = gym.make("PushGrasp-v0", heightmap_size=32, num_rotations=4, camera_image_size=(160, 120), num_objects=3)
    model = PushGraspDQN("PushGraspPolicy", env, seed=0, policy_kwargs=dict(num_rotations=4, backbone="small"))
    actor = GreedyActor(model, env)

    def episode(choose) -> list[int]:
        obs, _ = env.reset(seed=3)
        taken = []
        for step in range(8):
            action = choose(obs, step == 0)
            taken.append(action)
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
        return taken

    protocol = episode(lambda obs, start: (actor.reset() if start else None) or actor(obs))
    state = None

    def user_loop(obs, start):
        nonlocal state
        action, state = model.predict(obs, state=state, episode_start=np.array([start]), deterministic=True)
        return int(action)

    assert episode(user_loop) == protocol
    assert len(set(protocol)) < len(protocol) or len(protocol) == 8  # (the memory had something to do or not)
    obs, _ = env.reset(seed=3)
    plain, no_state = model.predict(obs, deterministic=True)
    assert int(plain) == int(model.policy.q_maps(obs).argmax()) and no_state[2][0] == int(plain)
    with pytest.raises(ValueError, match=r"state must be None or the state predict returned for 1 env"):
        model.predict(obs, state=(np.zeros(3),), deterministic=True)
    env.close()


def test_a_batch_of_envs_keeps_one_memory_each_and_episode_start_clears_only_its_own():
    memory = FailureMemory(SHAPE, RESOLUTION)
    q = np.stack([_q_with_peak(1, 0, 10, 10), _q_with_peak(0, 2, 20, 5)])
    height = np.zeros((2, 32, 32))
    first, state = memory.choose_batch(q, height, memory.initial_state(2))
    assert first.tolist() == [np.ravel_multi_index((1, 0, 10, 10), SHAPE), np.ravel_multi_index((0, 2, 20, 5), SHAPE)]
    second, state = memory.choose_batch(q, height, state)  # nothing changed in either: both move on
    assert (second != first).all() and state[0][0].any() and state[0][1].any()
    third, after = memory.choose_batch(q, height, state, episode_start=np.array([True, False]))
    assert third[0] == first[0] and not after[0][0].any()  # env 0 began again: nothing tried there
    assert third[1] not in (first[1], second[1]) and after[0][1].sum() > state[0][1].sum()
    assert state[0][0].any()  # the state passed in is left as it was


def test_push_after_refused_grasps_takes_the_best_untried_push_until_the_scene_changes():
    memory = FailureMemory(SHAPE, RESOLUTION, push_after=2)
    q = np.random.default_rng(1).uniform(0.0, 0.5, SHAPE)
    q[1] += 1.0  # every grasp above every push, as a push network that learnt pushes seldom pay
    q[0, 3, 5, 7] = 0.9  # the best push
    height = np.zeros((32, 32))
    first, second = memory.choose(q, height), memory.choose(q, height)
    assert np.unravel_index(first, SHAPE)[0] == np.unravel_index(second, SHAPE)[0] == 1  # two grasps, refused
    assert memory.choose(q, height) == np.ravel_multi_index((0, 3, 5, 7), SHAPE)  # then the best push
    third_push = memory.choose(q, height)  # that push changed nothing either: the next best untried push
    assert np.unravel_index(third_push, SHAPE)[0] == 0 and third_push != np.ravel_multi_index((0, 3, 5, 7), SHAPE)
    changed = height.copy()
    changed.reshape(-1)[:change_threshold_pixels(32) + 1] = 0.05
    assert np.unravel_index(memory.choose(q, changed), SHAPE)[0] == 1  # a new scene: grasps first again
    plain = FailureMemory(SHAPE, RESOLUTION)  # the protocol's default: grasps on, whatever was refused
    assert all(np.unravel_index(plain.choose(q, height), SHAPE)[0] == 1 for _ in range(4))
    with pytest.raises(ValueError, match=r"push_after must be None or >= 1 with push and grasp maps"):
        FailureMemory((1, 4, 32, 32), RESOLUTION, push_after=2)


def test_the_training_memory_masks_what_changed_nothing_pushes_after_refusals_and_remembers_explored_actions():
    from sb3_pushgrasp.failure_memory import TrainingMemory

    memory = TrainingMemory(SHAPE, push_after=2, resolution=RESOLUTION)
    q = np.random.default_rng(1).uniform(0.0, 0.5, SHAPE)[None]
    q[0, 1] += 1.0  # every grasp above every push
    q[0, 0, 3, 5, 7] = 0.9  # the best push
    height = np.zeros((1, 32, 32))
    memory.observe(height)
    first = memory.acted(memory.choose(q))
    memory.observe(height)  # nothing changed: the grasp is masked, another is chosen
    second = memory.acted(memory.choose(q))
    assert np.unravel_index(int(first[0]), SHAPE)[0] == np.unravel_index(int(second[0]), SHAPE)[0] == 1
    assert second[0] != first[0]
    memory.observe(height)  # two grasps refused: the best push
    assert memory.choose(q)[0] == np.ravel_multi_index((0, 3, 5, 7), SHAPE)
    explored = np.array([np.ravel_multi_index((1, 2, 20, 20), SHAPE)])
    memory.acted(explored)  # an exploring action acted instead; it is the one masked next
    memory.observe(height)
    assert memory.state[0][0][1, 2, 20, 20] and not memory.state[0][0][1, 0, 20, 20]
    changed = height.copy()
    changed.reshape(-1)[:change_threshold_pixels(32) + 1] = 0.05
    memory.observe(changed)  # a new scene (or episode): nothing masked, grasps first again
    assert not memory.state[0].any() and np.unravel_index(int(memory.choose(q)[0]), SHAPE)[0] == 1


def test_a_dqn_with_the_training_memory_does_not_repeat_a_greedy_action_in_an_unchanged_scene(tmp_path):
    import sb3_pushgrasp  # noqa: F401  (registers the ids)
    from sb3_pushgrasp import PushGraspDQN

    env = gym.make("PushGraspGain-v0", heightmap_size=32, num_rotations=4, camera_image_size=(160, 120), num_objects=3)
    kwargs = dict(seed=0, policy_kwargs=dict(num_rotations=4, backbone="small"), exploration="beside")
    obs, _ = env.reset(seed=3)
    plain = PushGraspDQN("PushGraspPolicy", env, **kwargs)
    plain.exploration_rate = 0.0
    assert plain.predict(obs)[0] == plain.predict(obs)[0]  # SB3's greedy step: the same action again
    model = PushGraspDQN("PushGraspPolicy", env, training_memory=2, **kwargs)
    model.exploration_rate = 0.0
    taken = [int(model.predict(obs)[0]) for _ in range(3)]
    assert len(set(taken)) == 3
    model.save(tmp_path / "model.zip")
    loaded = PushGraspDQN.load(tmp_path / "model.zip", env=env)
    assert loaded.training_memory == 2 and (loaded._memory.state[0] == model._memory.state[0]).all()
    assert GreedyActor(loaded, env).memory.push_after == 2  # deployed with the push rule it trained with
    assert GreedyActor(plain, env).memory.push_after is None
    with pytest.raises(ValueError, match="training_memory must be None or a number of refused grasps"):
        PushGraspDQN("PushGraspPolicy", env, training_memory=-1, **kwargs)
    with pytest.raises(ValueError, match="training_memory needs exploration"):
        PushGraspDQN("PushGraspPolicy", env, training_memory=2, **{**kwargs, "exploration": "uniform"})
    env.close()
