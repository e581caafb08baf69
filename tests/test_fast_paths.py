"""The speed paths compute what the plain computation does: the zoom folded into the first
convolution, one-channel heights, and the batch-norm-folded inference copies."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3.common.utils import polyak_update
from torch import nn

from sb3_pushgrasp.policies.accelerations import can_fold_zoom, upsample_bilinear, zoomed_conv2d
from sb3_pushgrasp.policies.backbones import make_trunk
from sb3_pushgrasp.policies.inference import fold_batch_norms
from sb3_pushgrasp.policies.q_network import PushGraspQNetwork

SIZE = 32


def _randomize_norms(module: nn.Module) -> None:
    """Batch-norm statistics and affine parameters away from their identity defaults."""
    for norm in module.modules():
        if isinstance(norm, nn.BatchNorm2d):
            norm.running_mean.normal_(0.0, 0.5)
            norm.running_var.uniform_(0.5, 2.0)
            norm.weight.data.normal_(1.0, 0.2)
            norm.bias.data.normal_(0.0, 0.2)


@pytest.mark.parametrize("backbone", ["small", "resnet18", "densenet121"])
@pytest.mark.parametrize("channels", [3, 1])
def test_trunk_zoom_fold_equals_upsampling(backbone: str, channels: int) -> None:
    torch.manual_seed(0)
    trunk = make_trunk(backbone).double().eval()
    images = torch.randn(2, channels, 40, 40, dtype=torch.float64)
    zoomed = F.interpolate(images.expand(-1, 3, -1, -1), scale_factor=2, mode="nearest")
    assert can_fold_zoom(trunk.features[0], 2)
    torch.testing.assert_close(trunk(images, 2), trunk.features(zoomed), rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize(("kernel", "stride", "padding", "zoom"), [(3, 2, 1, 2), (7, 2, 3, 2), (5, 3, 2, 3), (4, 2, 1, 2)])
def test_zoomed_conv2d_matches_and_backpropagates(kernel: int, stride: int, padding: int, zoom: int) -> None:
    torch.manual_seed(1)
    conv = nn.Conv2d(3, 5, kernel, stride=stride, padding=padding).double()
    assert can_fold_zoom(conv, zoom)
    images = torch.randn(2, 3, 9, 11, dtype=torch.float64)
    folded = zoomed_conv2d(images, conv, zoom)
    folded.square().sum().backward()
    folded_grad = conv.weight.grad.clone()
    conv.weight.grad = None
    reference = conv(F.interpolate(images, scale_factor=zoom, mode="nearest"))
    reference.square().sum().backward()
    torch.testing.assert_close(folded, reference, rtol=1e-10, atol=1e-10)
    torch.testing.assert_close(folded_grad, conv.weight.grad, rtol=1e-10, atol=1e-10)


def test_zoom_fold_is_refused_where_it_would_be_wrong() -> None:
    assert not can_fold_zoom(nn.Conv2d(3, 4, 3, stride=1, padding=1), 2)  # stride differs from the zoom
    assert not can_fold_zoom(nn.Conv2d(3, 4, 3, stride=2, padding=1, dilation=2), 2)
    assert not can_fold_zoom(nn.Conv2d(3, 4, 3, stride=2, padding=0), 2)  # output would not be H x W
    trunk = make_trunk("small").eval()  # a trunk whose first layer cannot fold still zooms correctly
    trunk.features[0] = nn.Conv2d(3, 16, 3, stride=1, padding=1, bias=False)
    images = torch.randn(1, 1, 16, 16)
    expected = trunk.features(F.interpolate(images.expand(-1, 3, -1, -1), scale_factor=2, mode="nearest"))
    torch.testing.assert_close(trunk(images, 2), expected)


@pytest.mark.parametrize(("shape", "size"), [((16, 1, 40, 40), 160), ((2, 3, 7, 5), 33)])
def test_bf16_upsampling_in_fp32_is_bit_identical(shape: tuple[int, ...], size: int) -> None:
    """Inference upsamples bf16 maps in fp32 and rounds once: the same bits as the bf16 kernel."""
    torch.manual_seed(0)
    maps = (torch.randn(shape) * 5).bfloat16()
    with torch.no_grad():
        fast = upsample_bilinear(maps, size)
    assert fast.dtype == torch.bfloat16 and fast.shape == (*shape[:2], size, size)
    assert torch.equal(fast, F.interpolate(maps, size=(size, size), mode="bilinear", align_corners=False))

@pytest.mark.parametrize(("backbone", "folds"), [("resnet18", 1 + 2), ("densenet121", 1 + 58)])
def test_fold_batch_norms_keeps_the_function(backbone: str, folds: int) -> None:
    torch.manual_seed(2)
    trunk = make_trunk(backbone).double()
    _randomize_norms(trunk)
    trunk.eval()
    images = torch.randn(2, 3, 32, 32, dtype=torch.float64)
    expected = trunk.features(images)
    norms = sum(isinstance(m, nn.BatchNorm2d) for m in trunk.modules())
    folded = fold_batch_norms(trunk.features)
    # resnet18: conv1 + bn1 and layer2/3's downsample pairs; densenet121: conv0 + norm0 and every
    # dense layer's bottleneck conv1 + norm2.
    assert norms - sum(isinstance(m, nn.BatchNorm2d) for m in folded.modules()) == folds
    torch.testing.assert_close(folded(images), expected, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize(("backbone", "dtype", "fused"), [
    ("small", torch.bfloat16, 2 * 3 + 1), ("small", torch.float32, 2 * 3 + 1), ("densenet121", torch.bfloat16, 2 * 59 + 1)])
def test_conv_relu_fusion_gives_the_same_numbers(backbone: str, dtype: torch.dtype, fused: int) -> None:
    """Each ReLU after a (folded) convolution runs inside it, in both trunks (their first
    convolution under the zoom fold too) and the head's second convolution: bit-identical maps."""
    from sb3_pushgrasp.policies.fcn import PrimitiveFCN
    from sb3_pushgrasp.policies.accelerations import ConvReLU, fuse_conv_relus

    torch.manual_seed(5)
    fcn = PrimitiveFCN(backbone, False, 2)
    _randomize_norms(fcn)
    folded = fold_batch_norms(fcn.eval()).to(dtype=dtype, memory_format=torch.channels_last)
    size = 64
    color = torch.randn(2, 3, size, size).to(dtype).contiguous(memory_format=torch.channels_last)
    height = torch.randn(2, 1, size, size).to(dtype).contiguous(memory_format=torch.channels_last)
    with torch.no_grad():
        expected = folded(color, height)
        fuse_conv_relus(folded)
        assert sum(isinstance(m, ConvReLU) for m in folded.modules()) == fused
        assert torch.equal(folded(color, height), expected)


