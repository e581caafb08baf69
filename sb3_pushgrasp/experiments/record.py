"""``sb3-pushgrasp record``: an MP4 of the greedy policy clearing a scene, the chosen action drawn.

On the left the arm and the table seen obliquely (``render_mode="rgb_array"``), a view every 0.1 s
of simulated time while each action runs; on the right the fused colour heightmap the action was
chosen from, seen from above, with the action drawn (:func:`~sb3_pushgrasp.experiments.topdown.draw_action`);
the caption names the action and what came of it. The writer is imageio with its FFmpeg plugin (the ``video`` extra).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import partial
from typing import Any

import cv2
import numpy as np

from sb3_pushgrasp.experiments.topdown import draw_action, top_down

__all__ = ["Frame", "compose_frames", "frame_strip", "play_greedy", "record", "record_model", "write_video"]

FRAME_HEIGHT = 360  # pixels: the render's height; the top view is this square
STEPS_PER_VIEW = 24  # physics steps between views: 0.1 s of simulated time, so 10 fps plays in real time
END_FRAMES = 10  # the last picture stays this many frames
CAPTION_HEIGHT = 48  # 48 + 360 = 408, a multiple of the encoder's 8-pixel blocks
VIDEO_EXTRA = "pip install 'sb3-pushgrasp[video]'  (imageio and imageio-ffmpeg)"


@dataclass(frozen=True)
class Frame:
    """One action of an episode (or its end): the oblique views while it ran, the colour heightmap
    it was chosen from, the action, and what came of it."""

    views: list[np.ndarray]  # each (360, 480, 3) uint8 RGB, oblique; the first is before the action
    color: np.ndarray  # (S, S, 3) uint8 RGB colour heightmap, indexed (row, col)
    caption: str
    action: tuple[str, int, int, float] | None  # primitive, row, col, angle (radians); None for the end


def _outcome(info: dict[str, Any]) -> str:
    if info["primitive"] == "grasp":
        result = "grasped" if info["grasp_success"] else "missed"
    else:
        result = f"changed {info['change_ratio']:.0%}"
    lost = f", {info['objects_out_step']} lost" if info.get("objects_out_step") else ""
    return f"{result}{lost}; {info['objects_grasped']}/{info['num_objects']} grasped"


def _append_view(views: list[np.ndarray], env: Any) -> None:
    views.append(env.render())


def play_greedy(model: Any, env: Any, seed: int, max_actions: int, steps_per_view: int = STEPS_PER_VIEW,
                memory: bool = True) -> Iterator[Frame]:
    """Greedy episode on ``env`` (a wrapped or bare :class:`PushGraspEnv` with ``render_mode="rgb_array"``),
    one :class:`Frame` per action and one for the end; at most ``max_actions`` actions, acting as
    the evaluation does (through a :class:`~sb3_pushgrasp.experiments.failure_memory.FailureMemory` unless
    ``memory=False``).

    :param steps_per_view: physics steps (1/240 s each) between the oblique views taken during an action.
    """
    from sb3_pushgrasp.experiments.failure_memory import GreedyActor

    base = env.unwrapped
    act = GreedyActor(model, env, memory)
    obs, info = env.reset(seed=seed)
    for step in range(1, max_actions + 1):
        views, color = [env.render()], base.heightmap.color
        action = act(obs)
        decoded = base.codec.decode(int(action))
        with base.world.watching(partial(_append_view, views, env), steps_per_view):
            obs, _, terminated, truncated, info = env.step(int(action))
        angle = base.codec.angle(decoded.rotation)
        caption = (f"action {step}: {decoded.primitive} at (row {decoded.row}, col {decoded.col}), "
                   f"{math.degrees(angle):.1f} deg -> {_outcome(info)}")
        yield Frame(views, color, caption, (decoded.primitive, decoded.row, decoded.col, angle))
        if terminated or truncated:
            break
    end = "table cleared" if info.get("objects_remaining", 1) == 0 else "episode ended"
    yield Frame([env.render()] * END_FRAMES, base.heightmap.color,
                f"{end}: {info.get('objects_grasped', 0)}/{info.get('num_objects', 0)} grasped", None)


def _top_view(frame: Frame, resolution: float, push_distance: float) -> np.ndarray:
    size = frame.color.shape[0]
    image = cv2.resize(top_down(frame.color), (FRAME_HEIGHT, FRAME_HEIGHT), interpolation=cv2.INTER_NEAREST)
    if frame.action is not None:
        primitive, row, col, angle = frame.action
        image = draw_action(image, primitive, row, col, angle, size, resolution, push_distance)
    font = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(image, "top view: +x ->, +y up", (6, 16), font, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    cv2.putText(image, "robot", (4, FRAME_HEIGHT // 2), font, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return image


def compose_frames(frame: Frame, resolution: float, push_distance: float) -> list[np.ndarray]:
    """Video frames of one :class:`Frame`, each ``(408, 840, 3)`` uint8 RGB: the caption over an
    oblique view (one per view) and the top view the action was chosen from."""
    top = _top_view(frame, resolution, push_distance)
    strip = np.full((CAPTION_HEIGHT, top.shape[1] + round(FRAME_HEIGHT * 4 / 3), 3), 255, dtype=np.uint8)
    cv2.putText(strip, frame.caption, (8, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    pictures = []
    for view in frame.views:
        view = cv2.resize(view, (strip.shape[1] - top.shape[1], FRAME_HEIGHT), interpolation=cv2.INTER_AREA)
        pictures.append(np.concatenate([strip, np.concatenate([view, top], axis=1)], axis=0))
    return pictures


def write_video(frames: list[np.ndarray], path: str, fps: float) -> None:
    """Write RGB frames as an H.264 MP4 with imageio's FFmpeg plugin (``ValueError`` naming the extra if absent)."""
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401  (the FFmpeg binary)
    except ImportError:
        raise ValueError(f"writing a video needs imageio and imageio-ffmpeg: {VIDEO_EXTRA}") from None
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        raise ValueError(f"cannot write {path!r}: folder {folder!r} does not exist or is not writable")
    with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=8) as writer:
        for image in frames:
            writer.append_data(image)


