"""One figure of rows of labelled frames (the hand seen from the side): shared by the picture benchmarks."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

Frames = list[tuple[np.ndarray, str]]  # (RGB image (H, W, 3), label under it)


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