@pytest.mark.parametrize("signs", ["positive", "mixed"])
def test_densenet_inference_copy_keeps_the_function(signs: str) -> None:
    """The DenseNet copy moves each norm -> ReLU -> 1x1 conv's norm into the convolution (a clamp
    is left), writes dense blocks into one buffer and fuses ReLUs: the same maps up to fp32
    rounding, with norms of positive scale (the fast maximum) and of mixed, zero and negative scale."""
    from sb3_pushgrasp.policies.fcn import PrimitiveFCN
    from sb3_pushgrasp.policies.accelerations import ChannelClamp, OneDNNPooling
    from sb3_pushgrasp.policies.inference import InferenceCopy

    torch.manual_seed(6)
    fcn = PrimitiveFCN("densenet121", False, 2)
    _randomize_norms(fcn)
    if signs == "mixed":
        for norm in fcn.modules():
            if isinstance(norm, nn.BatchNorm2d):
                norm.weight.data[::7] *= -1.0
                norm.weight.data[3::11] = 0.0
    fcn.eval()
    color, height = torch.randn(2, 3, 64, 64), torch.randn(2, 1, 64, 64)
    with torch.no_grad():
        expected = fcn(color, height)
        copy = InferenceCopy(torch.float32, channels_last=False).get(fcn)
        clamps = [m for m in copy.modules() if isinstance(m, ChannelClamp)]
        assert len(clamps) == 2 * (58 + 3) + 1  # per trunk 58 dense layers and 3 transitions; the head
        assert all(c.lower_only for c in clamps) == (signs == "positive")
        poolings = [m for m in copy.modules() if isinstance(m, OneDNNPooling)]
        assert len(poolings) == (2 * (1 + 3) if torch.backends.mkldnn.is_available() else 0)  # stem, transitions
        torch.testing.assert_close(copy(color, height), expected, rtol=1e-4, atol=1e-5 * expected.abs().max().item())


