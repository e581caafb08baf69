"""Q-network speed: full inference (ours vs a VPG-style loop), one train step (PushGraspDQN vs DQN),
and replay-buffer bytes per transition.

Run: ``python benchmarks/bench_qnet.py inference --profile paper`` (224^2, zoom 2, 16 rotations,
four DenseNet-121 trunks; many minutes on a 2-core CPU: ``--precision``, ``--chunks`` and
``--repeats 1`` pick fewer), ``... inference --profile fast``, ``--device cuda`` on a GPU,
``... train --profile fast``, ``... replay``, ``... flops --profile fast --peak-gflops 64`` (the
FLOPs of one full inference and of one train step, and the share of the CPU's fp32 peak each
reaches: cores x FMA units x fp32 lanes per unit x 2 x GHz, which the script cannot detect). Each
prints one line per measurement.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Callable
from functools import partial

import numpy as np
import torch
from gymnasium import spaces

from common import median_seconds, paired_times  # the scripts sit side by side in benchmarks/
from sb3_pushgrasp.policies.q_network import PushGraspQNetwork
from sb3_pushgrasp.profiles import PROFILES as PROFILE_TABLE
from sb3_pushgrasp.policies.rotation import crop_center, rotate, unrotate

PROFILES = {  # heightmap size and network of each profile; precision is what the benchmark varies
    name: (profile.heightmap_size, {k: v for k, v in profile.policy_kwargs.items() if k not in ("precision", "rotation_chunk")})
    for name, profile in PROFILE_TABLE.items()
}


def make_spaces(size: int, rotations: int) -> tuple[spaces.Dict, spaces.Discrete]:
    observation = spaces.Dict({
        "color": spaces.Box(0, 255, (3, size, size), np.uint8),
        "height": spaces.Box(0.0, 0.3, (1, size, size), np.float32),
    })
    return observation, spaces.Discrete(2 * rotations * size * size)


def random_obs(size: int, batch: int = 1) -> dict[str, torch.Tensor]:
    generator = torch.Generator().manual_seed(0)
    return {"color": torch.randint(0, 256, (batch, 3, size, size), dtype=torch.uint8, generator=generator),
            "height": torch.rand(batch, 1, size, size, generator=generator) * 0.06}


def vpg_style(net: PushGraspQNetwork, obs: dict[str, torch.Tensor]) -> torch.Tensor:
    """VPG's loop: one rotation at a time, each trunk called on its own, fp32, NCHW."""
    color, height, before = net._inputs(obs)
    height = height.expand(-1, 3, -1, -1).contiguous()  # VPG feeds the depth map as 3 channels
    maps = []
    for r in range(net.num_rotations):
        index = torch.tensor([r])
        rotated_color = rotate(color, index, net.num_rotations)
        rotated_height = rotate(height, index, net.num_rotations)
        for fcn in net.fcns:
            zoomed_color = torch.nn.functional.interpolate(rotated_color, scale_factor=fcn.input_zoom, mode="nearest")
            zoomed_height = torch.nn.functional.interpolate(rotated_height, scale_factor=fcn.input_zoom, mode="nearest")
            color_features = fcn.color_trunk.features(zoomed_color)
            height_features = fcn.height_trunk.features(zoomed_height)
            q = fcn.head(torch.cat([color_features, height_features], dim=1))
            q = torch.nn.functional.interpolate(q, size=color.shape[-2:], mode="bilinear", align_corners=False)
            maps.append(crop_center(unrotate(q, index, net.num_rotations), net.size, before))
    return torch.cat(maps, dim=1)


def bench_inference(profile: str, repeats: int, skip_vpg: bool, precisions: list[str], chunks: list[int],
                    device: str = "cpu") -> dict[str, float]:
    """Median seconds of one full Q inference (one observation, every primitive, rotation and pixel)
    for the VPG-style loop and for ours at each precision and rotations-per-call; prints a line each."""
    size, kwargs = PROFILES[profile]
    obs = {key: value.to(device) for key, value in random_obs(size).items()}
    observation, action = make_spaces(size, kwargs["num_rotations"])
    torch.manual_seed(0)
    reference = PushGraspQNetwork(observation, action, precision="fp32", channels_last=False, **kwargs).to(device).eval()
    results = {}
    with torch.inference_mode():
        if not skip_vpg:
            results["VPG-style loop, fp32"] = median_seconds(lambda: vpg_style(reference, obs), repeats, device)
        for precision in precisions:
            for chunk in chunks:
                net = PushGraspQNetwork(observation, action, precision=precision, rotation_chunk=chunk, **kwargs)
                net = net.to(device).eval()
                net.load_state_dict(reference.state_dict())
                label = f"ours {precision}, {chunk} rotations per batch, channels_last={net.channels_last}"
                results[label] = median_seconds(lambda net=net: net(obs), repeats, device)
    vpg = results.get("VPG-style loop, fp32")
    where = torch.cuda.get_device_name() if device.startswith("cuda") else f"CPU, {torch.get_num_threads()} threads"
    for label, seconds in results.items():
        speedup = f", {vpg / seconds:.2f}x VPG-style" if vpg else ""
        print(f"{profile} full inference ({size}^2, zoom {kwargs['input_zoom']}, {kwargs['num_rotations']} rotations, "
              f"{kwargs['backbone']}) on {where}: {label}: {seconds:.3f} s{speedup}", flush=True)
    return results


