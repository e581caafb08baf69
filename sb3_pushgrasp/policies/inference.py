"""Inference copies of a network: batch norm folded into the convolution before it, each ReLU that
follows a convolution computed inside it, weights in the working precision, brought up to date
whenever the network's weights change.

In evaluation mode a ``Conv2d`` followed by a ``BatchNorm2d`` is one affine map, so the folded
copy computes the same function with fewer passes over the feature maps; holding its weights in
bf16 also spares autocast's per-call casts. A norm -> ReLU -> 1x1 convolution (DenseNet's layers
and transitions) keeps only a per-channel clamp, its scale and shift moved into the convolution;
dense blocks write into one preallocated buffer instead of concatenating for every layer; fp32
NCHW poolings run on oneDNN (the pieces: :mod:`~sb3_pushgrasp.policies.accelerations`). Results
agree with the eval-mode network and the autocast path to the working precision (tests compare).
"""

from __future__ import annotations

import copy
import math
from itertools import pairwise

import torch
from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_eval, fuse_conv_bn_weights

from sb3_pushgrasp.policies.accelerations import (
    ChannelClamp,
    fuse_conv_relus,
    is_dense_layer,
    pool_on_onednn,
    preallocate_dense_blocks,
)

__all__ = ["REFRESH_MODES", "InferenceCopy", "fold_batch_norms", "fold_plan", "input_fold_plan"]


def fold_plan(module: nn.Module, prefix: str = "") -> list[tuple[str, str]]:
    """``(conv, norm)`` submodule paths that :func:`fold_batch_norms` folds, for an eval-mode
    ``module``: in every ``nn.Sequential``, each ``Conv2d`` directly followed by a tracking
    ``BatchNorm2d``; and the bottleneck ``conv1 -> norm2`` of each torchvision DenseNet layer."""
    pairs: list[tuple[str, str]] = []
    for name, child in module.named_children():
        pairs += fold_plan(child, f"{prefix}{name}.")
    if is_dense_layer(module) and module.norm2.track_running_stats:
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


def _input_foldable(norm: nn.Module, relu: nn.Module, conv: nn.Module) -> bool:
    return (isinstance(norm, nn.BatchNorm2d) and norm.track_running_stats and norm.affine and isinstance(relu, nn.ReLU)
            and type(conv) is nn.Conv2d and conv.kernel_size == (1, 1) and conv.padding == (0, 0)
            and conv.groups == 1 and conv.padding_mode == "zeros")


def input_fold_plan(module: nn.Module) -> list[tuple[str, str, str]]:
    """``(norm, relu, conv)`` paths where a tracking, affine ``BatchNorm2d`` feeds a ``ReLU`` that
    feeds a 1x1 convolution without padding: DenseNet's ``norm1 -> relu1 -> conv1`` and
    transitions, the FCN head's first norm. Norms that :func:`fold_plan` folds are left out."""
    folded = {norm for _, norm in fold_plan(module)}
    return [triple for triple in _input_triples(module, "") if triple[0] not in folded]


def _input_triples(module: nn.Module, prefix: str) -> list[tuple[str, str, str]]:
    triples: list[tuple[str, str, str]] = []
    for name, child in module.named_children():
        triples += _input_triples(child, f"{prefix}{name}.")
    if is_dense_layer(module) and _input_foldable(module.norm1, module.relu1, module.conv1):
        triples.append((f"{prefix}norm1", f"{prefix}relu1", f"{prefix}conv1"))
    if isinstance(module, nn.Sequential):
        names = list(module._modules)
        for first, second, third in zip(names, names[1:], names[2:], strict=False):  # consecutive triples
            if _input_foldable(module._modules[first], module._modules[second], module._modules[third]):
                triples.append((f"{prefix}{first}", f"{prefix}{second}", f"{prefix}{third}"))
    return triples


