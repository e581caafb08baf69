"""What the command tests share: a tiny config, and readers for the CSV and video files they check."""

from __future__ import annotations

import csv

import numpy as np
import yaml

TINY_ENTRY = {
    "n_timesteps": 10,
    "policy": "PushGraspPolicy",
    "env_kwargs": {"heightmap_size": 32, "num_rotations": 4, "camera_image_size": [160, 120], "num_objects": 3},
    "policy_kwargs": {"num_rotations": 4, "backbone": "small", "input_zoom": 2, "rotation_chunk": 4},
    "learning_starts": 4,
    "batch_size": 2,
    "buffer_size": 50,
    "target_update_interval": 5,
}


def tiny_config(tmp_path, **extra) -> str:
    path = tmp_path / "tiny.yml"
    entries = {env_id: {**TINY_ENTRY, **extra} for env_id in ("PushGrasp-v0", "GraspOnly-v0", "PushGraspGain-v0")}
    path.write_text(yaml.safe_dump(entries))
    return str(path)


def read_video(path) -> np.ndarray:
    """Every frame of a video file, ``(N, H, W, 3)`` uint8 RGB."""
    import imageio.v2 as imageio

    with imageio.get_reader(str(path)) as reader:
        return np.stack([frame for frame in reader])  # not list(reader): its length hint is inf


def monitor_rows(path) -> list[list[str]]:
    """monitor.csv's episode rows without the wall-clock column."""
    lines = path.read_text().splitlines()[2:]
    return [line.split(",")[:2] + line.split(",")[3:] for line in lines]


def read_csv(path) -> list[dict[str, str]]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))
