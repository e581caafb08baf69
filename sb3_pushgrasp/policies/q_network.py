"""PushGraspQNetwork: an SB3 QNetwork whose Q function is one rotated-input FCN per primitive.

Output order is the codec's (docs/design.md §3): ``(B, P, R, H, W).flatten(1)``. ``q_maps`` computes
only requested (primitive, rotation) maps; ``q_values_at`` one rotation per sample (training).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from contextlib import nullcontext
from functools import partial
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.dqn.policies import QNetwork
from torch import nn

from sb3_pushgrasp.policies.backbones import BACKBONES
from sb3_pushgrasp.policies.fcn import PrimitiveFCN, normalize_color, normalize_height
from sb3_pushgrasp.policies.inference import InferenceCopy
from sb3_pushgrasp.policies.rotation import pad_to_diagonal, rotate, unrotate

__all__ = ["PRECISIONS", "PushGraspQNetwork", "check_spaces", "native_bf16", "precision_choice", "resolve_precision"]

PRECISIONS = ("fp32", "bf16", "auto")


def _native_bf16_reason() -> tuple[bool, str]:
    """Whether bf16 convolutions run natively here, and why: a CUDA GPU where one is present (SB3's
    ``device="auto"`` then trains on it), else the CPU's AMX or AVX-512-BF16, as torch reports them."""
    if torch.cuda.is_available():
        name = torch.cuda.get_device_name()
        if torch.cuda.is_bf16_supported():
            return True, f"the CUDA device {name} computes bf16 natively"
        return False, f"the CUDA device {name} has no native bf16"
    try:  # private helpers of torch.cpu, present in torch 2.x; without them, assume no
        amx, avx512_bf16 = torch.cpu._is_amx_tile_supported(), torch.cpu._is_avx512_bf16_supported()
    except AttributeError:
        return False, "this torch cannot tell whether the CPU has native bf16"
    if amx:
        return True, "this CPU has AMX"
    if avx512_bf16:
        return True, "this CPU has AVX512-BF16"
    return False, "this CPU has no native bf16: no AMX, no AVX512-BF16"


def native_bf16() -> bool:
    """Whether bf16 convolutions run natively here (see :func:`precision_choice`)."""
    return _native_bf16_reason()[0]


def precision_choice(precision: str) -> tuple[str, str]:
    """``(precision, why)``: ``"auto"`` -> ``"bf16"`` where the hardware computes it natively, else
    ``"fp32"`` (emulated bf16 is slower than fp32); ``"fp32"`` and ``"bf16"`` as asked.
    ``ValueError`` for unknown names."""
    if precision not in PRECISIONS:
        raise ValueError(f"unknown precision {precision!r}; allowed: {', '.join(PRECISIONS)}")
    if precision == "fp32":
        return precision, "asked for"
    native, why = _native_bf16_reason()
    if precision == "bf16":
        return precision, "asked for" if native else f"asked for, though {why}: expect it slower than fp32"
    return ("bf16" if native else "fp32"), why


def resolve_precision(precision: str) -> str:
    """The precision of :func:`precision_choice`, without its reason."""
    return precision_choice(precision)[0]


def check_spaces(observation_space: spaces.Space, action_space: spaces.Space, num_rotations: int) -> tuple[int, int]:
    """Validate the spaces; returns ``(P, S)``: primitives and heightmap pixels per side."""
    if not isinstance(observation_space, spaces.Dict) or {"color", "height"} - set(observation_space.spaces):
        raise ValueError(f"observation space must be a Dict with 'color' and 'height' Boxes, got {observation_space}")
    color, height = observation_space["color"], observation_space["height"]
    if not isinstance(color, spaces.Box) or len(color.shape) != 3 or color.shape[0] != 3 or color.dtype != np.uint8:
        raise ValueError(f"'color' must be a uint8 Box of shape (3, S, S), got {color}")
    size = color.shape[1]
    if color.shape[2] != size:
        raise ValueError(f"'color' must be square (3, S, S), got shape {color.shape}")
    if not isinstance(height, spaces.Box) or height.shape != (1, size, size) or not np.issubdtype(height.dtype, np.floating):
        raise ValueError(f"'height' must be a float Box of shape (1, {size}, {size}), got {height}")
    if not isinstance(action_space, spaces.Discrete):
        raise ValueError(f"action space must be Discrete(P * R * S * S), got {action_space}")
    if isinstance(num_rotations, bool) or not isinstance(num_rotations, int) or num_rotations < 1:
        raise ValueError(f"num_rotations must be a positive integer, got {num_rotations!r}")
    per_primitive = num_rotations * size * size
    if int(action_space.n) % per_primitive or not 1 <= int(action_space.n) // per_primitive <= 2:
        raise ValueError(
            f"action space Discrete({action_space.n}) does not fit P x R x S x S with R = {num_rotations}, S = {size} "
            f"and P in (1, 2): expected {per_primitive} or {2 * per_primitive} actions"
        )
    return int(action_space.n) // per_primitive, size


