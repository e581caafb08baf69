"""PrimitiveFCN: the per-primitive fully convolutional Q network of the paper (docs/design.md §7).

Colour trunk + height trunk -> concatenated ("channel-cascaded") -> BN -> ReLU -> 1x1 conv (64)
-> BN -> ReLU -> 1x1 conv (1) -> bilinear upsampling to the (padded, rotated) input grid.
"""

from __future__ import annotations

import torch
from torch import nn

from sb3_pushgrasp.policies.accelerations import upsample_bilinear
from sb3_pushgrasp.policies.backbones import TRUNK_SHAPES, make_trunk

__all__ = ["PrimitiveFCN", "normalize_color", "normalize_height"]

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
HEIGHT_MEAN, HEIGHT_STD = 0.01, 0.03  # metres, as VPG normalises its depth heightmap


def normalize_color(color: torch.Tensor) -> torch.Tensor:
    """``(N, 3, H, W)`` colour (uint8 or float 0-255) -> ImageNet-normalised float."""
    mean = torch.tensor(IMAGENET_MEAN, device=color.device).view(1, 3, 1, 1)
    std = torch.tensor(IMAGENET_STD, device=color.device).view(1, 3, 1, 1)
    return (color.float() / 255.0 - mean) / std


def normalize_height(height: torch.Tensor) -> torch.Tensor:
    """``(N, 1, H, W)`` heights in metres -> normalised ``(N, 1, H, W)``; the trunks read one channel
    as that channel replicated to the 3 an ImageNet trunk expects."""
    return (height.float() - HEIGHT_MEAN) / HEIGHT_STD


class PrimitiveFCN(nn.Module):
    """Pixel-wise Q values of one primitive for inputs already rotated so its direction is +column.

    :param backbone: trunk name (see :func:`~sb3_pushgrasp.policies.backbones.make_trunk`).
    :param pretrained: ImageNet weights (``True``), a weights file, or ``False``.
    :param input_zoom: the inputs are upsampled by this factor before the trunks (paper: 2).
    :param head_channels: channels of the first 1x1 convolution (paper: 64).
    """

    def __init__(self, backbone: str = "densenet121", pretrained: bool | str = False, input_zoom: int = 2,
                 head_channels: int = 64) -> None:
        super().__init__()
        if isinstance(input_zoom, bool) or not isinstance(input_zoom, int) or input_zoom < 1:
            raise ValueError(f"input_zoom must be a positive integer, got {input_zoom!r}")
        self.color_trunk = make_trunk(backbone, pretrained)
        self.height_trunk = make_trunk(backbone, pretrained)
        self.input_zoom = input_zoom
        self.stride = self.color_trunk.stride
        channels = self.color_trunk.out_channels + self.height_trunk.out_channels
        self.head = nn.Sequential(
            nn.BatchNorm2d(channels),
            nn.ReLU(inplace=True),
            nn.Conv2d(channels, head_channels, kernel_size=1, bias=False),
            nn.BatchNorm2d(head_channels),
            nn.ReLU(inplace=True),
            nn.Conv2d(head_channels, 1, kernel_size=1, bias=False),
        )

    @staticmethod
    def pad_multiple_for(backbone: str, input_zoom: int) -> int:
        """Padded inputs must be a multiple of this many pixels so the zoomed input fits the trunk stride."""
        return max(1, TRUNK_SHAPES[backbone][1] // input_zoom)

    def forward(self, color: torch.Tensor, height: torch.Tensor) -> torch.Tensor:
        """``color`` ``(N, 3, D, D)`` normalised, ``height`` ``(N, 1, D, D)`` (or its 3-channel
        replicate) normalised -> ``(N, 1, D, D)``. The trunks see the inputs zoomed by ``input_zoom``."""
        size = color.shape[-1]
        features = torch.cat([self.color_trunk(color, self.input_zoom), self.height_trunk(height, self.input_zoom)], dim=1)
        return upsample_bilinear(self.head(features), size)
