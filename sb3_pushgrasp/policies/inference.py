"""Inference copies of a network: batch norm folded into the convolution before it, each ReLU that
follows a convolution computed inside it, weights in the working precision, brought up to date
whenever the network's weights change.

In evaluation mode a ``Conv2d`` followed by a ``BatchNorm2d`` is one affine map, so the folded
copy computes the same function with fewer passes over the feature maps; holding its weights in
bf16 also spares autocast's per-call casts. Results agree with the autocast path to the working
precision (the tests compare both).
"""

from __future__ import annotations

import copy
from itertools import pairwise

import torch
import torch.nn.functional as F
from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_eval, fuse_conv_bn_weights

__all__ = ["ConvReLU", "InferenceCopy", "conv2d_relu", "fold_batch_norms", "fold_plan", "fuse_conv_relus"]


def _fused_kernel_available() -> bool:
    """Whether this torch has oneDNN's convolution with a fused ReLU (the kernel torch.compile
    emits on CPU); without it :func:`conv2d_relu` runs the convolution, then the ReLU."""
    try:
        return torch.backends.mkldnn.is_available() and hasattr(torch.ops.mkldnn, "_convolution_pointwise")
    except (AttributeError, RuntimeError):
        return False


_FUSED_KERNEL = _fused_kernel_available()


def conv2d_relu(images: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None, stride: tuple[int, ...],
                padding: tuple[int, ...], dilation: tuple[int, ...], groups: int) -> torch.Tensor:
    """``relu(conv2d(images, weight, bias, ...))`` with zero padding, in one pass over the output
    where oneDNN can (CPU, fp32 or bf16, no gradient): the same numbers either way (the ReLU of the
    rounded output equals the rounded ReLU), one write of the maps fewer."""
    if (_FUSED_KERNEL and images.device.type == "cpu" and images.dtype in (torch.float32, torch.bfloat16)
            and not torch.is_grad_enabled()):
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
    if _is_dense_layer(module) and isinstance(module.norm2, nn.Identity) and _fusable(module.conv1):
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


def fold_plan(module: nn.Module, prefix: str = "") -> list[tuple[str, str]]:
    """``(conv, norm)`` submodule paths that :func:`fold_batch_norms` folds, for an eval-mode
    ``module``: in every ``nn.Sequential``, each ``Conv2d`` directly followed by a tracking
    ``BatchNorm2d``; and the bottleneck ``conv1 -> norm2`` of each torchvision DenseNet layer."""
    pairs: list[tuple[str, str]] = []
    for name, child in module.named_children():
        pairs += fold_plan(child, f"{prefix}{name}.")
    if _is_dense_layer(module) and module.norm2.track_running_stats:
        # torchvision's DenseNet layer: norm1 -> relu1 -> conv1 -> norm2 -> relu2 -> conv2.
        pairs.append((f"{prefix}conv1", f"{prefix}norm2"))
    if isinstance(module, nn.Sequential):
        for name, following in pairwise(list(module._modules)):
            conv, norm = module._modules[name], module._modules[following]
            if isinstance(conv, nn.Conv2d) and isinstance(norm, nn.BatchNorm2d) and norm.track_running_stats:
                pairs.append((f"{prefix}{name}", f"{prefix}{following}"))
    return pairs


def fold_batch_norms(module: nn.Module) -> nn.Module:
    """In place, for an eval-mode ``module``: each pair of :func:`fold_plan` becomes one ``Conv2d``
    (with bias) and the norm an ``Identity``. Norms before a ReLU that precedes their convolution
    (DenseNet's ``norm1``) cannot fold. Returns ``module``."""
    for conv_path, norm_path in fold_plan(module):
        module.set_submodule(conv_path, fuse_conv_bn_eval(module.get_submodule(conv_path), module.get_submodule(norm_path)))
        module.set_submodule(norm_path, nn.Identity())
    return module


def _fused_weights(module: nn.Module, conv_path: str, norm_path: str) -> tuple[torch.Tensor, torch.Tensor]:
    conv, norm = module.get_submodule(conv_path), module.get_submodule(norm_path)
    return fuse_conv_bn_weights(conv.weight, conv.bias, norm.running_mean, norm.running_var, norm.eps,
                                norm.weight, norm.bias)


def _is_dense_layer(module: nn.Module) -> bool:
    from torchvision.models.densenet import _DenseLayer

    return isinstance(module, _DenseLayer)


class InferenceCopy:
    """A folded copy of ``module`` in ``dtype`` (and channels-last if asked), brought up to date on
    :meth:`get` when any weight or buffer of ``module`` differs from the snapshot it was made from.
    The comparison is by value: SB3 updates target networks through ``.data``, which no version
    counter sees. The copy is built once and then refreshed in place (folded weights written into
    its tensors), which gives the same numbers as building it anew. Not an ``nn.Module``, so it
    stays out of state dicts and ``.to()``."""

    def __init__(self, dtype: torch.dtype, channels_last: bool) -> None:
        self.dtype = dtype
        self.channels_last = channels_last
        self._snapshot: list[torch.Tensor] | None = None
        self._copy: nn.Module | None = None
        self._plan: list[tuple[str, str]] = []
        self._direct: list[tuple[str, torch.Tensor]] = []  # (source name, copy tensor) of what does not fold
        self.builds = 0  # times the copy was built or refreshed

    def _unchanged(self, state: list[torch.Tensor]) -> bool:
        if self._snapshot is None or len(state) != len(self._snapshot):
            return False
        return all(old.device == new.device and old.shape == new.shape and torch.equal(old, new)
                   for old, new in zip(self._snapshot, state, strict=True))

    def _build(self, module: nn.Module) -> None:
        folded = fuse_conv_relus(fold_batch_norms(copy.deepcopy(module).eval()))
        memory_format = torch.channels_last if self.channels_last else torch.contiguous_format
        self._copy = folded.to(dtype=self.dtype, memory_format=memory_format).requires_grad_(False)
        self._plan = fold_plan(module)
        fused = {conv for conv, _ in self._plan}
        self._direct = [(name, tensor) for name, tensor in self._copy.state_dict(keep_vars=True).items()
                        if name.rpartition(".")[0] not in fused]

    def _refresh(self, module: nn.Module) -> None:
        assert self._copy is not None
        source = module.state_dict()
        for name, tensor in self._direct:
            tensor.copy_(source[name])
        for conv_path, norm_path in self._plan:
            weight, bias = _fused_weights(module, conv_path, norm_path)
            target = self._copy.get_submodule(conv_path)
            target.weight.copy_(weight)
            target.bias.copy_(bias)

    def get(self, module: nn.Module) -> nn.Module:
        """The folded copy of ``module`` as its weights are now."""
        state = [tensor.detach() for tensor in module.state_dict().values()]
        if self._copy is None or not self._unchanged(state):
            with torch.inference_mode(False), torch.no_grad():  # ordinary tensors, usable everywhere
                same_structure = self._snapshot is not None and [t.shape for t in self._snapshot] == [t.shape for t in state]
                self._snapshot = [tensor.clone() for tensor in state]
                if self._copy is None or not same_structure:
                    self._build(module)
                else:
                    self._refresh(module)
            self.builds += 1
        return self._copy