def model_with_buffer(algorithm: type, size: int, policy_kwargs: dict, transitions: int = 16) -> object:
    """``algorithm(PushGraspPolicy, ...)`` on spaces of ``size``, with ``transitions`` random
    transitions (seeded) in its replay buffer and a silent logger: ready for ``train``."""
    import gymnasium as gym
    from stable_baselines3.common.logger import configure

    observation, action = make_spaces(size, policy_kwargs["num_rotations"])

    class SpacesOnly(gym.Env):
        observation_space, action_space = observation, action

    from sb3_pushgrasp.policies.policy import PushGraspPolicy

    model = algorithm(PushGraspPolicy, SpacesOnly(), policy_kwargs=policy_kwargs, buffer_size=32, learning_starts=0,
                      seed=0)
    model.set_logger(configure(None, []))
    rng = np.random.default_rng(0)
    for _ in range(transitions):
        obs = {"color": rng.integers(0, 256, (1, 3, size, size), dtype=np.uint8),
               "height": rng.uniform(0, 0.06, (1, 1, size, size)).astype(np.float32)}
        model.replay_buffer.add(obs, obs, rng.integers(action.n, size=(1, 1)), np.zeros(1), np.zeros(1), [{}])
    return model


def bench_train(profile: str, repeats: int, batch_size: int) -> None:
    from stable_baselines3 import DQN

    from sb3_pushgrasp import PushGraspDQN

    size, kwargs = PROFILE_TABLE[profile].heightmap_size, PROFILE_TABLE[profile].policy_kwargs  # as users train
    models = {algorithm.__name__: model_with_buffer(algorithm, size, kwargs) for algorithm in (PushGraspDQN, DQN)}
    times = paired_times({name: partial(train_without_reuse, model, batch_size) for name, model in models.items()},
                         repeats)
    for name, seconds in times.items():
        print(f"{profile} train step, batch {batch_size}, {kwargs}: {name} {statistics.median(seconds):.3f} s "
              f"(median of {repeats})")
    ratios = sorted(plain / ours for plain, ours in zip(times["DQN"], times["PushGraspDQN"], strict=True))
    print(f"{profile} train step speed-up: {statistics.median(ratios):.2f}x (median of {repeats} back-to-back pairs; "
          f"lowest {ratios[0]:.2f}x, highest {ratios[-1]:.2f}x)")


def train_without_reuse(model: object, batch_size: int) -> None:
    """One train step; PushGraspDQN's target cache emptied first, so every next-state value is
    computed (the worst case; bench_iteration.py measures the reuse)."""
    if hasattr(model, "_next_values"):
        model._next_values.clear()
    model.train(1, batch_size)  # type: ignore[attr-defined]


def bench_replay(transitions: int = 30) -> None:
    """Bytes per transition of SB3's DictReplayBuffer (fixed: it preallocates observation and next
    observation) and of CompactReplayBuffer filled with real episodes of random pushes and grasps
    in 10-object scenes of each profile (its size depends on what it holds)."""
    from stable_baselines3.common.buffers import DictReplayBuffer

    from sb3_pushgrasp.buffers import CompactReplayBuffer
    from sb3_pushgrasp.envs import PushGraspEnv

    for name in ("paper", "fast"):
        profile = PROFILE_TABLE[name]
        size = profile.heightmap_size
        observation, action = make_spaces(size, 16)
        plain = DictReplayBuffer(100, observation, action, device="cpu")
        fixed = sum(a.nbytes for a in (*plain.observations.values(), *plain.next_observations.values(), plain.actions,
                                       plain.rewards, plain.dones, plain.timeouts))
        print(f"replay buffer at {size}^2: DictReplayBuffer {fixed / 100:,.0f} bytes per transition")
        env = PushGraspEnv(**profile.env_kwargs)
        compact = CompactReplayBuffer(transitions, env.observation_space, env.action_space, device="cpu")
        rng = np.random.default_rng(0)
        obs, _ = env.reset(seed=0)
        for _ in range(transitions):
            chosen = int(rng.integers(env.action_space.n))
            following, reward, terminated, truncated, _ = env.step(chosen)
            done = terminated or truncated
            compact.add({k: v[None] for k, v in obs.items()}, {k: v[None] for k, v in following.items()},
                        np.array([[chosen]]), np.array([reward]), np.array([done]), [{"TimeLimit.truncated": truncated}])
            obs = env.reset()[0] if done else following
        env.close()
        print(f"replay buffer at {size}^2: CompactReplayBuffer {compact.stored_bytes() / transitions:,.0f} bytes per "
              f"transition ({transitions} random actions of profile {name!r}, {compact.frames_stored} frames)")


