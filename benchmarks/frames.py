"""The hand seen from the side, for the picture benchmarks: a grasp recorded frame by frame, and
one figure of rows of labelled frames."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from sb3_pushgrasp.sim.cameras import CameraConfig, capture
from sb3_pushgrasp.sim.panda import FINGER_JOINTS
from sb3_pushgrasp.sim.primitives import GraspResult, grasp
from sb3_pushgrasp.sim.tabletop import Tabletop

Frames = list[tuple[np.ndarray, str]]  # (RGB image (H, W, 3), label under it)


def grasp_side_frames(world: Tabletop, x: float, y: float, z: float, angle: float = math.pi / 2,
                      count: int = 8, flip: bool = False) -> tuple[Frames, GraspResult]:
    """Grasp at ``(x, y, z)`` (metres) with the fingers closing along ``angle`` (radians from +x),
    seen from 30 cm away along the pads' faces (the fingers close left-right in the picture; the
    camera on the side of ``angle - 90°``, on the other with ``flip``): a view every 4 physics
    steps, ``count`` of them evenly spaced kept, each labelled with the physics step, the opening
    between the pads and the deepest pad penetration so far; and the grasp's result."""
    sign = -1.0 if flip else 1.0
    view = (sign * math.sin(angle), -sign * math.cos(angle))
    side = CameraConfig(position=(x - 0.30 * view[0], y - 0.30 * view[1], 0.07), target=(x, y, 0.045), fov_deg=22.0,
                        image_size=(320, 240), name="side")
    robot, frames = world.robot, []
    deepest = [0.0]

    def watch() -> None:
        for finger in FINGER_JOINTS:
            deepest[0] = max(deepest[0], robot._finger_touch(finger)[2])
        label = (f"step {len(frames) * 4 + 4}\nopening {robot.finger_opening() * 1e3:.1f} mm\n"
                 f"penetration {deepest[0] * 1e3:.2f} mm")
        frames.append((capture(world.sim, side).rgb, label))

    with world.sim.watching(watch, every=4):
        result = grasp(robot, x, y, z, angle, contact=world.contact)
    picks = np.linspace(0, len(frames) - 1, count).round().astype(int)
    return [frames[k] for k in picks], result


def save_frame_rows(rows: list[tuple[str, Frames]], path: str, title: str, frame_inches: tuple[float, float]) -> None:
    """A grid with one row per ``(row title, frames)``, every row as long, to the PNG ``path``;
    each frame drawn ``frame_inches`` (width, height) large, its label under it."""
    columns = len(rows[0][1])
    figure, axes = plt.subplots(len(rows), columns, figsize=(frame_inches[0] * columns, frame_inches[1] * len(rows)),
                                squeeze=False)
    for axis_row, (row_title, frames) in zip(axes, rows, strict=True):
        for axis, (image, label) in zip(axis_row, frames, strict=True):
            axis.imshow(image)
            axis.set_xticks([])
            axis.set_yticks([])
            axis.set_xlabel(label, fontsize=7)
        axis_row[0].set_title(row_title, fontsize=9, loc="left")
    figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    print(f"wrote {path}")