def _norm_affine(norm: nn.BatchNorm2d) -> tuple[torch.Tensor, torch.Tensor]:
    """Eval-mode ``norm(x) = s x + t`` per channel: ``(s, t)``."""
    scale = norm.weight / torch.sqrt(norm.running_var + norm.eps)
    return scale, norm.bias - norm.running_mean * scale


def _folded_conv(module: nn.Module, conv_path: str, after: str | None, before: str | None
                 ) -> tuple[torch.Tensor, torch.Tensor, tuple[torch.Tensor, torch.Tensor] | None]:
    """Weight and bias of ``conv_path`` with the norm ``after`` it folded in (output side) and the
    ``before`` norm's affine map moved in from its input side; and the clamp bounds that replace
    that norm and its ReLU (None without ``before``)."""
    conv = module.get_submodule(conv_path)
    weight = conv.weight
    bias = conv.bias if conv.bias is not None else weight.new_zeros(weight.shape[0])
    if after is not None:
        norm = module.get_submodule(after)
        weight, bias = fuse_conv_bn_weights(weight, bias, norm.running_mean, norm.running_var, norm.eps,
                                            norm.weight, norm.bias)
    if before is None:
        return weight, bias, None
    scale, shift = _norm_affine(module.get_submodule(before))
    offset = torch.where(scale == 0, torch.relu(shift), shift)  # s = 0: the ReLU's output is relu(t)
    bias = bias + weight[:, :, 0, 0] @ offset
    weight = weight * scale.view(1, -1, 1, 1)
    knee = -shift / torch.where(scale == 0, torch.ones_like(scale), scale)
    low = torch.where(scale > 0, knee, torch.full_like(knee, -math.inf))
    high = torch.where(scale < 0, knee, torch.full_like(knee, math.inf))
    return weight, bias, (low, high)


REFRESH_MODES = ("by_value", "on_notice")


