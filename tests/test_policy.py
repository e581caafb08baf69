"""Q-network, policy and PushGraspDQN at tiny sizes (small trunk, 16 x 16, 4 rotations)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3 import DQN
from stable_baselines3.common.logger import configure

from fake_env import BlockGraspEnv
from sb3_pushgrasp import PushGraspDQN, PushGraspPolicy
from sb3_pushgrasp.policies.q_network import PushGraspQNetwork

SIZE, ROTATIONS = 16, 4
TINY_POLICY = dict(num_rotations=ROTATIONS, backbone="small", input_zoom=2, rotation_chunk=3, precision="fp32")


def spaces_for(size: int = SIZE, primitives: int = 2, rotations: int = ROTATIONS) -> tuple[spaces.Dict, spaces.Discrete]:
    observation = spaces.Dict({
        "color": spaces.Box(0, 255, (3, size, size), np.uint8),
        "height": spaces.Box(0.0, 0.3, (1, size, size), np.float32),
    })
    return observation, spaces.Discrete(primitives * rotations * size * size)


def random_obs(batch: int = 2, size: int = SIZE, seed: int = 0) -> dict[str, torch.Tensor]:
    generator = torch.Generator().manual_seed(seed)
    return {
        "color": torch.randint(0, 256, (batch, 3, size, size), dtype=torch.uint8, generator=generator),
        "height": torch.rand(batch, 1, size, size, generator=generator) * 0.05,
    }


def make_net(**kwargs) -> PushGraspQNetwork:
    torch.manual_seed(0)
    return PushGraspQNetwork(*spaces_for(), **{**TINY_POLICY, **kwargs}).eval()


def test_flat_order_matches_q_maps_and_codec():
    net = make_net()
    env = BlockGraspEnv(SIZE, ROTATIONS)
    obs = random_obs()
    with torch.no_grad():
        flat, maps = net(obs), net.q_maps(obs)
    assert flat.shape == (2, env.codec.n) and maps.shape == (2, *env.codec.shape)
    for p, r, i, j in [(0, 0, 0, 0), (1, 3, 15, 2), (0, 2, 7, 9), (1, 1, 4, 15)]:
        assert flat[1, env.codec.encode(p, r, i, j)] == maps[1, p, r, i, j]


def test_selective_maps_equal_full_slices():
    net = make_net()
    obs = random_obs(batch=3)
    with torch.no_grad():
        full = net.q_maps(obs)
        some = net.q_maps(obs, primitives=[1], rotations=[3, 1])
        at = net.q_values_at(obs, torch.tensor([1, 0, 1]), torch.tensor([2, 0, 3]))
    torch.testing.assert_close(some[:, 0, 0], full[:, 1, 3], atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(some[:, 0, 1], full[:, 1, 1], atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(at, torch.stack([full[0, 1, 2], full[1, 0, 0], full[2, 1, 3]]), atol=1e-5, rtol=1e-4)


def test_rotated_input_puts_theta_r_on_plus_column():
    """The network sees, for every r, the input direction theta_r along +column of its input."""
    net = make_net(input_zoom=1)
    seen = []
    net.fcns[0].forward = lambda color, height: seen.append(height[:, 0]) or color[:, :1] * 0  # record the inputs
    height = torch.zeros(1, 1, SIZE, SIZE)
    height[0, 0, 8, 13] = 0.3  # 5 px along +column (theta 0) from the centre (7.5, 7.5)
    obs = {"color": torch.zeros(1, 3, SIZE, SIZE, dtype=torch.uint8), "height": height}
    for r in range(ROTATIONS):
        seen.clear()
        # Rotate the feature to theta_r about the centre: theta_r = r * 90 degrees.
        rotated = torch.rot90(height, k=-r, dims=(2, 3)) if r else height  # rows grow with +y
        net.q_maps({"color": obs["color"], "height": rotated}, primitives=[0], rotations=[r])
        inputs = seen[0][0]
        row, col = divmod(int(inputs.argmax()), inputs.shape[-1])
        centre = (inputs.shape[-1] - 1) / 2
        assert abs(row - centre) <= 1 and col - centre > 3, (r, row, col)


def test_only_executed_maps_receive_gradient():
    env = BlockGraspEnv(SIZE, ROTATIONS)
    model = PushGraspDQN("PushGraspPolicy", env, policy_kwargs=TINY_POLICY, learning_starts=0, batch_size=4, seed=0)
    model.set_logger(configure(None, []))
    obs, _ = env.reset(seed=0)
    grasp = env.codec.encode("grasp", 1, 3, 3)
    for _ in range(4):  # only grasps in the buffer
        next_obs, reward, terminated, _, info = env.step(grasp)
        model.replay_buffer.add({k: v[None] for k, v in obs.items()}, {k: v[None] for k, v in next_obs.items()},
                                np.array([grasp]), np.array([reward]), np.array([terminated]), [info])
    model.policy.optimizer.zero_grad()
    model.train(gradient_steps=1, batch_size=4)
    push_grads = [p.grad for p in model.q_net.fcns[0].parameters()]
    grasp_grads = [p.grad for p in model.q_net.fcns[1].parameters()]
    assert all(g is None or not g.any() for g in push_grads)
    assert any(g is not None and g.abs().sum() > 0 for g in grasp_grads)
    assert all(p.grad is None for p in model.q_net_target.parameters())


@pytest.mark.parametrize("algorithm", [PushGraspDQN, DQN])
def test_save_load_round_trip(tmp_path, algorithm):
    env = BlockGraspEnv(SIZE, ROTATIONS)
    model = algorithm(PushGraspPolicy, env, policy_kwargs=TINY_POLICY, learning_starts=5, batch_size=2,
                      buffer_size=50, seed=1)  # SB3's way for a custom policy: the class
    model.learn(12)
    path = tmp_path / "model.zip"
    model.save(path)
    loaded = algorithm.load(path, env=env)
    assert isinstance(loaded.policy, PushGraspPolicy)
    assert loaded.policy.q_net.backbone == "small" and loaded.policy.q_net.num_rotations == ROTATIONS
    obs = random_obs(batch=2, seed=3)
    model.policy.set_training_mode(False)
    loaded.policy.set_training_mode(False)
    with torch.no_grad():
        torch.testing.assert_close(loaded.q_net(obs), model.q_net(obs))
    saved_policy = tmp_path / "policy.pt"
    model.policy.save(saved_policy)
    alone = PushGraspPolicy.load(saved_policy)
    alone.set_training_mode(False)
    with torch.no_grad():
        torch.testing.assert_close(alone.q_net(obs), model.q_net(obs))


def block_learner(seed: int, buffer_size: int, exploration_fraction: float, final_eps: float) -> PushGraspDQN:
    """PushGraspDQN for the block task (fp32, Adam lr 1e-3), untrained."""
    return PushGraspDQN(
        "PushGraspPolicy", BlockGraspEnv(SIZE, ROTATIONS), seed=seed, learning_starts=40, batch_size=8,
        buffer_size=buffer_size, learning_rate=1e-3, exploration_fraction=exploration_fraction,
        exploration_initial_eps=1.0, exploration_final_eps=final_eps, target_update_interval=20,
        policy_kwargs={**TINY_POLICY, "optimizer_class": torch.optim.Adam, "optimizer_kwargs": {}},
    )


def greedy_block_successes(model: PushGraspDQN, episodes: int, first_seed: int) -> int:
    """Successful greedy grasps on ``episodes`` fresh block episodes."""
    test_env = BlockGraspEnv(SIZE, ROTATIONS)
    successes = 0
    for episode in range(episodes):
        obs, _ = test_env.reset(seed=first_seed + episode)
        action, _ = model.predict(obs, deterministic=True)
        successes += int(test_env.step(int(action))[4]["grasp_success"] is True)
    return successes


@pytest.fixture(scope="module")
def trained_model() -> PushGraspDQN:
    """PushGraspDQN after 300 steps on the block task."""
    model = block_learner(seed=0, buffer_size=1000, exploration_fraction=0.5, final_eps=0.1)
    model.learn(300)
    model.policy.set_training_mode(False)
    return model


@pytest.mark.xdist_group("trained_block_model")  # one worker trains the module's model once
def test_learns_to_grasp_the_block(trained_model):
    """The whole loop learns: > 80 % greedy success on fresh episodes after a few hundred steps
    (the untrained network: 0 of 50)."""
    successes = greedy_block_successes(trained_model, 50, 10_000)
    print(f"greedy grasp success after 300 steps: {successes}/50")
    assert successes / 50 > 0.8


@pytest.mark.xdist_group("trained_block_model")
def test_bf16_agrees_with_fp32_and_picks_an_equally_good_action(trained_model):
    fp32 = trained_model.q_net
    bf16 = PushGraspQNetwork(*spaces_for(), **{**TINY_POLICY, "precision": "bf16"}).eval()
    bf16.load_state_dict(fp32.state_dict())
    env = BlockGraspEnv(SIZE, ROTATIONS)
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        tensors = {key: torch.as_tensor(value)[None] for key, value in obs.items()}
        with torch.no_grad():
            a, b = fp32(tensors)[0], bf16(tensors)[0]
        assert torch.corrcoef(torch.stack([a, b]))[0, 1] > 0.99
        assert (a - b).abs().max() < 0.05 * (a.max() - a.min())
        best = int(b.argmax())  # bf16's choice: as good as fp32's best, and a grasp on the block
        assert a[best] >= a.max() - 0.02 * (a.max() - a.min()), seed
        assert env.step(best)[4]["grasp_success"] is True, seed


@pytest.mark.parametrize("exploration", ["primitive", "object", "uniform"])
def test_exploration_rules(exploration):
    env = BlockGraspEnv(SIZE, ROTATIONS)
    model = PushGraspDQN("PushGraspPolicy", env, policy_kwargs=TINY_POLICY, exploration=exploration, seed=0)
    model.exploration_rate = 1.0
    obs, _ = env.reset(seed=0)
    np.random.seed(0)
    actions = [env.codec.decode(int(model.predict(obs)[0])) for _ in range(40)]
    assert {a.primitive for a in actions} == {"push", "grasp"}
    if exploration == "object":
        assert all(obs["height"][0, a.row, a.col] > 0.01 for a in actions)
    if exploration == "primitive":  # the best pixel and rotation of the chosen primitive
        with torch.no_grad():
            maps = model.q_net.q_maps(model.policy.obs_to_tensor(obs)[0])[0]
        for a in actions[:5]:
            assert maps[a.primitive_index, a.rotation, a.row, a.col] == maps[a.primitive_index].max()


def test_paper_defaults():
    model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(SIZE, ROTATIONS), policy_kwargs=TINY_POLICY)
    optimizer = model.policy.optimizer
    assert isinstance(optimizer, torch.optim.SGD)
    group = optimizer.param_groups[0]
    assert (group["lr"], group["momentum"], group["weight_decay"]) == (1e-4, 0.9, 2e-5)
    assert model.gamma == 0.6 and model.exploration_initial_eps == 0.65 and model.exploration_final_eps == 0.1


@pytest.mark.parametrize(("observation", "action", "kwargs", "message"), [
    (spaces.Dict({"rgb": spaces.Box(0, 255, (3, 16, 16), np.uint8)}), None, {}, "'color' and 'height'"),
    (spaces.Dict({"color": spaces.Box(0, 255, (3, 16, 16), np.float32),
                  "height": spaces.Box(0, 1, (1, 16, 16), np.float32)}), None, {}, "uint8 Box"),
    (spaces.Dict({"color": spaces.Box(0, 255, (3, 16, 16), np.uint8),
                  "height": spaces.Box(0, 1, (1, 8, 8), np.float32)}), None, {}, "'height' must be"),
    (None, spaces.Discrete(1000), {}, "does not fit P x R x S x S"),
    (None, None, {"backbone": "vgg"}, "unknown backbone 'vgg'"),
    (None, None, {"precision": "fp8"}, "unknown precision"),
])
def test_bad_spaces_and_arguments(observation, action, kwargs, message):
    default_observation, default_action = spaces_for()
    with pytest.raises(ValueError, match=message):
        PushGraspQNetwork(observation or default_observation, action or default_action, **{**TINY_POLICY, **kwargs})


def test_bad_weights_file_and_unknown_policy_argument(tmp_path):
    path = tmp_path / "wrong.pt"
    torch.save({"conv.weight": torch.zeros(1)}, path)
    with pytest.raises(ValueError, match="does not fit small"):
        make_net(pretrained=str(path))
    with pytest.raises(ValueError, match="unknown PushGraspPolicy arguments \\['net_arch'\\]"):
        PushGraspDQN("PushGraspPolicy", BlockGraspEnv(SIZE, ROTATIONS), policy_kwargs={**TINY_POLICY, "net_arch": [64]})
    with pytest.raises(ValueError, match="unknown exploration"):
        PushGraspDQN("PushGraspPolicy", BlockGraspEnv(SIZE, ROTATIONS), policy_kwargs=TINY_POLICY, exploration="greedy")


def test_warm_up_explores_with_the_same_rule():
    env = BlockGraspEnv(SIZE, ROTATIONS)
    model = PushGraspDQN("PushGraspPolicy", env, policy_kwargs=TINY_POLICY, exploration="object", learning_starts=50,
                         seed=0)
    obs, _ = env.reset(seed=1)
    model._last_obs = {key: value[None] for key, value in obs.items()}
    np.random.seed(1)
    for _ in range(10):
        action, buffer_action = model._sample_action(learning_starts=50, n_envs=1)
        decoded = env.codec.decode(int(action[0]))
        assert obs["height"][0, decoded.row, decoded.col] > 0.01 and buffer_action[0] == action[0]


@pytest.mark.slow
def test_longer_learning_run_reaches_95_percent_on_the_block_task():
    """The long learning check (``pytest -m slow``; 18 min on the 2-core CPU with a training run
    beside it): 1000 steps, three seeds, each > 95 % greedy success on 100 fresh episodes (all
    three reached 100/100). The default suite keeps the 300-step check above."""
    for seed in range(3):
        model = block_learner(seed, buffer_size=2000, exploration_fraction=0.4, final_eps=0.05)
        model.learn(1000)
        successes = greedy_block_successes(model, 100, 20_000)
        print(f"seed {seed}: greedy grasp success after 1000 steps: {successes}/100")
        assert successes > 95, (seed, successes)


def test_every_batch_holds_the_newest_transition_and_draws_the_rest_as_sb3_does():
    model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(size=16), seed=0, learning_starts=0, batch_size=4,
                         policy_kwargs=TINY_POLICY)
    model.set_logger(configure(None, []))
    model.learn(10)
    buffer = model.replay_buffer
    newest = (buffer.pos - 1) % buffer.buffer_size
    np.random.seed(3)
    batch = model._sample(4)
    np.random.seed(3)
    uniform = buffer.sample(4)
    assert int(batch.actions[0]) == int(buffer.actions[newest, 0].item())
    assert float(batch.rewards[0]) == float(buffer.rewards[newest, 0].item())
    torch.testing.assert_close(batch.actions[1:], uniform.actions[1:])  # the other rows: SB3's own draw
    model.train_on_newest = False
    np.random.seed(3)
    torch.testing.assert_close(model._sample(4).actions, uniform.actions)


@pytest.mark.parametrize("exploration", ["object", "primitive"])
def test_grasp_first_acts_only_by_grasps_for_its_steps(exploration):
    """Xu et al.'s grasp-first phase: every action of the first ``grasp_first`` steps is a grasp,
    greedy or exploring; afterwards pushes come back."""
    model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(SIZE, ROTATIONS), policy_kwargs=TINY_POLICY, seed=0,
                         exploration=exploration, grasp_first=25, learning_starts=5, batch_size=2, buffer_size=60,
                         exploration_initial_eps=0.9, exploration_final_eps=0.9)
    model.set_logger(configure(None, []))
    model.learn(60)
    primitives, _, _ = model.codec.split(model.replay_buffer.actions[:60, 0, 0].astype(np.int64))
    assert (primitives[:25] == 1).all()
    assert (primitives[25:] == 0).sum() > 5  # eps 0.9: about half of the later actions push
    with pytest.raises(ValueError, match="grasp_first needs exploration"):
        PushGraspDQN("PushGraspPolicy", BlockGraspEnv(SIZE, ROTATIONS), policy_kwargs=TINY_POLICY, exploration="uniform",
                     grasp_first=5)
    with pytest.raises(ValueError, match="grasp_first must be a number of steps >= 0, got -1"):
        PushGraspDQN("PushGraspPolicy", BlockGraspEnv(SIZE, ROTATIONS), policy_kwargs=TINY_POLICY, grasp_first=-1)

