"""The accelerations of the Q-network, in one place: each computes what the plain module computes,
faster here, and is applied where that computation runs (docs/design.md §7a). Tests pin each:

- :func:`zoomed_conv2d`: a trunk's first convolution on the zoomed input without building it
  (training and inference; equal up to floating-point rounding);
- :func:`upsample_bilinear`: bf16 maps upsampled in fp32, rounded once (bit-identical);
- :func:`conv2d_relu` / :class:`ConvReLU`: oneDNN's convolution with the ReLU inside (bit-identical);
- :class:`ChannelClamp`: what is left of norm -> ReLU once folded into the next 1x1 convolution;
- :class:`PreallocatedDenseBlock`: dense blocks without repeated concatenation (equal up to rounding:
  a norm reading a strided view rounds differently, about 1e-6 relative);
- :class:`OneDNNPooling`: NCHW fp32 poolings on oneDNN (bit-identical).

The last four are used only by inference copies (:mod:`sb3_pushgrasp.policies.inference`), which
also fold batch norms into convolutions.
"""

from __future__ import annotations

import math
from functools import cache

import torch
import torch.nn.functional as F
from torch import nn

__all__ = ["ChannelClamp", "ConvReLU", "OneDNNPooling", "PreallocatedDenseBlock", "can_fold_zoom", "conv2d_relu",
           "fuse_conv_relus", "is_dense_layer", "pool_on_onednn", "preallocate_dense_blocks", "upsample_bilinear",
           "zoomed_conv2d"]


# -- the first convolution of a trunk on a zoomed input -----------------------------------------
def can_fold_zoom(conv: nn.Conv2d, zoom: int) -> bool:
    """Whether :func:`zoomed_conv2d` computes ``conv`` on a ``zoom`` x nearest-upsampled input."""
    if conv.groups != 1 or conv.dilation != (1, 1) or conv.padding_mode != "zeros" or isinstance(conv.padding, str):
        return False
    return all(stride == zoom and -zoom <= 2 * pad - kernel <= -1
               for stride, pad, kernel in zip(conv.stride, conv.padding, conv.kernel_size, strict=True))


