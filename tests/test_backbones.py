"""Trunks: shapes and strides, weights files written here, bad names and mismatched files."""

from __future__ import annotations

import pytest
import torch
from torchvision.models import densenet121, resnet18

from sb3_pushgrasp.policies.backbones import make_trunk


@pytest.mark.parametrize(("name", "channels", "stride"), [("small", 64, 8), ("resnet18", 256, 16), ("densenet121", 1024, 32)])
def test_trunk_shapes(name, channels, stride):
    trunk = make_trunk(name).eval()
    with torch.no_grad():
        out = trunk(torch.zeros(1, 3, 64, 64))
    assert (trunk.out_channels, trunk.stride) == (channels, stride)
    assert out.shape == (1, channels, 64 // stride, 64 // stride)


def test_densenet_weights_file_loads(tmp_path):
    torch.manual_seed(3)
    source = densenet121(weights=None)
    path = tmp_path / "densenet121.pth"
    torch.save(source.state_dict(), path)
    trunk = make_trunk("densenet121", pretrained=str(path))
    for key, value in source.features.state_dict().items():
        assert torch.equal(trunk.features.state_dict()[key], value), key


def test_trunk_only_file_loads(tmp_path):
    source = make_trunk("small")
    path = tmp_path / "small.pt"
    torch.save(source.features.state_dict(), path)
    loaded = make_trunk("small", pretrained=str(path))
    assert all(torch.equal(a, b) for a, b in zip(loaded.state_dict().values(), source.state_dict().values(), strict=True))


def test_mismatched_unreadable_and_missing_files(tmp_path):
    other = tmp_path / "resnet18.pth"
    torch.save(resnet18(weights=None).state_dict(), other)
    with pytest.raises(ValueError, match="does not fit densenet121"):
        make_trunk("densenet121", pretrained=str(other))
    junk = tmp_path / "junk.pth"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="could not be read"):
        make_trunk("resnet18", pretrained=str(junk))
    with pytest.raises(ValueError, match="does not exist"):
        make_trunk("resnet18", pretrained=str(tmp_path / "absent.pth"))


def test_bad_backbone_arguments():
    with pytest.raises(ValueError, match="allowed: densenet121, resnet18, small"):
        make_trunk("vgg16")
    with pytest.raises(ValueError, match="no ImageNet weights"):
        make_trunk("small", pretrained=True)
    with pytest.raises(ValueError, match="pretrained must be"):
        make_trunk("resnet18", pretrained=3)  # type: ignore[arg-type]
