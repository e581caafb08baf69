"""Named size profiles: the paper's (224 x 224 heightmap from 640 x 480 cameras) and a fast one."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PROFILES", "Profile", "get_profile"]


@dataclass(frozen=True)
class Profile:
    """Heightmap pixels per side and camera ``(width, height)`` that go together."""

    name: str
    heightmap_size: int
    camera_image_size: tuple[int, int]


PROFILES: dict[str, Profile] = {
    "paper": Profile("paper", 224, (640, 480)),  # 2 mm per pixel, the paper's 224 x 224 top view
    "fast": Profile("fast", 112, (320, 240)),  # 4 mm per pixel, for CPUs
}


def get_profile(name: str) -> Profile:
    """The profile called ``name``; ``ValueError`` lists the allowed names."""
    if name not in PROFILES:
        raise ValueError(f"unknown profile {name!r}; allowed: {', '.join(PROFILES)}")
    return PROFILES[name]