def _fold_matrix(kernel: int, pad: int, zoom: int, like: torch.Tensor) -> tuple[torch.Tensor, int]:
    """``(K', kernel)`` 0/1 matrix summing the taps that read the same original pixel; and the
    offset of its first row. Tap t of output i reads zoomed pixel ``zoom i - pad + t``, which is
    original pixel ``i + floor((t - pad) / zoom)``."""
    offsets = [(t - pad) // zoom for t in range(kernel)]
    low = offsets[0]
    matrix = like.new_zeros((offsets[-1] - low + 1, kernel))
    for tap, offset in enumerate(offsets):
        matrix[offset - low, tap] = 1.0
    return matrix, low


def zoomed_conv2d(images: torch.Tensor, conv: nn.Conv2d, zoom: int) -> torch.Tensor:
    """``conv(nearest_upsample(images, zoom))`` without the upsampling, for a convolution whose
    stride equals ``zoom`` (:func:`can_fold_zoom`): the taps that read one original pixel are summed
    into a smaller stride-1 kernel. ``images`` ``(B, C, H, W)``, or ``(B, 1, H, W)`` for one channel
    replicated to C (its kernel is summed over the input channels). Returns ``(B, out, H, W)``.
    Equal to the upsampled computation up to floating-point rounding."""
    weight = conv.weight.to(torch.promote_types(conv.weight.dtype, torch.float32))  # bf16 weights fold in fp32
    if images.shape[1] == 1 and weight.shape[1] != 1:
        weight = weight.sum(dim=1, keepdim=True)
    rows, top = _fold_matrix(conv.kernel_size[0], conv.padding[0], zoom, weight)
    cols, left = _fold_matrix(conv.kernel_size[1], conv.padding[1], zoom, weight)
    folded = torch.einsum("at,oitu,bu->oiab", rows, weight, cols).to(conv.weight.dtype)
    if conv.weight.is_contiguous(memory_format=torch.channels_last):
        # Channels-last strides, so the output is channels-last too. With one input channel
        # .contiguous(memory_format=...) keeps the (equally valid) NCHW strides, so set them.
        _, in_channels, height, width = folded.shape
        strides = (height * width * in_channels, 1, width * in_channels, in_channels)
        folded = torch.empty_strided(folded.shape, strides, dtype=folded.dtype, device=folded.device).copy_(folded)
    # Stride 1, zero padding -top/-left before and the rest after, so the output keeps H x W.
    padded = F.pad(images, (-left, cols.shape[0] - 1 + left, -top, rows.shape[0] - 1 + top))
    if isinstance(conv, ConvReLU):  # an inference copy's first convolution, its ReLU inside
        return conv2d_relu(padded, folded, conv.bias, (1, 1), (0, 0), (1, 1), 1)
    return F.conv2d(padded, folded, conv.bias)


# -- bf16 upsampling ----------------------------------------------------------------------------
def upsample_bilinear(maps: torch.Tensor, size: int) -> torch.Tensor:
    """Bilinear upsampling of ``(N, C, h, w)`` maps to ``(N, C, size, size)``. A bf16 CPU batch
    without gradients is upsampled in fp32 and rounded once: bit-identical to the bf16 kernel,
    which computes in fp32 too (a test pins this), and about 1.5x faster here."""
    if maps.dtype == torch.bfloat16 and maps.device.type == "cpu" and not torch.is_grad_enabled():
        return F.interpolate(maps.float(), size=(size, size), mode="bilinear", align_corners=False).to(maps.dtype)
    return F.interpolate(maps, size=(size, size), mode="bilinear", align_corners=False)


# -- convolution + ReLU in one pass ------------------------------------------------------------
def _fused_kernel_available() -> bool:
    """Whether this torch has oneDNN's convolution with a fused ReLU (the kernel torch.compile
    emits on CPU); without it :func:`conv2d_relu` runs the convolution, then the ReLU."""
    try:
        return torch.backends.mkldnn.is_available() and hasattr(torch.ops.mkldnn, "_convolution_pointwise")
    except (AttributeError, RuntimeError):
        return False


_FUSED_KERNEL = _fused_kernel_available()


@cache
def _fused_kernel_runs(dtype: torch.dtype) -> bool:
    """Whether the fused kernel runs in ``dtype`` on this CPU: oneDNN's bf16 path needs AVX-512
    (BW, VL, DQ) or AVX-NE-CONVERT and raises without them. Probed once on a tiny input."""
    if not _FUSED_KERNEL:
        return False
    try:
        probe = torch.ones(1, 1, 3, 3, dtype=dtype)
        torch.ops.mkldnn._convolution_pointwise(probe, torch.ones(1, 1, 1, 1, dtype=dtype), None, [0, 0], [1, 1],
                                                [1, 1], 1, "relu", [], "")
    except RuntimeError:
        return False
    return True


def conv2d_relu(images: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None, stride: tuple[int, ...],
                padding: tuple[int, ...], dilation: tuple[int, ...], groups: int) -> torch.Tensor:
    """``relu(conv2d(images, weight, bias, ...))`` with zero padding, in one pass over the output
    where oneDNN can (CPU, fp32 or bf16, no gradient): the same numbers either way (the ReLU of the
    rounded output equals the rounded ReLU), one write of the maps fewer."""
    if (images.device.type == "cpu" and images.dtype in (torch.float32, torch.bfloat16) and not torch.is_grad_enabled()
            and _fused_kernel_runs(images.dtype)):
        return torch.ops.mkldnn._convolution_pointwise(images, weight, bias, list(padding), list(stride),
                                                       list(dilation), groups, "relu", [], "")
    return torch.relu_(F.conv2d(images, weight, bias, stride, padding, dilation, groups))


class ConvReLU(nn.Conv2d):
    """A ``Conv2d`` (zero padding, integer padding) whose output goes through a ReLU, computed by
    :func:`conv2d_relu`. Built from a convolution by :func:`fuse_conv_relus`."""

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return conv2d_relu(images, self.weight, self.bias, self.stride, self.padding, self.dilation, self.groups)

    @classmethod
    def of(cls, conv: nn.Conv2d) -> ConvReLU:
        """The same convolution, sharing ``conv``'s parameters, with the ReLU inside."""
        fused = cls.__new__(cls)
        fused.__dict__.update(conv.__dict__)
        return fused


def _fusable(conv: nn.Module) -> bool:
    return (type(conv) is nn.Conv2d and conv.padding_mode == "zeros" and not isinstance(conv.padding, str))


def fuse_conv_relus(module: nn.Module) -> nn.Module:
    """In place, for an inference copy whose norms are folded (:func:`fold_batch_norms`): in every
    ``nn.Sequential``, each ``Conv2d`` followed by a ``ReLU`` (with only ``Identity`` modules
    between) becomes a :class:`ConvReLU` and the ReLU an ``Identity``; likewise a DenseNet layer's
    folded bottleneck ``conv1 -> (norm2) -> relu2``. Returns ``module``."""
    for child in module.children():
        fuse_conv_relus(child)
    if is_dense_layer(module) and isinstance(module.norm2, nn.Identity) and _fusable(module.conv1):
        module.conv1, module.relu2 = ConvReLU.of(module.conv1), nn.Identity()
    if isinstance(module, nn.Sequential):
        names = list(module._modules)
        for index, name in enumerate(names):
            if not _fusable(module._modules[name]):
                continue
            following = index + 1
            while following < len(names) and isinstance(module._modules[names[following]], nn.Identity):
                following += 1
            if following < len(names) and isinstance(module._modules[names[following]], nn.ReLU):
                module._modules[name] = ConvReLU.of(module._modules[name])
                module._modules[names[following]] = nn.Identity()
    return module


# -- what inference copies put in place of modules ----------------------------------------------
class ChannelClamp(nn.Module):
    """``clamp(x, low_c, high_c)`` per channel c of ``(N, C, H, W)``: what is left of ``norm -> ReLU``
    once the norm's scale and shift are moved into the 1x1 convolution after them (one pass over
    the maps instead of two). ``relu(s x + t) = s clamp(x) + t`` with ``clamp`` = ``max(x, -t/s)``
    where s > 0 and ``min(x, -t/s)`` where s < 0. Where no scale is negative (every ``high`` is
    infinite) it runs as ``maximum(x, low)``, which is about twice as fast on this CPU."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.register_buffer("low", torch.full((channels,), -math.inf))
        self.register_buffer("high", torch.full((channels,), math.inf))
        self.lower_only = True  # set by set_bounds

    def set_bounds(self, low: torch.Tensor, high: torch.Tensor) -> None:
        """Write the bounds ``(C,)`` (converted to the buffers' dtype)."""
        self.low.copy_(low)
        self.high.copy_(high)
        self.lower_only = bool(torch.isinf(self.high).all() and (self.high > 0).all())

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        if self.lower_only:
            return torch.maximum(images, self.low.view(1, -1, 1, 1))
        return torch.clamp(images, self.low.view(1, -1, 1, 1), self.high.view(1, -1, 1, 1))


class PreallocatedDenseBlock(nn.ModuleDict):
    """A torchvision dense block's layers (the same modules, the same state-dict keys) that write
    every layer's new features into one buffer of the block's output instead of concatenating all
    earlier ones for every layer, without the repeated copies: the same function up to rounding
    (a norm reading a strided view of the buffer rounds differently; a test compares).
    Eval mode without dropout only; inference copies put it in place of ``_DenseBlock``."""

    def __init__(self, block: nn.ModuleDict, buffer_format: torch.memory_format = torch.contiguous_format) -> None:
        super().__init__(block.items())
        self.buffer_format = buffer_format

    def forward(self, init_features: torch.Tensor) -> torch.Tensor:
        layers = list(self.values())
        batch, channels, height, width = init_features.shape
        total = channels + sum(layer.conv2.out_channels for layer in layers)
        features = torch.empty((batch, total, height, width), dtype=init_features.dtype, device=init_features.device,
                               memory_format=self.buffer_format)
        features[:, :channels] = init_features
        for layer in layers:
            bottleneck = layer.conv1(layer.relu1(layer.norm1(features[:, :channels])))
            new = layer.conv2(layer.relu2(layer.norm2(bottleneck)))
            features[:, channels:channels + new.shape[1]] = new
            channels += new.shape[1]
        return features


class OneDNNPooling(nn.Module):
    """A ``MaxPool2d`` or ``AvgPool2d`` that runs on oneDNN for contiguous (NCHW) fp32 CPU maps
    without gradients: the same numbers (a test compares), 3x to 7x faster here than PyTorch's NCHW
    kernels (DenseNet's stem and transitions). Other inputs (channels-last, where PyTorch's own
    kernels are the faster, bf16, CUDA) go through the pooling itself."""

    def __init__(self, pool: nn.MaxPool2d | nn.AvgPool2d) -> None:
        super().__init__()
        self.pool = pool

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        if (images.device.type == "cpu" and images.dtype == torch.float32 and images.is_contiguous()
                and not torch.is_grad_enabled()):
            return self.pool(images.to_mkldnn()).to_dense()
        return self.pool(images)


def _onednn_poolable(module: nn.Module) -> bool:
    """Poolings whose oneDNN result equals PyTorch's (an average with ``ceil_mode`` does not)."""
    if type(module) is nn.MaxPool2d:
        return not module.return_indices and module.dilation in (1, (1, 1))
    return type(module) is nn.AvgPool2d and module.divisor_override is None and not module.ceil_mode


def pool_on_onednn(module: nn.Module) -> None:
    """In place: every pooling of ``module`` that oneDNN computes becomes a :class:`OneDNNPooling`."""
    if not torch.backends.mkldnn.is_available():
        return
    paths = [name for name, child in module.named_modules() if name and _onednn_poolable(child)]
    for path in paths:
        module.set_submodule(path, OneDNNPooling(module.get_submodule(path)))


def preallocate_dense_blocks(module: nn.Module, memory_format: torch.memory_format) -> None:
    """In place: every torchvision ``_DenseBlock`` of ``module`` (in eval mode, no dropout) becomes
    a :class:`PreallocatedDenseBlock` writing into a buffer of ``memory_format``."""
    from torchvision.models.densenet import _DenseBlock

    paths = [name for name, block in module.named_modules()
             if type(block) is _DenseBlock and all(layer.drop_rate == 0 for layer in block.values())]
    for path in paths:
        module.set_submodule(path, PreallocatedDenseBlock(module.get_submodule(path), memory_format))


def is_dense_layer(module: nn.Module) -> bool:
    from torchvision.models.densenet import _DenseLayer

    return isinstance(module, _DenseLayer)
