"""Named size profiles: the paper's (224 x 224 heightmap from 640 x 480 cameras) and a fast one."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["PROFILES", "Profile", "get_profile"]


@dataclass(frozen=True)
class Profile:
    """Heightmap pixels per side, camera ``(width, height)`` and PushGraspPolicy keywords that go together."""

    name: str
    heightmap_size: int
    camera_image_size: tuple[int, int]
    policy_kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """PushGraspEnv keywords of this profile."""
        return {"heightmap_size": self.heightmap_size, "camera_image_size": self.camera_image_size,
                "num_rotations": self.policy_kwargs.get("num_rotations", 16)}


PROFILES: dict[str, Profile] = {
    # Both in precision "auto": bf16 where the hardware computes it natively (AMX, AVX512-BF16, a CUDA
    # GPU with bf16), else fp32, since emulated bf16 is slower than fp32 (benchmarks/bench_qnet.py).
    # 2 mm per pixel, the paper's 224 x 224 top view and network: four DenseNet-121 trunks, input zoom 2,
    # one rotation per batch.
    "paper": Profile("paper", 224, (640, 480), dict(num_rotations=16, backbone="densenet121", input_zoom=2,
                                                    precision="auto", rotation_chunk=1)),
    # 4 mm per pixel and the small trunk, all 16 rotations of an observation in one trunk call.
    "fast": Profile("fast", 112, (320, 240), dict(num_rotations=16, backbone="small", input_zoom=2, precision="auto",
                                                  rotation_chunk=16)),
}


def get_profile(name: str) -> Profile:
    """The profile called ``name``; ``ValueError`` lists the allowed names."""
    if name not in PROFILES:
        raise ValueError(f"unknown profile {name!r}; allowed: {', '.join(PROFILES)}")
    return PROFILES[name]