def _forward_in(fcn: nn.Module, dtype: torch.dtype, color: torch.Tensor, height: torch.Tensor) -> torch.Tensor:
    return fcn(color.to(dtype), height.to(dtype))


class PushGraspQNetwork(QNetwork):
    """Q values of every (primitive, rotation, pixel) for heightmap observations.

    :param num_rotations: R; the map at rotation r scores actions along ``2 pi r / R``.
    :param backbone: trunk of every FCN (``"densenet121"``, ``"resnet18"``, ``"small"``).
    :param pretrained: ImageNet weights (``True``), a weights file path, or ``False``.
    :param input_zoom: upsampling of the rotated inputs before the trunks (paper: 2).
    :param rotation_chunk: rotated images per trunk call, over the whole batch (memory versus speed;
        the fastest depends on trunk and machine: ``bench_qnet.py inference --chunks``).
    :param precision: ``"fp32"``, ``"bf16"`` (autocast for the trunks and heads in training; eval-mode
        inference runs bf16 copies) or ``"auto"``: bf16 where the hardware runs it natively (a CPU
        with AMX or AVX-512-BF16, a CUDA GPU with bf16), else fp32. Saved models keep the resolved one.
    :param channels_last: run the convolutions in channels-last memory format; ``None``: with bf16
        only (on this project's CPU it makes bf16 about 3x faster and fp32 slower; see benchmarks/).
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Discrete,
        num_rotations: int = 16,
        backbone: str = "densenet121",
        pretrained: bool | str = False,
        input_zoom: int = 2,
        rotation_chunk: int = 4,
        precision: str = "auto",
        channels_last: bool | None = None,
        normalize_images: bool = False,
    ) -> None:
        # QNetwork.__init__ would build an MLP over all P*R*H*W actions: set up BasePolicy only.
        BasePolicy.__init__(self, observation_space, action_space, normalize_images=normalize_images)
        self.num_primitives, self.size = check_spaces(observation_space, action_space, num_rotations)
        if backbone not in BACKBONES:
            raise ValueError(f"unknown backbone {backbone!r}; allowed: {', '.join(BACKBONES)}")
        precision = resolve_precision(precision)
        if isinstance(rotation_chunk, bool) or not isinstance(rotation_chunk, int) or rotation_chunk < 1:
            raise ValueError(f"rotation_chunk must be a positive integer, got {rotation_chunk!r}")
        self.num_rotations = num_rotations
        self.backbone = backbone
        self.pretrained = pretrained
        self.input_zoom = input_zoom
        self.rotation_chunk = rotation_chunk
        self.precision = precision
        self.channels_last = precision == "bf16" if channels_last is None else bool(channels_last)
        self.net_arch: list[int] = []
        self.activation_fn = nn.ReLU
        self.features_dim = 0
        self.fcns = nn.ModuleList(PrimitiveFCN(backbone, pretrained, input_zoom) for _ in range(self.num_primitives))
        self.pad_multiple = PrimitiveFCN.pad_multiple_for(backbone, input_zoom)
        if self.channels_last:
            self.fcns.to(memory_format=torch.channels_last)
        # Eval-mode inference without gradients runs batch-norm-folded copies (policies/inference.py).
        working = torch.bfloat16 if precision == "bf16" else torch.float32
        self._inference_copies = [InferenceCopy(working, self.channels_last) for _ in self.fcns]

    # -- inputs ---------------------------------------------------------------------------------
    def _inputs(self, obs: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor, int]:
        """Padded, normalised colour ``(B, 3, D, D)`` and height ``(B, 1, D, D)``; the padding offset."""
        multiple = self.pad_multiple
        color, before = pad_to_diagonal(obs["color"].float(), multiple)
        height, _ = pad_to_diagonal(obs["height"].float(), multiple)
        return normalize_color(color), normalize_height(height), before

    def _autocast(self) -> Any:
        if self.precision == "bf16":
            return torch.autocast(device_type=self.device.type, dtype=torch.bfloat16)
        return nullcontext()

    def _uses_inference_copies(self) -> bool:
        return not (self.training or torch.is_grad_enabled())

    def _fcn_runners(self) -> list[Callable[[torch.Tensor, torch.Tensor], torch.Tensor]]:
        """Per primitive, ``(color, height) -> maps``: the FCN under autocast where gradients or
        training mode need it, else its batch-norm-folded inference copy in the working precision."""
        if not self._uses_inference_copies():
            return [partial(self._autocast_forward, fcn) for fcn in self.fcns]
        return [partial(_forward_in, cache.get(fcn), cache.dtype)
                for cache, fcn in zip(self._inference_copies, self.fcns, strict=True)]

    def refresh_inference_on_notice(self) -> None:
        """From now on the inference copies refresh only where autograd's version counters show a
        change or :meth:`weights_changed` says so (``InferenceCopy(refresh="on_notice")``), not by
        comparing every weight at every call. For a network whose owner reports each write through
        ``.data``: ``PushGraspDQN``'s target network."""
        for cache in self._inference_copies:
            cache.refresh = "on_notice"

    def weights_changed(self) -> None:
        """The weights or buffers were written where no version counter sees it (SB3's
        ``polyak_update`` writes through ``.data``): the inference copies refresh at their next use."""
        for cache in self._inference_copies:
            cache.invalidate()

    def _autocast_forward(self, fcn: nn.Module, color: torch.Tensor, height: torch.Tensor) -> torch.Tensor:
        with self._autocast():
            return fcn(color, height)

    def _trunk_inputs(self, color: torch.Tensor, height: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Rotated colour and height as every FCN runner reads them, made once for all primitives:
        channels-last where set, in the inference copies' working precision where they run."""
        dtype = self._inference_copies[0].dtype if self._uses_inference_copies() else color.dtype
        if self.channels_last:  # then the dtype: 5-7 % faster here than one .to(dtype, memory_format)
            color = color.contiguous(memory_format=torch.channels_last)
            height = height.contiguous(memory_format=torch.channels_last)
        return color.to(dtype), height.to(dtype)

    def _pair_maps(self, runners: list[Callable[[torch.Tensor, torch.Tensor], torch.Tensor]], color: torch.Tensor,
                   height: torch.Tensor, before: int, samples: torch.Tensor, rotations: torch.Tensor,
                   primitives: Sequence[int]) -> list[torch.Tensor]:
        """The one forward path. For the pairs ``(samples[k], rotations[k])`` of padded, normalised
        inputs (:meth:`_inputs`): rotate once, run each of ``primitives``' runners on the rotated
        batch, un-rotate; per primitive the maps ``(N, S, S)``, only the crop of the observation."""
        rotated = self._trunk_inputs(rotate(color[samples], rotations, self.num_rotations),
                                     rotate(height[samples], rotations, self.num_rotations))
        crop = (before, self.size)
        return [unrotate(runners[p](*rotated).float(), rotations, self.num_rotations, crop=crop)[:, 0] for p in primitives]

    # -- Q maps ---------------------------------------------------------------------------------
    def q_maps(self, obs: dict[str, torch.Tensor], primitives: Sequence[int] | None = None,
               rotations: Sequence[int] | None = None) -> torch.Tensor:
        """Q maps ``(B, len(primitives), len(rotations), S, S)`` for the requested indices (default: all)."""
        primitives = list(range(self.num_primitives)) if primitives is None else list(primitives)
        rotations = list(range(self.num_rotations)) if rotations is None else list(rotations)
        color, height, before = self._inputs(obs)
        runners = self._fcn_runners()
        batch = color.shape[0]
        out = color.new_empty((batch, len(primitives), len(rotations), self.size, self.size))
        # Every (sample, rotation) pair, sample-major; each trunk call takes rotation_chunk of them.
        sample = torch.arange(batch, device=self.device).repeat_interleave(len(rotations))
        slot = torch.arange(len(rotations), device=self.device).repeat(batch)
        angle_index = torch.as_tensor(rotations, device=self.device)[slot]
        for start in range(0, len(sample), self.rotation_chunk):
            part = slice(start, start + self.rotation_chunk)
            maps = self._pair_maps(runners, color, height, before, sample[part], angle_index[part], primitives)
            for p_slot, primitive_maps in enumerate(maps):
                out[sample[part], p_slot, slot[part]] = primitive_maps
        return out

    def q_values_at(self, obs: dict[str, torch.Tensor], primitives: torch.Tensor, rotations: torch.Tensor) -> torch.Tensor:
        """Per sample b, the map ``(S, S)`` of primitive ``primitives[b]`` at rotation ``rotations[b]``:
        one rotated forward per sample. Returns ``(B, S, S)``."""
        color, height, before = self._inputs(obs)
        runners = self._fcn_runners()
        out = color.new_zeros((color.shape[0], self.size, self.size))
        for primitive in range(self.num_primitives):
            chosen = torch.nonzero(primitives == primitive, as_tuple=True)[0]
            if len(chosen):
                (maps,) = self._pair_maps(runners, color, height, before, chosen, rotations[chosen], [primitive])
                out = out.index_put((chosen,), maps)
        return out

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:  # type: ignore[override]
        """Q values ``(B, P * R * S * S)`` in the codec's order."""
        return self.q_maps(obs).flatten(1)

    def _predict(self, observation: dict[str, torch.Tensor], deterministic: bool = True) -> torch.Tensor:  # type: ignore[override]
        return self(observation).argmax(dim=1).reshape(-1)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = BasePolicy._get_constructor_parameters(self)
        data.update(num_rotations=self.num_rotations, backbone=self.backbone, pretrained=self.pretrained,
                    input_zoom=self.input_zoom, rotation_chunk=self.rotation_chunk, precision=self.precision,
                    channels_last=self.channels_last)  # resolved, so a loaded network runs the same way
        return data
