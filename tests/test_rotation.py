"""The rotation convention of the rotated-input network (docs/design.md §3): pure torch, no simulator."""

from __future__ import annotations

import math

import pytest
import torch

import torch.nn.functional as F

from sb3_pushgrasp.policies.rotation import crop_center, pad_to_diagonal, padded_size, rotate, rotation_grid, unrotate


def ray_image(size: int, angle: float, length: float) -> torch.Tensor:
    """(1, 1, S, S) image with a dot at ``length`` pixels from the centre along ``angle``.

    Direction ``angle`` is (d_col, d_row) = (cos, sin): world +x is +column, world +y is +row.
    """
    image = torch.zeros(1, 1, size, size)
    centre = (size - 1) / 2
    col = round(centre + length * math.cos(angle))
    row = round(centre + length * math.sin(angle))
    image[0, 0, row - 1:row + 2, col - 1:col + 2] = 1.0
    return image


@pytest.mark.parametrize("num_rotations", [4, 16])
def test_direction_theta_r_lands_on_plus_column_for_every_r(num_rotations):
    size = 64
    for r in range(num_rotations):
        angle = 2 * math.pi * r / num_rotations
        rotated = rotate(ray_image(size, angle, 20.0), [r], num_rotations)[0, 0]
        rows, cols = torch.nonzero(rotated > 0.5, as_tuple=True)
        centre = (size - 1) / 2
        assert len(rows) > 0, r
        assert abs(rows.float().mean().item() - centre) <= 1.5, r  # on the centre row
        assert cols.float().mean().item() - centre == pytest.approx(20.0, abs=1.5), r  # on +column


@pytest.mark.parametrize(("num_rotations", "size"), [(16, 40), (4, 33)])
def test_table_grids_give_the_same_pixels_as_grids_made_per_call(num_rotations, size):
    """rotate/unrotate pick rows of a grid table made once; a grid made for just these angles
    gives bit-identical images, whatever the order and repetition of the indices."""
    torch.manual_seed(0)
    indices = [3, 0, 3, num_rotations - 1, 1]
    images = torch.randn(len(indices), 3, size, size)
    angles = 2 * math.pi * torch.tensor(indices, dtype=torch.float32) / num_rotations
    for inverse, mode, function in ((False, "nearest", rotate), (True, "bilinear", unrotate)):
        grid = rotation_grid(angles, size, inverse=inverse)
        expected = F.grid_sample(images, grid, mode=mode, padding_mode="zeros", align_corners=False)
        assert torch.equal(function(images, indices, num_rotations), expected)
    wrapped = [r + num_rotations for r in indices]  # angles repeat every R
    assert torch.equal(rotate(images, wrapped, num_rotations), rotate(images, indices, num_rotations))


def test_all_rotations_in_order_and_cropped_unrotation_give_the_same_pixels():
    """A full inference passes every rotation in order (the table is used as it is), and unrotate
    may sample only the centre crop: both give the pixels of grids made per call, cropped after."""
    torch.manual_seed(0)
    num_rotations, size, before, length = 8, 40, 6, 28
    images = torch.randn(num_rotations, 2, size, size)
    order = list(range(num_rotations))
    angles = 2 * math.pi * torch.arange(num_rotations, dtype=torch.float32) / num_rotations
    for inverse, mode, function in ((False, "nearest", rotate), (True, "bilinear", unrotate)):
        expected = F.grid_sample(images, rotation_grid(angles, size, inverse=inverse), mode=mode,
                                 padding_mode="zeros", align_corners=False)
        assert torch.equal(function(images, order, num_rotations), expected)
    whole = unrotate(images, order, num_rotations)
    cropped = unrotate(images, order, num_rotations, crop=(before, length))
    assert cropped.shape == (num_rotations, 2, length, length)
    assert torch.equal(cropped, crop_center(whole, length, before))
    assert torch.equal(unrotate(images[2:5], [2, 7, 2], num_rotations, crop=(before, length)),
                       crop_center(unrotate(images[2:5], [2, 7, 2], num_rotations), length, before))
    with pytest.raises(ValueError, match="does not fit"):
        unrotate(images, order, num_rotations, crop=(30, 20))


def test_unrotate_inverts_rotate():
    size = 72
    rows, cols = torch.meshgrid(torch.arange(size, dtype=torch.float32), torch.arange(size, dtype=torch.float32),
                                indexing="ij")
    blob = torch.exp(-((rows - 28.0) ** 2 + (cols - 44.0) ** 2) / (2 * 8.0**2))[None, None]  # off-centre, smooth
    block = torch.zeros(1, 1, size, size)
    block[..., 30:34, 40:44] = 1.0
    for r in range(16):
        back = unrotate(rotate(blob, [r], 16, mode="bilinear"), [r], 16)
        assert (back - blob).abs().max() < 0.03, r
        exact = unrotate(rotate(block, [r], 16), [r], 16, mode="nearest")
        assert exact.sum() == pytest.approx(16, abs=2) and exact[..., 31, 41] == 1.0, r


def test_padding_holds_the_diagonal_and_crops_back():
    assert padded_size(224) == 320 and padded_size(112) == 160 and padded_size(32, 32) == 64
    images = torch.arange(2 * 3 * 32 * 32, dtype=torch.float32).reshape(2, 3, 32, 32)
    padded, before = pad_to_diagonal(images)
    assert padded.shape == (2, 3, 64, 64)
    assert torch.equal(crop_center(padded, 32, before), images)
    # A corner pixel rotated by 45 degrees stays inside the padded frame.
    corner = torch.zeros(1, 1, 32, 32)
    corner[..., 0:3, 0:3] = 1.0
    rotated = rotate(pad_to_diagonal(corner)[0], [1], 8)
    assert rotated.sum() >= 6.0


def test_non_square_input_is_rejected():
    with pytest.raises(ValueError, match="square"):
        pad_to_diagonal(torch.zeros(1, 1, 32, 16))