class InferenceCopy:
    """A folded copy of ``module`` in ``dtype`` (and channels-last if asked), brought up to date on
    :meth:`get` when ``module``'s weights or buffers changed. The copy is built once and then
    refreshed in place (folded weights written into its tensors), which gives the same numbers as
    building it anew. Not an ``nn.Module``, so it stays out of state dicts and ``.to()``.

    :param refresh: how a change is seen. ``"by_value"`` (default): every :meth:`get` compares the
        whole state with a snapshot, since SB3 updates target networks through ``.data``, which no
        version counter sees. ``"on_notice"``: only tensors replaced, moved or changed in place
        through autograd's version counters (an optimiser step, ``load_state_dict``), and
        :meth:`invalidate`, which whoever writes through ``.data`` must call (``PushGraspDQN``
        after each target update): a check of a few integers instead of every weight.
    """

    def __init__(self, dtype: torch.dtype, channels_last: bool, refresh: str = "by_value") -> None:
        if refresh not in REFRESH_MODES:
            raise ValueError(f"unknown refresh {refresh!r}; allowed: {', '.join(REFRESH_MODES)}")
        self.dtype = dtype
        self.channels_last = channels_last
        self.refresh = refresh
        self._stale = False
        self._fingerprint: tuple[tuple[int, int], ...] | None = None
        self._snapshot: list[torch.Tensor] | None = None
        self._shapes: list[torch.Size] | None = None
        self._tracked: list[torch.Tensor] = []
        self._copy: nn.Module | None = None
        self._convs: list[tuple[str, str | None, str | None]] = []  # (conv, norm after, norm before)
        self._direct: list[tuple[str, torch.Tensor]] = []  # (source name, copy tensor) of what does not fold
        self.builds = 0  # times the copy was built or refreshed

    def invalidate(self) -> None:
        """The module's weights changed where no version counter sees it: refresh at the next :meth:`get`."""
        self._stale = True

    def _unchanged(self, state: list[torch.Tensor]) -> bool:
        if self.refresh == "on_notice":
            return not self._stale and self._fingerprint == _fingerprint(self._tracked)
        if self._snapshot is None or len(state) != len(self._snapshot):
            return False
        return all(old.device == new.device and old.shape == new.shape and torch.equal(old, new)
                   for old, new in zip(self._snapshot, state, strict=True))

    def _build(self, module: nn.Module, source: dict[str, torch.Tensor]) -> None:
        """The copy's structure (folded norms gone, input-side norms as clamps, ReLUs fused), then
        its values from :meth:`_refresh`."""
        folded = fold_batch_norms(copy.deepcopy(module).eval())
        inputs = input_fold_plan(module)
        for norm_path, relu_path, conv_path in inputs:
            norm, conv = folded.get_submodule(norm_path), folded.get_submodule(conv_path)
            folded.set_submodule(norm_path, ChannelClamp(norm.num_features))
            folded.set_submodule(relu_path, nn.Identity())
            if conv.bias is None:
                conv.bias = nn.Parameter(conv.weight.new_zeros(conv.out_channels))
        memory_format = torch.channels_last if self.channels_last else torch.contiguous_format
        preallocate_dense_blocks(folded, memory_format)
        if self.dtype == torch.float32 and not self.channels_last:
            pool_on_onednn(folded)
        self._copy = fuse_conv_relus(folded).to(dtype=self.dtype, memory_format=memory_format).requires_grad_(False)
        after = {conv: norm for conv, norm in fold_plan(module)}
        before = {conv: norm for norm, _, conv in inputs}
        self._convs = [(conv, after.get(conv), before.get(conv)) for conv in sorted(set(after) | set(before))]
        computed = set(after) | set(before) | {norm for norm, _, _ in inputs}
        self._direct = [(name, tensor) for name, tensor in self._copy.state_dict(keep_vars=True).items()
                        if name.rpartition(".")[0] not in computed]
        self._refresh(module, source)

    def _refresh(self, module: nn.Module, source: dict[str, torch.Tensor]) -> None:
        """Write the copy's values from ``module`` (whose ``state_dict()`` is ``source``)."""
        assert self._copy is not None
        for name, tensor in self._direct:
            tensor.copy_(source[name])
        for conv_path, after, before in self._convs:
            weight, bias, bounds = _folded_conv(module, conv_path, after, before)
            target = self._copy.get_submodule(conv_path)
            target.weight.copy_(weight)
            target.bias.copy_(bias)
            if bounds is not None:
                self._copy.get_submodule(before).set_bounds(*bounds)

    def get(self, module: nn.Module) -> nn.Module:
        """The folded copy of ``module`` as its weights are now."""
        if self.refresh == "on_notice" and self._copy is not None and not self._stale and \
                _fingerprint(self._tracked) == self._fingerprint:
            return self._copy  # no state_dict() to build: a DenseNet-121 FCN's takes about 10 ms
        source = module.state_dict()  # read once: compared here, copied from by _refresh
        state = [tensor.detach() for tensor in source.values()]
        if self._copy is None or not self._unchanged(state):
            with torch.inference_mode(False), torch.no_grad():  # ordinary tensors, usable everywhere
                same_structure = self._shapes == [t.shape for t in state]
                self._shapes = [t.shape for t in state]
                if self.refresh == "by_value":  # a full copy to compare with; on notice the fingerprint does
                    self._snapshot = [tensor.clone() for tensor in state]
                if self._copy is None or not same_structure:
                    self._build(module, source)
                else:
                    self._refresh(module, source)
            self.builds += 1
        if self.refresh == "on_notice":  # the parameters themselves: a move (.to) gives one new storage in place
            self._tracked = list(module.state_dict(keep_vars=True).values())
            self._fingerprint, self._stale = _fingerprint(self._tracked), False
        return self._copy


def _fingerprint(state: list[torch.Tensor]) -> tuple[tuple[int, int], ...]:
    """Storage address and autograd version of each tensor: changes where a tensor is replaced,
    moved or written in place other than through ``.data``."""
    return tuple((tensor.data_ptr(), tensor._version) for tensor in state)
