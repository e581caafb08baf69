"""Trunk factory: DenseNet-121 (the paper's), a ResNet-18 cut at stride 16, and a small CNN.

``pretrained``: ``True`` loads ImageNet weights through torchvision's weights API (downloaded
once into the torch hub cache), a path loads that file, ``False`` keeps random initialisation.
"""

from __future__ import annotations

import os
import re
from collections import OrderedDict

import torch
import torch.nn.functional as F
from torch import nn

from sb3_pushgrasp.policies.accelerations import can_fold_zoom, zoomed_conv2d

__all__ = ["BACKBONES", "Trunk", "WeightsUnavailableError", "make_trunk"]

BACKBONES = ("densenet121", "resnet18", "small")
# Old DenseNet checkpoints name 'norm.1' what the current module calls 'norm1' (as torchvision remaps).
_DENSENET_OLD_KEY = re.compile(r"^(.*denselayer\d+\.(?:norm|relu|conv))\.((?:[12])\.(?:weight|bias|running_mean|running_var))$")


class WeightsUnavailableError(RuntimeError):
    """ImageNet weights could not be had (no network and nothing cached)."""


class Trunk(nn.Module):
    """A feature extractor ``(B, 3, H, W) -> (B, out_channels, zoom H / stride, zoom W / stride)``.

    ``features`` is a ``Sequential`` whose first module is a ``Conv2d``. ``forward(images, zoom)``
    computes ``features(nearest_upsample(images, zoom))``; where the first convolution's stride
    equals the zoom it never builds the zoomed image (see :func:`zoomed_conv2d`). A one-channel
    batch ``(B, 1, H, W)`` stands for that channel replicated to 3 (the height trunk's input).
    """

    def __init__(self, features: nn.Sequential, out_channels: int, stride: int, name: str) -> None:
        super().__init__()
        self.features = features
        self.out_channels = out_channels
        self.stride = stride
        self.name = name

    def forward(self, images: torch.Tensor, zoom: int = 1) -> torch.Tensor:
        first = self.features[0]
        if not isinstance(first, nn.Conv2d) or not can_fold_zoom(first, zoom):
            if images.shape[1] == 1:
                images = images.expand(-1, 3, -1, -1)
            if zoom > 1:
                images = F.interpolate(images, scale_factor=zoom, mode="nearest")
            return self.features(images)
        return self.features[1:](zoomed_conv2d(images, first, zoom))


def _densenet121(weights: object) -> tuple[nn.Module, nn.Module]:
    from torchvision.models import densenet121

    model = densenet121(weights=weights)
    return model, model.features


def _resnet18(weights: object) -> tuple[nn.Module, nn.Module]:
    from torchvision.models import resnet18

    model = resnet18(weights=weights)
    features = nn.Sequential(OrderedDict(
        conv1=model.conv1, bn1=model.bn1, relu=model.relu, maxpool=model.maxpool,
        layer1=model.layer1, layer2=model.layer2, layer3=model.layer3,
    ))
    return model, features


def _small() -> nn.Module:
    def block(cin: int, cout: int) -> list[nn.Module]:
        return [nn.Conv2d(cin, cout, 3, stride=2, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)]

    return nn.Sequential(*block(3, 16), *block(16, 32), *block(32, 64), nn.Conv2d(64, 64, 3, padding=1))


TRUNK_SHAPES = {"densenet121": (1024, 32), "resnet18": (256, 16), "small": (64, 8)}


def _imagenet_weights(name: str) -> object:
    from torchvision.models import DenseNet121_Weights, ResNet18_Weights

    return {"densenet121": DenseNet121_Weights.IMAGENET1K_V1, "resnet18": ResNet18_Weights.IMAGENET1K_V1}[name]


def _read_state_dict(path: str) -> dict[str, torch.Tensor]:
    if not os.path.isfile(path):
        raise ValueError(f"weights file {path!r} does not exist")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:
        raise ValueError(f"weights file {path!r} could not be read as a torch state dict: {error}") from None
    if isinstance(state, dict) and "state_dict" in state and isinstance(state["state_dict"], dict):
        state = state["state_dict"]
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise ValueError(f"weights file {path!r} holds no state dict of tensors")
    return {(_DENSENET_OLD_KEY.sub(r"\1\2", key)): value for key, value in state.items()}


def _load_file(model: nn.Module, features: nn.Module, path: str, name: str) -> None:
    """Load a whole-model (torchvision keys) or trunk-only state dict; ``ValueError`` on mismatch."""
    state = _read_state_dict(path)
    for target in (model, features):
        expected = target.state_dict()
        if set(state) == set(expected):
            mismatched = [k for k, v in state.items() if v.shape != expected[k].shape]
            if mismatched:
                raise ValueError(f"weights file {path!r} does not fit {name}: shapes differ for {mismatched[:3]}")
            target.load_state_dict(state)
            return
    wanted = sorted(set(model.state_dict()))[:3]
    raise ValueError(
        f"weights file {path!r} does not fit {name}: expected a torchvision {name} state dict (keys like {wanted}) "
        f"or its trunk's; got keys like {sorted(state)[:3]}"
    )


def make_trunk(name: str = "densenet121", pretrained: bool | str = False) -> Trunk:
    """A trunk by name.

    :param name: one of :data:`BACKBONES`.
    :param pretrained: ``True`` (ImageNet, torchvision weights API), a weights file path, or ``False``.
    """
    if name not in BACKBONES:
        raise ValueError(f"unknown backbone {name!r}; allowed: {', '.join(BACKBONES)}")
    if not isinstance(pretrained, (bool, str, os.PathLike)):
        raise ValueError(f"pretrained must be True, False or a weights file path, got {pretrained!r}")
    channels, stride = TRUNK_SHAPES[name]
    if name == "small":
        features = _small()
        if pretrained is True:
            raise ValueError("backbone 'small' has no ImageNet weights: use pretrained=False or a weights file")
        if pretrained:
            _load_file(features, features, os.fspath(pretrained), name)
        return Trunk(features, channels, stride, name)
    build = _densenet121 if name == "densenet121" else _resnet18
    if pretrained is True:
        try:
            _, features = build(_imagenet_weights(name))
        except Exception as error:  # no network, no cached file
            raise WeightsUnavailableError(
                f"could not get ImageNet weights for {name} ({error}). Without network access, pass "
                f"pretrained='/path/to/{name}.pth' (a torchvision state dict) or pretrained=False"
            ) from None
        return Trunk(features, channels, stride, name)
    model, features = build(None)
    if pretrained:
        _load_file(model, features, os.fspath(pretrained), name)
    return Trunk(features, channels, stride, name)
