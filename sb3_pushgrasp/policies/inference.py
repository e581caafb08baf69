"""Inference copies of a network: batch norm folded into the convolution before it, weights in the
working precision, rebuilt whenever the network's weights change.

In evaluation mode a ``Conv2d`` followed by a ``BatchNorm2d`` is one affine map, so the folded
copy computes the same function with fewer passes over the feature maps; holding its weights in
bf16 also spares autocast's per-call casts. Results agree with the autocast path to the working
precision (the tests compare both).
"""

from __future__ import annotations

import copy
from itertools import pairwise

import torch
from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_eval

__all__ = ["InferenceCopy", "fold_batch_norms"]


def fold_batch_norms(module: nn.Module) -> nn.Module:
    """In place, for an eval-mode ``module``: in every ``nn.Sequential``, each ``Conv2d`` directly
    followed by a ``BatchNorm2d`` becomes one ``Conv2d`` (with bias) and the norm an ``Identity``;
    likewise the bottleneck ``conv1 -> norm2`` of each torchvision DenseNet layer. Norms before a
    ReLU that precedes their convolution (DenseNet's ``norm1``) cannot fold. Returns ``module``."""
    for child in module.children():
        fold_batch_norms(child)
    if _is_dense_layer(module) and module.norm2.track_running_stats:
        # torchvision's DenseNet layer: norm1 -> relu1 -> conv1 -> norm2 -> relu2 -> conv2.
        module.conv1 = fuse_conv_bn_eval(module.conv1, module.norm2)
        module.norm2 = nn.Identity()
    if isinstance(module, nn.Sequential):
        names = list(module._modules)
        for name, following in pairwise(names):
            conv, norm = module._modules[name], module._modules[following]
            if isinstance(conv, nn.Conv2d) and isinstance(norm, nn.BatchNorm2d) and norm.track_running_stats:
                module._modules[name] = fuse_conv_bn_eval(conv, norm)
                module._modules[following] = nn.Identity()
    return module


def _is_dense_layer(module: nn.Module) -> bool:
    from torchvision.models.densenet import _DenseLayer

    return isinstance(module, _DenseLayer)


class InferenceCopy:
    """A folded copy of ``module`` in ``dtype`` (and channels-last if asked), rebuilt on :meth:`get`
    when any weight or buffer of ``module`` differs from the snapshot it was built from. The
    comparison is by value: SB3 updates target networks through ``.data``, which no version counter
    sees. Not an ``nn.Module``, so it stays out of state dicts and ``.to()``."""

    def __init__(self, dtype: torch.dtype, channels_last: bool) -> None:
        self.dtype = dtype
        self.channels_last = channels_last
        self._snapshot: list[torch.Tensor] | None = None
        self._copy: nn.Module | None = None
        self.builds = 0

    def _unchanged(self, state: list[torch.Tensor]) -> bool:
        if self._snapshot is None or len(state) != len(self._snapshot):
            return False
        return all(old.device == new.device and old.shape == new.shape and torch.equal(old, new)
                   for old, new in zip(self._snapshot, state, strict=True))

    def get(self, module: nn.Module) -> nn.Module:
        """The folded copy of ``module`` as its weights are now."""
        state = [tensor.detach() for tensor in module.state_dict().values()]
        if self._copy is None or not self._unchanged(state):
            with torch.inference_mode(False), torch.no_grad():  # ordinary tensors, usable everywhere
                self._snapshot = [tensor.clone() for tensor in state]
                folded = fold_batch_norms(copy.deepcopy(module).eval())
                memory_format = torch.channels_last if self.channels_last else torch.contiguous_format
                self._copy = folded.to(dtype=self.dtype, memory_format=memory_format).requires_grad_(False)
            self.builds += 1
        return self._copy
