# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Offscreen video of the biped: frames from MuJoCo's renderer, written as GIF or MP4.

Rendering needs OpenGL without a display: set ``MUJOCO_GL=egl`` (or ``osmesa``) before
MuJoCo is imported. :func:`rendering_problem` says why rendering is impossible (None when
it works), so a caller can report it and go on without a video. GIF is written with Pillow
(a matplotlib dependency); MP4 needs ``imageio`` with its ffmpeg plugin.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco
import numpy as np

FPS = 25             # [1/s] frames per second of the video
WIDTH, HEIGHT = 480, 360


def rendering_problem(model: mujoco.MjModel) -> str | None:
    """Why ``model`` cannot be rendered offscreen here, or None if it can."""
    try:
        renderer = mujoco.Renderer(model, 16, 16)
    except Exception as error:  # noqa: BLE001 - any GL failure: report it, go on
        return (f'no offscreen OpenGL ({type(error).__name__}: {error}); set MUJOCO_GL=egl '
                'or osmesa where they exist')
    renderer.close()
    return None


def write_video(frames: list[np.ndarray], path: str | Path, fps: float = FPS) -> Path:
    """Write RGB frames (H, W, 3) uint8 to ``path``: .gif (Pillow) or .mp4 (imageio).

    Raises:
        ValueError: no frames, or another suffix.
        ImportError: .mp4 without imageio and its ffmpeg plugin.
    """
    path = Path(path)
    if not frames:
        raise ValueError('no frames to write')
    suffix = path.suffix.lower()
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == '.gif':
        from PIL import Image

        images = [Image.fromarray(frame).quantize(colors=128) for frame in frames]
        images[0].save(path, save_all=True, append_images=images[1:],
                       duration=round(1000 / fps), loop=0)
    elif suffix == '.mp4':
        import imageio.v3 as iio

        iio.imwrite(path, np.stack(frames), fps=fps)
    else:
        raise ValueError(f'video must be .gif or .mp4, got {path.name!r}')
    return path


class VideoRecorder:
    """Frames of a simulation from a camera following the torso, ``fps`` a second.

    Args:
        biped: The :class:`~bipedplan_ros.humanoid.model.Biped`.
        fps: Frames per simulated second.
        width, height: Frame size [px].
    """

    def __init__(self, biped: Any, fps: float = FPS, width: int = WIDTH,
                 height: int = HEIGHT) -> None:
        self.fps = float(fps)
        self.frames: list[np.ndarray] = []
        self._renderer = mujoco.Renderer(biped.model, height, width)
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        camera.trackbodyid = biped.root_body
        camera.distance, camera.azimuth, camera.elevation = 3.2, 135.0, -15.0
        self._camera = camera
        self._next = 0.0

    def capture(self, data: mujoco.MjData) -> None:
        """Take a frame if one is due at ``data.time``."""
        if data.time + 1e-9 < self._next:
            return
        self._renderer.update_scene(data, camera=self._camera)
        self.frames.append(self._renderer.render().copy())
        self._next = data.time + 1.0 / self.fps

    def save(self, path: str | Path) -> Path:
        """Write the frames so far (:func:`write_video`) and return the path."""
        return write_video(self.frames, path, self.fps)

    def close(self) -> None:
        """Free the renderer."""
        self._renderer.close()