def record(model: Any, env: Any, output: str, seed: int = 0, max_actions: int = 60, fps: float = 10.0,
           on_frame: Callable[[Frame], None] | None = None) -> dict[str, Any]:
    """Play one greedy episode and write it to ``output`` (MP4); returns what happened.

    :param env: made with ``render_mode="rgb_array"``.
    :param on_frame: called with each frame as it is made (progress).
    """
    if isinstance(max_actions, bool) or not isinstance(max_actions, int) or max_actions < 1:
        raise ValueError(f"max_actions must be a positive integer, got {max_actions!r}")
    if not (isinstance(fps, (int, float)) and 0 < fps <= 60):
        raise ValueError(f"fps must be in (0, 60], got {fps!r}")
    base = env.unwrapped
    if getattr(base, "render_mode", None) != "rgb_array":
        raise ValueError("record needs an env made with render_mode='rgb_array'")
    resolution, push_distance = base.world.grid.resolution, base.push_distance
    frames, pictures, stills = [], [], []
    for frame in play_greedy(model, env, seed, max_actions):
        frames.append(frame)
        composed = compose_frames(frame, resolution, push_distance)
        pictures += composed
        stills.append(composed[len(composed) // 2])  # mid-action: the arm at work
        if on_frame is not None:
            on_frame(frame)
    write_video(pictures, output, fps)
    return {"output": output, "actions": len(frames) - 1, "summary": frames[-1].caption, "video_frames": len(pictures),
            "stills": stills}


def frame_strip(pictures: list[np.ndarray], count: int = 4) -> np.ndarray:
    """``count`` pictures evenly spread over a list (first and last included), stacked top to bottom."""
    picks = np.unique(np.linspace(0, len(pictures) - 1, min(count, len(pictures))).round().astype(int))
    return np.concatenate([pictures[k] for k in picks], axis=0)


def record_model(model_path: str, output: str, env_id: str | None = None, scenario: str | None = None,
                 seed: int = 0, max_actions: int = 60, fps: float = 10.0, strip: str | None = None,
                 device: str = "auto") -> dict[str, Any]:
    """Load a saved model, make its env (run.json) with ``render_mode="rgb_array"``, :func:`record`.

    :param strip: also write a PNG of four frames of the episode there.
    """
    from sb3_pushgrasp.experiments.evaluate import env_settings, load_model
    from sb3_pushgrasp.experiments.train import make_env

    env_id, kwargs = env_settings(model_path, env_id, scenario)
    env = make_env(env_id, {**kwargs, "render_mode": "rgb_array"})
    try:
        model = load_model(model_path, env, device=device)
        printer = _progress_printer(max_actions)
        result = record(model, env, output, seed, max_actions, fps, on_frame=printer)
    finally:
        env.close()
    if strip is not None and not cv2.imwrite(strip, frame_strip(result["stills"])[..., ::-1]):
        raise ValueError(f"cannot write {strip!r}")
    return {**result, "env_id": env_id}


def _progress_printer(max_actions: int) -> Callable[[Frame], None]:
    def show(frame: Frame) -> None:
        print(frame.caption if frame.action is None else f"[{max_actions} max] {frame.caption}", flush=True)
    return show