def _pointwise_conv_flops(x_shape: tuple[int, ...], w_shape: tuple[int, ...], *args: object,
                          out_shape: tuple[int, ...] | None = None, **kwargs: object) -> int:
    from torch.utils.flop_counter import conv_flop_count

    return conv_flop_count(x_shape, w_shape, out_shape, transposed=False)


def counted_flops(function: Callable[[], object]) -> int:
    """FLOPs of one call (torch's FlopCounterMode: convolutions and matrix products, a multiply-add
    2; oneDNN's fused convolution + ReLU of the inference copies counted as a convolution)."""
    from torch.utils.flop_counter import FlopCounterMode

    mapping = {}
    if hasattr(torch.ops.mkldnn, "_convolution_pointwise"):
        mapping[torch.ops.mkldnn._convolution_pointwise] = _pointwise_conv_flops
    with FlopCounterMode(display=False, custom_mapping=mapping) as counter:
        function()
    return int(counter.get_total_flops())


def bench_flops(profile: str, repeats: int, batch_size: int, peak_gflops: float | None) -> None:
    """FLOPs and achieved GFLOP/s of one full Q inference and one train step (PushGraspDQN, target
    cache empty: every next state's value computed) at the profile, in fp32."""
    from sb3_pushgrasp import PushGraspDQN

    size = PROFILE_TABLE[profile].heightmap_size
    model = model_with_buffer(PushGraspDQN, size, {**PROFILE_TABLE[profile].policy_kwargs, "precision": "fp32"})
    net, obs = model.q_net.eval(), random_obs(size)

    def inference() -> object:
        with torch.inference_mode():
            return net(obs)

    model.policy.set_training_mode(True)
    batch = model._sample(batch_size)
    targets = model._targets(batch)
    parts = {"full inference (1 observation)": inference,
             f"train step (batch {batch_size}, {batch_size} next-state values computed)":
                 partial(train_without_reuse, model, batch_size),
             f"gradient step alone (batch {batch_size}: next_values='acted' adds one full inference an action)":
                 partial(model._gradient_step, batch, targets)}
    for label, function in parts.items():
        flops = counted_flops(function)
        seconds = median_seconds(function, repeats)
        achieved = flops / seconds / 1e9
        share = f", {100 * achieved / peak_gflops:.1f} % of the {peak_gflops:g} GFLOP/s fp32 peak" if peak_gflops else ""
        print(f"{profile} {label}, fp32, {torch.get_num_threads()} threads: {flops / 1e9:.2f} GFLOP in {seconds:.3f} s "
              f"(median of {repeats}) = {achieved:.1f} GFLOP/s{share}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["inference", "train", "replay", "flops"])
    parser.add_argument("--profile", choices=list(PROFILES), default="fast")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--batch-size", type=int, default=4)
    parser.add_argument("--skip-vpg", action="store_true", help="skip the slow VPG-style baseline")
    parser.add_argument("--precision", nargs="+", choices=["fp32", "bf16"], default=["fp32", "bf16"],
                        help="inference: precisions of ours to time (default: both)")
    parser.add_argument("--chunks", nargs="+", type=int, default=[1, 4],
                        help="inference: rotations per trunk call to time (default: 1 4)")
    parser.add_argument("--device", default="cpu", help="inference: torch device (default: cpu)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--transitions", type=int, default=30, help="replay: real transitions stored per profile")
    parser.add_argument("--peak-gflops", type=float, help="flops: this CPU's fp32 peak, GFLOP/s")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.what == "inference":
        bench_inference(args.profile, args.repeats, args.skip_vpg, args.precision, args.chunks, args.device)
    elif args.what == "train":
        bench_train(args.profile, args.repeats, args.batch_size)
    elif args.what == "flops":
        bench_flops(args.profile, args.repeats, args.batch_size, args.peak_gflops)
    else:
        bench_replay(args.transitions)


if __name__ == "__main__":
    main()
