"""The project's reward (docs/design.md §6a): graspability from the height map, pushes paid only
for a gain in it, and a push that gained nothing learnt with no future value."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from sb3_pushgrasp.buffers import CompactReplayBuffer
from sb3_pushgrasp.envs.registration import ENV_IDS, PAPER_ENV_IDS, make_push_grasp_env
from sb3_pushgrasp.envs.wrappers import GraspabilityReward
from sb3_pushgrasp.info import NO_FUTURE_VALUE
from sb3_pushgrasp.vision.graspability import graspable_pairs

SIZE, RESOLUTION, ROTATIONS = 112, 0.448 / 112, 16  # the fast profile's map: 4 mm pixels
CUBE = 10  # a 4 cm cube is 10 pixels


def table(*cubes: tuple[int, int], size: int = CUBE, height: float = 0.04) -> np.ndarray:
    """A height map with square blocks whose top-left pixels are ``cubes`` (row, col)."""
    h = np.zeros((SIZE, SIZE), np.float32)
    for row, col in cubes:
        h[row:row + size, col:col + size] = height
    return h


def closing_axes(mask: np.ndarray) -> set[int]:
    return {int(r) for r in np.nonzero(mask)[0]}


def test_a_lone_cube_is_graspable_at_its_centre_at_every_rotation():
    pairs = graspable_pairs(table((50, 50)), RESOLUTION, ROTATIONS)
    assert pairs[:, 55, 55].all()
    assert not pairs[:, 30, 30].any()  # bare table: nothing to grasp
    assert not graspable_pairs(np.zeros((SIZE, SIZE)), RESOLUTION, ROTATIONS).any()


@pytest.mark.parametrize("side", range(8))
def test_a_neighbour_blocks_the_closing_directions_that_point_at_it(side):
    """A neighbour 0.4 cm away in each of eight directions: the grasps closing towards it (within
    the pads' width) are blocked, those across it stay open."""
    angle = 2 * math.pi * side / 8
    offset = (round(math.sin(angle) * (CUBE + 1)), round(math.cos(angle) * (CUBE + 1)))
    pairs = graspable_pairs(table((50, 50), (50 + offset[0], 50 + offset[1])), RESOLUTION, ROTATIONS)
    at_centre = closing_axes(pairs[:, 55, 55])
    towards = {(2 * side) % ROTATIONS, (2 * side + 8) % ROTATIONS}  # rotation r closes along 2 pi r / 16
    across = {(2 * side + 4) % ROTATIONS, (2 * side + 12) % ROTATIONS}
    assert not towards & at_centre and across <= at_centre, (side, sorted(at_centre))


def test_a_low_neighbour_leaves_room_for_the_fingertips():
    """Fingertips go 3 cm below the top of a 4 cm cube: a 5 mm high neighbour is under them."""
    h = table((50, 50))
    h[50:60, 61:71] = 0.005  # below the occupancy threshold too: bare table to the env
    assert graspable_pairs(h, RESOLUTION, ROTATIONS)[:, 55, 55].all()


def gain_wrapper() -> GraspabilityReward:
    env = make_push_grasp_env("task", heightmap_size=SIZE, num_rotations=4, camera_image_size=(64, 48), num_objects=1)
    return GraspabilityReward(env)


def test_separating_touching_blocks_gains_and_is_paid_its_band():
    wrapper = gain_wrapper()
    try:
        together, apart = table((50, 40), (50, 51)), table((50, 30), (50, 61))
        pairs, gain = wrapper.gain(together, apart)
        assert gain >= wrapper.min_gain and pairs == graspable_pairs(apart, RESOLUTION, ROTATIONS).sum()
        push = {"primitive": "push", "objects_out_step": 0, "change_ratio": 0.3, "graspability_gain": gain}
        assert wrapper.reward(push) == 0.5 and not push.get(NO_FUTURE_VALUE)
        # The same blocks moved together, or a lone block moved about: no gain, -0.1, no future value.
        for before, after in ((apart, together), (table((50, 30)), table((20, 70)))):
            info = {**push, "graspability_gain": wrapper.gain(before, after)[1]}
            assert wrapper.reward(info) == -0.1 and info[NO_FUTURE_VALUE] is True
        lost = {**push, "graspability_gain": 1.0, "objects_out_step": 1}
        assert wrapper.reward(lost) == -0.1 and not lost.get(NO_FUTURE_VALUE)  # paid as the paper pays it
    finally:
        wrapper.close()


def test_on_the_env_a_push_at_bare_table_has_no_future_and_a_grasp_is_the_papers():
    env = gym.make("PushGraspGain-v0", heightmap_size=32, num_rotations=4, camera_image_size=(64, 48), num_objects=2)
    try:
        env.reset(seed=3)
        codec = env.unwrapped.codec
        height = env.unwrapped.heightmap.height
        row, col = np.unravel_index(np.argmin(height + (np.arange(32) < 4)[:, None]), height.shape)  # bare table
        _, reward, _, _, info = env.step(codec.encode("push", 0, int(row), int(col)))
        assert (reward, info[NO_FUTURE_VALUE]) == (-0.1, True) and info["graspability_gain"] <= 0
        _, reward, _, _, info = env.step(codec.encode("grasp", 1, int(row), int(col)))
        assert reward == (1.0 if info["grasp_success"] else -1.0) and info[NO_FUTURE_VALUE] is False
    finally:
        env.close()


def test_the_replay_buffer_learns_a_step_without_future_as_terminal():
    from gymnasium import spaces

    space = spaces.Dict({"color": spaces.Box(0, 255, (3, 4, 4), np.uint8), "height": spaces.Box(0, 1, (1, 4, 4), np.float32)})
    buffer = CompactReplayBuffer(10, space, spaces.Discrete(8), device="cpu")
    rng = np.random.default_rng(0)
    for step in range(6):
        obs = {"color": rng.integers(0, 255, (1, 3, 4, 4), dtype=np.uint8), "height": rng.random((1, 1, 4, 4), np.float32)}
        nxt = {"color": rng.integers(0, 255, (1, 3, 4, 4), dtype=np.uint8), "height": rng.random((1, 1, 4, 4), np.float32)}
        buffer.add(obs, nxt, np.array([[1]]), np.array([0.5]), np.array([False]), [{NO_FUTURE_VALUE: step % 2 == 1}])
    samples = buffer.samples_at(np.arange(6), np.zeros(6, dtype=int))
    assert samples.dones.reshape(-1).tolist() == [0.0, 1.0, 0.0, 1.0, 0.0, 1.0]
    state = buffer.__dict__.copy()
    del state["no_future"]  # a buffer pickled before the flag existed
    old = CompactReplayBuffer.__new__(CompactReplayBuffer)
    old.__setstate__(state)
    assert not old.no_future.any()


def test_the_papers_four_ids_are_the_papers_and_ours_is_registered_beside_them():
    assert PAPER_ENV_IDS == ("PushGrasp-v0", "PushGraspSingleView-v0", "GraspOnly-v0", "PushGraspSingleReward-v0")
    assert {env_id: ENV_IDS[env_id]["reward"] for env_id in PAPER_ENV_IDS} == {
        "PushGrasp-v0": "piecewise", "PushGraspSingleView-v0": "piecewise", "GraspOnly-v0": "piecewise",
        "PushGraspSingleReward-v0": "change"}
    assert ENV_IDS["PushGraspGain-v0"] == {"cameras": "dual", "primitives": ("push", "grasp"), "reward": "graspability"}
    env = gym.make("PushGrasp-v0", heightmap_size=32, num_rotations=4, camera_image_size=(64, 48))
    with pytest.raises(ValueError, match=r"min_gain must be in \(0, 1\], got 0"):
        GraspabilityReward(env, min_gain=0)
    env.close()


def test_beside_pushes_start_on_the_table_near_an_object_and_go_towards_it():
    from sb3_pushgrasp.exploration import push_beside

    height = table((50, 50))
    np.random.seed(0)
    for _ in range(50):
        rotation, pixel = push_beside(height, ROTATIONS)
        row, col = divmod(pixel, SIZE)
        assert height[row, col] == 0  # on the table, not on the cube
        nearest = np.hypot(np.clip(row, 50, 59) - row, np.clip(col, 50, 59) - col)
        assert 4 <= nearest <= 8  # 1.6-3.2 cm, in 4 mm pixels
        angle = 2 * math.pi * rotation / ROTATIONS
        ahead = (row + 6 * math.sin(angle), col + 6 * math.cos(angle))  # 2.4 cm along the push
        assert np.hypot(ahead[0] - 54.5, ahead[1] - 54.5) < np.hypot(row - 54.5, col - 54.5)  # closer to the cube
    assert push_beside(np.zeros((SIZE, SIZE)), ROTATIONS) is None


def test_beside_exploration_pushes_from_the_table_and_grasps_on_objects():
    from fake_env import BlockGraspEnv
    from stable_baselines3.common.logger import configure

    from sb3_pushgrasp import PushGraspDQN

    env = BlockGraspEnv(32, 4, block=6)
    model = PushGraspDQN("PushGraspPolicy", env, exploration="beside", seed=0, learning_starts=40, buffer_size=40,
                         policy_kwargs=dict(num_rotations=4, backbone="small"))
    model.set_logger(configure(None, []))
    model.learn(40)  # all warm-up: every action explores
    buffer = model.replay_buffer
    primitives, _, pixels = model.codec.split(buffer.actions[:40, 0, 0].astype(np.int64))
    heights = np.stack([buffer.frames(buffer.obs_ids[k:k + 1, 0])["height"][0, 0].numpy() for k in range(40)])
    on_object = heights.reshape(40, -1)[np.arange(40), pixels] > 0.01
    assert on_object[primitives == 1].all() and not on_object[primitives == 0].any()
    assert 0 < (primitives == 0).sum() < 40


def test_beside_exploration_measures_its_ring_with_the_envs_own_resolution():
    from fake_env import BlockGraspEnv
    from stable_baselines3.common.logger import configure

    from sb3_pushgrasp import PushGraspDQN

    env = BlockGraspEnv(32, 4, block=6)
    env.heightmap_resolution = 0.004  # 4 mm pixels: the ring is 4-8 pixels (the default 14 mm: 1.1-2.3)
    model = PushGraspDQN("PushGraspPolicy", env, exploration="beside", seed=0, learning_starts=60, buffer_size=60,
                         policy_kwargs=dict(num_rotations=4, backbone="small"))
    model.set_logger(configure(None, []))
    model.learn(60)
    buffer = model.replay_buffer
    primitives, _, pixels = model.codec.split(buffer.actions[:60, 0, 0].astype(np.int64))
    distances = []
    for k in np.nonzero(primitives == 0)[0]:
        occupied = buffer.frames(buffer.obs_ids[k:k + 1, 0])["height"][0, 0].numpy() > 0.01
        row, col = divmod(int(pixels[k]), 32)
        distances.append(np.hypot(*(np.argwhere(occupied) - [row, col]).T).min())
    assert distances and 4 <= min(distances) and max(distances) <= 8  # the env's pixels sized the ring
    env.close()


def painted(height: np.ndarray, *boxes: tuple[int, int, int, int, tuple[int, int, int]]) -> np.ndarray:
    """A colour map ``(3, S, S)``: table grey, each box ``(row, col, rows, cols, rgb)`` painted."""
    color = np.full((3, SIZE, SIZE), 120, np.uint8)
    for row, col, rows, cols, rgb in boxes:
        color[:, row:row + rows, col:col + cols] = np.array(rgb, np.uint8)[:, None, None]
    return color


def test_segments_split_touching_objects_by_colour_or_height_and_drop_specks():
    from sb3_pushgrasp.vision.segments import label_segments

    height = table((40, 40), (40, 50))  # two cubes side by side, touching
    two_colours = painted(height, (40, 40, 10, 10, (200, 40, 40)), (40, 50, 10, 10, (40, 40, 200)))
    labels = label_segments(height, two_colours, RESOLUTION)
    assert labels.max() == 2 and len(np.unique(labels[40:50, 40:50])) == 1 and labels[45, 45] != labels[45, 55]
    one_colour = painted(height, (40, 40, 10, 20, (200, 40, 40)))
    assert label_segments(height, one_colour, RESOLUTION).max() == 1  # no seam to see
    height[40:50, 50:60] = 0.025  # a lower neighbour of the same colour: split by height
    assert label_segments(height, one_colour, RESOLUTION).max() == 2
    height[80:82, 80:82] = 0.03  # 0.6 cm by 0.6 cm: a speck, not an object
    assert label_segments(height, one_colour, RESOLUTION)[80, 80] == 0
    with pytest.raises(ValueError, match=r"height \(S, S\) and color \(3, S, S\)"):
        label_segments(height, one_colour[:, :10], RESOLUTION)


def test_shear_pushes_slide_an_object_along_its_neighbour_from_beyond_its_end():
    from sb3_pushgrasp.exploration import push_shear, shear_candidates

    height = np.zeros((SIZE, SIZE), np.float32)
    height[30:70, 40:46] = height[30:70, 46:52] = 0.025  # two bars side by side, along the rows (y)
    color = painted(height, (30, 40, 40, 6, (200, 40, 40)), (30, 46, 40, 6, (40, 40, 200)))
    np.random.seed(0)
    directions = set()
    for _ in range(40):
        rotation, pixel = push_shear(height, color, ROTATIONS, RESOLUTION)
        row, col = divmod(pixel, SIZE)
        assert height[row, col] == 0 and 40 <= col < 52  # on the table, in line with a bar
        assert 3.5 <= min(abs(row - 30), abs(row - 69)) <= 8.5  # 1.6-3.2 cm beyond its end pixel, rounded
        angle = 2 * math.pi * rotation / ROTATIONS
        assert abs(math.cos(angle)) < 1e-9 and math.sin(angle) * (50 - row) > 0  # along the bars, into them
        directions.add(rotation)
    assert directions == {ROTATIONS // 4, 3 * ROTATIONS // 4}  # from either end
    candidates = shear_candidates(height, color, ROTATIONS, RESOLUTION)  # each bar, each way, 2.4 cm out
    assert sorted(candidates) == sorted((rotation, row * SIZE + col) for rotation, row in ((4, 24), (12, 75))
                                        for col in (42, 48))  # a 6-pixel bar's middle, 42.5, rounds to 42
    lone = painted(height, (30, 40, 40, 6, (200, 40, 40)))
    height[30:70, 46:52] = 0
    assert push_shear(height, lone, ROTATIONS, RESOLUTION) is None  # nothing touches it: no boundary
    assert shear_candidates(height, lone, ROTATIONS, RESOLUTION) == []


def test_shear_exploration_reads_the_colour_map_and_falls_back_beside_a_lone_object():
    from fake_env import BlockGraspEnv
    from stable_baselines3.common.logger import configure

    from sb3_pushgrasp import PushGraspDQN
    from sb3_pushgrasp.exploration import explore_at_objects

    env = BlockGraspEnv(32, 4, block=6)
    model = PushGraspDQN("PushGraspPolicy", env, exploration="shear", seed=0, learning_starts=20, buffer_size=20,
                         policy_kwargs=dict(num_rotations=4, backbone="small"))
    model.set_logger(configure(None, []))
    model.learn(20)
    primitives, _, pixels = model.codec.split(model.replay_buffer.actions[:20, 0, 0].astype(np.int64))
    heights = np.stack([model.replay_buffer.frames(model.replay_buffer.obs_ids[k:k + 1, 0])["height"][0, 0].numpy()
                        for k in range(20)])
    on_object = heights.reshape(20, -1)[np.arange(20), pixels] > 0.01
    assert (primitives == 0).any() and not on_object[primitives == 0].any()  # one block: pushed from beside it
    with pytest.raises(ValueError, match="'shear' exploration needs the colour heightmap"):
        explore_at_objects(heights[0], model.codec, lambda: 0, "shear")
    env.close()


def test_the_memorys_push_after_refused_grasps_is_the_best_untried_shear_push():
    from sb3_pushgrasp.exploration import ShearPushes, shear_candidates
    from sb3_pushgrasp.failure_memory import FailureMemory

    height = np.zeros((SIZE, SIZE), np.float32)
    height[30:70, 40:46] = height[30:70, 46:52] = 0.025  # two bars side by side, along the rows
    color = painted(height, (30, 40, 40, 6, (200, 40, 40)), (30, 46, 40, 6, (40, 40, 200)))
    pushes = ShearPushes(ROTATIONS, RESOLUTION)
    flat = pushes(height[None], color)
    assert sorted(flat.tolist()) == sorted(r * SIZE * SIZE + p for r, p in shear_candidates(height, color, ROTATIONS,
                                                                                          RESOLUTION))
    shape = (2, ROTATIONS, SIZE, SIZE)
    q = np.random.default_rng(2).uniform(0.0, 0.5, shape)
    q[1] += 1.0  # every grasp above every push
    q[0, 0, 5, 5] = 0.95  # the best push, at no boundary
    ranked = flat[np.argsort(-q[0].reshape(-1)[flat])]  # the candidates, best first
    memory = FailureMemory(shape, RESOLUTION, push_after=2, push_candidates=pushes)
    grasps = [memory.choose(q, height, color) for _ in range(2)]
    assert all(np.unravel_index(g, shape)[0] == 1 for g in grasps)  # two grasps, refused
    chosen = [memory.choose(q, height, color) for _ in range(len(flat))]
    assert chosen == ranked.tolist()  # then the shear pushes, best first, none twice
    assert memory.choose(q, height, color) == np.ravel_multi_index((0, 0, 5, 5), shape)  # none left: any push
    with pytest.raises(ValueError, match="push_candidates needs the observation's colour map"):
        FailureMemory(shape, RESOLUTION, push_after=2, push_candidates=pushes).choose(q, height)


def _memory_dqn_saved_and_loaded(tmp_path, exploration: str, **memory_options):
    """A lone-block env, the DQN's keyword arguments, a DQN with ``training_memory=2`` and
    ``memory_options`` after one greedy training choice (through its training memory), and that
    DQN saved and loaded."""
    from fake_env import BlockGraspEnv

    from sb3_pushgrasp import PushGraspDQN

    env = BlockGraspEnv(32, 4, block=6, end_on_failure=False)
    kwargs = dict(seed=0, policy_kwargs=dict(num_rotations=4, backbone="small"), exploration=exploration)
    model = PushGraspDQN("PushGraspPolicy", env, training_memory=2, **memory_options, **kwargs)
    model.exploration_rate = 0.0
    model.predict(env.reset(seed=0)[0])  # a training step's choice: through the training memory
    model.save(tmp_path / "model.zip")
    return env, kwargs, model, PushGraspDQN.load(tmp_path / "model.zip", env=env)


def test_a_dqn_with_shear_memory_pushes_takes_them_in_training_and_when_deployed(tmp_path):
    from sb3_pushgrasp import PushGraspDQN
    from sb3_pushgrasp.experiments.failure_memory import GreedyActor

    env, kwargs, model, loaded = _memory_dqn_saved_and_loaded(tmp_path, "beside", memory_pushes="shear")
    assert model._memory.memory.push_candidates == model._memory_candidates()[0] is not None
    assert loaded.memory_pushes == "shear" and GreedyActor(loaded, env, memory=False).pushes == "shear"
    obs, _ = env.reset(seed=0)
    state = None
    for _ in range(4):  # a lone block: no boundary to shear, so the rule's pushes are any push
        action, state = loaded.predict(obs, state, deterministic=True)
    assert state[3][0] >= 2 and loaded.codec.decode(int(action)).primitive == "push"
    assert PushGraspDQN("PushGraspPolicy", env, training_memory=2, **kwargs)._memory_candidates() == (None, None)
    with pytest.raises(ValueError, match="unknown memory_pushes 'edge'; allowed: best, shear"):
        PushGraspDQN("PushGraspPolicy", env, training_memory=2, memory_pushes="edge", **kwargs)


def test_access_exploration_grasps_where_the_open_pads_land_on_free_space():
    from sb3_pushgrasp.actions import ActionCodec
    from sb3_pushgrasp.exploration import explore_at_objects, grasp_access
    from sb3_pushgrasp.vision.graspability import graspable_pairs

    height = np.zeros((SIZE, SIZE), np.float32)
    height[30:70, 40:46] = height[30:70, 46:52] = 0.025  # two bars pressed together, 2.4 cm wide in all
    color = painted(height, (30, 40, 40, 6, (200, 40, 40)), (30, 46, 40, 6, (40, 40, 200)))
    height[80:86, 20:26] = 0.03  # a lone cube, 2.4 cm: the pads fit around it
    graspable = graspable_pairs(height, RESOLUTION, ROTATIONS)
    codec = ActionCodec(("push", "grasp"), ROTATIONS, SIZE, SIZE)
    np.random.seed(0)
    for _ in range(30):
        rotation, pixel = grasp_access(height, ROTATIONS, RESOLUTION)
        assert graspable[rotation].reshape(-1)[pixel]
        primitive, rotation, pixel = codec.split(explore_at_objects(height, codec, lambda: 1, "access", RESOLUTION,
                                                                    color))
        assert primitive == 1 and graspable[rotation].reshape(-1)[pixel]
    primitive, rotation, pixel = codec.split(explore_at_objects(height, codec, lambda: 0, "access", RESOLUTION, color))
    row, col = divmod(int(pixel), SIZE)
    assert primitive == 0 and height[row, col] == 0 and 40 <= col < 52  # pushes as "shear": beyond a bar's end
    empty = np.zeros((SIZE, SIZE), np.float32)  # nothing on the table: no pair where the pads land beside an object
    assert grasp_access(empty, ROTATIONS, RESOLUTION) is None
    primitive, rotation, pixel = codec.split(explore_at_objects(empty, codec, lambda: 1, "access", RESOLUTION, color))
    assert primitive == 1 and 0 <= rotation < ROTATIONS and 0 <= pixel < SIZE * SIZE  # the "object" rule's draw


def test_the_memory_with_pad_room_grasps_chooses_a_grasp_only_where_both_open_pads_land_on_free_space():
    from sb3_pushgrasp.exploration import PadRoomGrasps
    from sb3_pushgrasp.failure_memory import FailureMemory
    from sb3_pushgrasp.vision.graspability import graspable_pairs

    height = np.zeros((SIZE, SIZE), np.float32)
    height[30:70, 40:64] = 0.025  # four bars pressed together, 9.6 cm across: open to grasps at its corners only
    height[80:86, 20:26] = 0.03  # a lone 2.4 cm cube
    room = PadRoomGrasps(ROTATIONS, RESOLUTION)
    open_pairs = room(height[None])
    assert open_pairs.shape == (ROTATIONS, SIZE, SIZE) and (open_pairs == graspable_pairs(height, RESOLUTION,
                                                                                         ROTATIONS)).all()
    shape = (2, ROTATIONS, SIZE, SIZE)
    q = np.random.default_rng(3).uniform(0.0, 0.5, shape)
    q[1, :, 30:70, 40:64] += 2.0  # the network's favourites: grasps into the middle of the pressed bars
    q[1, 4, 50, 52] = 3.0
    memory = FailureMemory(shape, RESOLUTION, grasp_candidates=room)
    chosen = [np.unravel_index(memory.choose(q, height), shape) for _ in range(12)]  # nothing changes: each refused
    assert all(primitive == 1 and open_pairs[rotation, row, col] for primitive, rotation, row, col in chosen)
    assert len({(r, row, col) for _, r, row, col in chosen}) == 12
    plain = FailureMemory(shape, RESOLUTION)
    assert plain.choose(q, height) == np.ravel_multi_index((1, 4, 50, 52), shape)  # without: the favourite
    closed = np.zeros((SIZE, SIZE), np.float32)  # nothing where the pads have room: every untried grasp may go
    assert FailureMemory(shape, RESOLUTION, grasp_candidates=room).choose(q, closed) == plain.choose(q, closed)


def test_a_dqn_with_pad_room_memory_grasps_keeps_them_when_saved_and_names_a_bad_value(tmp_path):
    from sb3_pushgrasp import PushGraspDQN
    from sb3_pushgrasp.exploration import PadRoomGrasps
    from sb3_pushgrasp.experiments.failure_memory import GreedyActor

    env, kwargs, model, loaded = _memory_dqn_saved_and_loaded(tmp_path, "access", memory_grasps="pads")
    assert isinstance(model._memory.memory.grasp_candidates, PadRoomGrasps)
    assert loaded.memory_grasps == "pads" and isinstance(loaded._memory_candidates()[1], PadRoomGrasps)  # predict's
    assert GreedyActor(loaded, env, memory=False).grasps == "pads"  # the protocol: the model's
    assert GreedyActor(loaded, env, memory=False, grasps="any").grasps == "any"  # evaluate --memory-grasps any
    with pytest.raises(ValueError, match="unknown memory_grasps 'edges'; allowed: any, pads"):
        PushGraspDQN("PushGraspPolicy", env, training_memory=2, memory_grasps="edges", **kwargs)
    with pytest.raises(ValueError, match="unknown memory_grasps 'all'; allowed: any, pads"):
        GreedyActor(loaded, env, memory=False, grasps="all")