@pytest.mark.parametrize("channels_last", [False, True])
def test_preallocated_dense_block_keeps_the_function(channels_last: bool) -> None:
    """In place of torchvision's dense block, the same layers writing into one buffer. Not bit for
    bit: a norm reading a strided view of the buffer rounds differently from one reading a
    concatenated copy (about 1e-6 relative here)."""
    from torchvision.models import densenet121

    from sb3_pushgrasp.policies.accelerations import PreallocatedDenseBlock, preallocate_dense_blocks

    torch.manual_seed(2)
    features = densenet121(weights=None).features[:6].eval()  # stem, dense block 1, transition 1
    _randomize_norms(features)
    fast = __import__("copy").deepcopy(features)
    memory_format = torch.channels_last if channels_last else torch.contiguous_format
    preallocate_dense_blocks(fast, memory_format)
    assert isinstance(fast.denseblock1, PreallocatedDenseBlock)
    assert fast.state_dict().keys() == features.state_dict().keys()
    images = torch.randn(2, 3, 64, 64).contiguous(memory_format=memory_format)
    with torch.no_grad():
        torch.testing.assert_close(fast(images), features(images), rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("pool", [nn.MaxPool2d(3, 2, 1), nn.MaxPool2d(3, 2, 1, ceil_mode=True), nn.AvgPool2d(2, 2),
                                  nn.AvgPool2d(3, 2, 1), nn.AvgPool2d(3, 2, 1, count_include_pad=False)],
                         ids=str)
def test_onednn_pooling_gives_the_same_numbers(pool: nn.Module) -> None:
    """fp32 NCHW poolings of an inference copy run on oneDNN: bit for bit PyTorch's, on odd sizes
    too; with gradients, or channels-last, the pooling itself runs."""
    from sb3_pushgrasp.policies.accelerations import OneDNNPooling

    torch.manual_seed(0)
    images = torch.randn(2, 8, 33, 31)
    wrapped = OneDNNPooling(pool)
    with torch.no_grad():
        assert torch.equal(wrapped(images), pool(images))
        channels_last = images.contiguous(memory_format=torch.channels_last)
        assert torch.equal(wrapped(channels_last), pool(channels_last))
    leaf = images.clone().requires_grad_(True)
    wrapped(leaf).sum().backward()  # the plain pooling, which has a backward
    assert leaf.grad is not None and leaf.grad.shape == images.shape


def _network(precision: str) -> tuple[PushGraspQNetwork, dict[str, torch.Tensor]]:
    torch.manual_seed(3)
    observation = spaces.Dict({"color": spaces.Box(0, 255, (3, SIZE, SIZE), np.uint8),
                               "height": spaces.Box(0.0, 0.3, (1, SIZE, SIZE), np.float32)})
    net = PushGraspQNetwork(observation, spaces.Discrete(2 * 4 * SIZE * SIZE), num_rotations=4, backbone="small",
                            precision=precision)
    _randomize_norms(net)
    net.eval()
    obs = {"color": torch.randint(0, 256, (2, 3, SIZE, SIZE), dtype=torch.uint8),
           "height": torch.rand(2, 1, SIZE, SIZE) * 0.08}
    return net, obs


@pytest.mark.parametrize(("precision", "tolerance"), [("fp32", 1e-5), ("bf16", 0.03)])
def test_inference_copy_agrees_with_the_autocast_path(precision: str, tolerance: float) -> None:
    net, obs = _network(precision)
    with torch.no_grad():
        fast = net(obs)
    with torch.enable_grad():  # gradients on: the plain autocast path
        plain = net(obs).detach()
    assert fast.shape == plain.shape == (2, 2 * 4 * SIZE * SIZE)
    assert (fast - plain).abs().max() <= tolerance * plain.abs().max()


def test_inference_copy_follows_every_weight_change() -> None:
    net, obs = _network("fp32")
    target, _ = _network("fp32")
    target.load_state_dict(net.state_dict())
    with torch.no_grad():
        before = net(obs)
        net(obs)
    assert [cache.builds for cache in net._inference_copies] == [1, 1]  # unchanged weights: reused
    assert not any("inference" in key for key in net.state_dict())
    with torch.no_grad():
        net.fcns[1].head[2].weight.mul_(1.5)  # an optimizer-like in-place step on one primitive
        changed = net(obs)
    assert [cache.builds for cache in net._inference_copies] == [1, 2]
    assert not torch.equal(changed, before)
    with torch.enable_grad():
        torch.testing.assert_close(changed, net(obs).detach(), rtol=1e-5, atol=1e-5)
    with torch.no_grad():
        target(obs)
        polyak_update(net.parameters(), target.parameters(), 1.0)  # SB3's target update, through .data
        torch.testing.assert_close(target(obs), net(obs), rtol=0, atol=0)


def test_inference_copy_on_notice_sees_version_counted_writes_and_notices_only() -> None:
    """The target network's copies compare a few integers, not every weight: an in-place step
    (optimiser, load_state_dict) is seen; a write through ``.data`` (SB3's polyak_update) only once
    reported by ``weights_changed()`` -- and then the copy is exactly a fresh one's numbers."""
    net, obs = _network("fp32")
    target, _ = _network("fp32")
    target.refresh_inference_on_notice()
    with torch.no_grad():
        target(obs)
        target.load_state_dict(net.state_dict())  # copy_ under no_grad: version counters move
        torch.testing.assert_close(target(obs), net(obs), rtol=0, atol=0)
        net.fcns[0].head[2].weight.mul_(1.5)
        polyak_update(net.parameters(), target.parameters(), 1.0)  # through .data: unseen ...
        stale = target(obs)
        assert [cache.builds for cache in target._inference_copies] == [2, 2]
        assert not torch.equal(stale, net(obs))
        target.weights_changed()  # ... until reported
        torch.testing.assert_close(target(obs), net(obs), rtol=0, atol=0)
    assert [cache.builds for cache in target._inference_copies] == [3, 3]


def test_pushgrasp_dqn_target_copies_follow_every_target_update() -> None:
    """After training through several target updates, the target's inference copies compute what
    its plain (autocast, gradients on) forward computes, and the next-value cache was cleared once
    per update."""
    from fake_env import BlockGraspEnv
    from stable_baselines3.common.logger import configure

    from sb3_pushgrasp import PushGraspDQN

    model = PushGraspDQN("PushGraspPolicy", BlockGraspEnv(size=16), seed=0, learning_starts=0, batch_size=4,
                         target_update_interval=5, policy_kwargs=dict(num_rotations=4, backbone="small", precision="fp32"))
    model.set_logger(configure(None, []))
    model.learn(17)
    assert model._target_updates == 17 // 5  # at steps 5, 10 and 15
    obs = model.replay_buffer.sample(2).next_observations
    with torch.no_grad():
        fast = model.q_net_target(obs)
    with torch.enable_grad():
        plain = model.q_net_target(obs).detach()
    torch.testing.assert_close(fast, plain, rtol=1e-5, atol=1e-5)
    online_q = model.q_net(obs).detach()
    assert not torch.equal(online_q, plain)  # trained since the last update: the check can fail


@pytest.mark.parametrize("backbone", ["small", "densenet121"])
def test_refreshed_inference_copy_equals_a_new_one(backbone: str) -> None:
    """The copy is built once and then refreshed in place: after a weight change it holds exactly
    what a copy built from scratch holds, in the same memory format."""
    from sb3_pushgrasp.policies.fcn import PrimitiveFCN
    from sb3_pushgrasp.policies.inference import InferenceCopy

    torch.manual_seed(4)
    fcn = PrimitiveFCN(backbone, False, 2)
    _randomize_norms(fcn)
    cache = InferenceCopy(torch.bfloat16, channels_last=True)
    first = cache.get(fcn)
    with torch.no_grad():
        for parameter in fcn.parameters():
            parameter.mul_(1.1).add_(0.01)
        _randomize_norms(fcn)
    refreshed = cache.get(fcn)
    assert refreshed is first and cache.builds == 2
    fresh = InferenceCopy(torch.bfloat16, channels_last=True).get(fcn).state_dict()
    assert refreshed.state_dict().keys() == fresh.keys()
    for name, tensor in refreshed.state_dict().items():
        assert torch.equal(tensor, fresh[name]) and tensor.stride() == fresh[name].stride(), name


def _learn_on_tiny_pushgrasp(vec_env: str, overlap: bool | str,
                             **options: object) -> tuple[list[int], list[torch.Tensor], object]:
    """16 steps of PushGraspDQN (with ``options``) on a tiny real PushGrasp-v0, in a DummyVecEnv or a SubprocVecEnv."""
    import gymnasium as gym
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from sb3_pushgrasp import PushGraspDQN

    def make() -> gym.Env:
        import sb3_pushgrasp  # noqa: F401  (registers the ids in a fresh worker)

        return gym.make("PushGrasp-v0", heightmap_size=32, num_rotations=4, camera_image_size=(160, 120),
                        num_objects=3, max_steps=6)

    env = DummyVecEnv([make]) if vec_env == "dummy" else SubprocVecEnv([make], start_method="fork")
    actions: list[int] = []

    class Record(BaseCallback):
        def _on_step(self) -> bool:
            actions.append(int(self.locals["actions"][0]))
            return True

    model = PushGraspDQN("PushGraspPolicy", env, seed=0, learning_starts=4, batch_size=3, buffer_size=50,
                         target_update_interval=5, overlap_env_step=overlap, **options,
                         policy_kwargs=dict(num_rotations=4, backbone="small", precision="fp32"))
    model.learn(16, callback=Record())
    env.close()
    return actions, [p.detach().clone() for p in model.policy.parameters()], model


def test_overlapping_the_env_step_learns_exactly_the_same() -> None:
    """Prefetching the next batch's targets while the env steps (in another process, or in this
    one when forced) draws the same batches and computes the same values: the same actions and
    the same weights as the plain order, step for step. On one torch thread, bit for bit (the
    prefetch runs on one thread fewer, so with several the values may differ in the last bit)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        _compare_overlapped_runs()
    finally:
        torch.set_num_threads(threads)


def _compare_overlapped_runs() -> None:
    actions, weights, plain = _learn_on_tiny_pushgrasp("dummy", False)
    assert plain.target_values_prefetched == 0 and plain.target_values_computed > 0
    surprising = _learn_on_tiny_pushgrasp("dummy", False, surprise_replay=True)  # row 1 replaced after the prefetch
    assert surprising[0] != actions  # the option changes what is learnt ...
    overlapped_surprising = _learn_on_tiny_pushgrasp("dummy", True, surprise_replay=True)
    assert overlapped_surprising[0] == surprising[0]  # ... and the overlap still does not
    assert all(torch.equal(a, b) for a, b in zip(overlapped_surprising[1], surprising[1], strict=True))
    for vec_env, overlap in (("dummy", True), ("subprocess", "auto")):
        overlapped_actions, overlapped_weights, model = _learn_on_tiny_pushgrasp(vec_env, overlap)
        assert overlapped_actions == actions, vec_env
        assert all(torch.equal(a, b) for a, b in zip(overlapped_weights, weights, strict=True)), vec_env
        assert model.target_values_prefetched > 0, vec_env
        assert (model.target_values_computed, model.target_values_reused) == (
            plain.target_values_computed, plain.target_values_reused), vec_env
