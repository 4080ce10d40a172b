# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Offscreen video of the biped: frames from MuJoCo's renderer, written as GIF or MP4.

Rendering needs OpenGL without a display: set ``MUJOCO_GL=egl`` (or ``osmesa``) before
MuJoCo is imported. :func:`rendering_problem` says why rendering is impossible (None when
it works), so a caller can report it and go on without a video. GIF is written with Pillow
(a matplotlib dependency); MP4 needs ``imageio`` with its ffmpeg plugin.

:class:`VideoRecorder` keeps the configuration of each frame during a run and renders them
when it writes the video, so filming costs a control loop only a copy per frame (a
software renderer takes tens of milliseconds a frame). Shadows are off: with them Mesa's
software renderer took ~150 ms a frame here, without ~30-45 ms.

``python -m bipedplan_ros.humanoid.video shrink IN.gif OUT.gif`` makes a small GIF of a
longer one (fewer frames, pixels and colours), for the README.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
import sys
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


def _gif(frames: list[np.ndarray], path: Path, fps: float, colors: int) -> None:
    """Write ``frames`` as a GIF with one palette, made from eight frames spread over them.

    With one palette the pixels that do not change keep their index from frame to frame,
    so Pillow writes each frame as the rectangle that changed: a fixed camera's video is
    mostly the robot. (Pillow merges a frame equal to the one before into it, lengthening
    that one's duration: the same video, fewer frames.)
    """
    from PIL import Image

    picks = np.linspace(0, len(frames) - 1, min(8, len(frames))).round().astype(int)
    sample = np.concatenate([frames[k] for k in sorted(set(picks))])
    palette = Image.fromarray(sample).quantize(colors=colors)
    images = [Image.fromarray(frame).quantize(palette=palette, dither=Image.Dither.NONE)
              for frame in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000 / fps),
                   loop=0, optimize=True)


def write_video(frames: list[np.ndarray], path: str | Path, fps: float = FPS,
                colors: int = 128) -> Path:
    """Write RGB frames (H, W, 3) uint8 to ``path``: .gif (Pillow) or .mp4 (imageio).

    ``colors``: the GIF's palette size.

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
        _gif(frames, path, fps, colors)
    elif suffix == '.mp4':
        import imageio.v3 as iio

        iio.imwrite(path, np.stack(frames), fps=fps)
    else:
        raise ValueError(f'video must be .gif or .mp4, got {path.name!r}')
    return path


def overview_camera(torso: np.ndarray) -> mujoco.MjvCamera:
    """A fixed camera that sees the whole path of the torso (N, 3) [m] from its right side.

    It looks at the middle of the path's bounding box, across the path's direction (from
    its right, a little ahead), from far enough to see it all.
    """
    low, high = torso[:, :2].min(axis=0), torso[:, :2].max(axis=0)
    extent = float(np.linalg.norm(high - low))
    heading = torso[-1, :2] - torso[0, :2]
    along = math.degrees(math.atan2(heading[1], heading[0])) if extent > 0.2 else 25.0
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = [*(0.5 * (low + high)), 0.5]
    camera.distance = 3.2 + 1.1 * extent
    camera.azimuth, camera.elevation = along + 110.0, -15.0
    return camera


class VideoRecorder:
    """Frames of a simulation, ``fps`` a second, from a fixed or a following camera.

    Args:
        biped: The :class:`~bipedplan_ros.humanoid.model.Biped`.
        fps: Frames per simulated second.
        width, height: Frame size [px].
        camera: ``'overview'``, fixed on the torso's whole path (:func:`overview_camera`),
            or ``'track'``, following the torso.
    """

    def __init__(self, biped: Any, fps: float = FPS, width: int = WIDTH,
                 height: int = HEIGHT, camera: str = 'overview') -> None:
        if camera not in ('overview', 'track'):
            raise ValueError(f"camera must be 'overview' or 'track', not {camera!r}")
        self.fps = float(fps)
        self.configurations: list[np.ndarray] = []     # qpos of each frame
        self.torso: list[np.ndarray] = []              # the torso's position at each
        self.camera = camera
        self._model = biped.model
        self._root = biped.root_body
        self._size = (width, height)
        self._next = 0.0

    def __len__(self) -> int:
        """The number of frames taken."""
        return len(self.configurations)

    def capture(self, data: mujoco.MjData) -> None:
        """Take a frame (its configuration) if one is due at ``data.time``."""
        if data.time + 1e-9 < self._next:
            return
        self.configurations.append(data.qpos.copy())
        self.torso.append(data.xpos[self._root].copy())
        self._next = data.time + 1.0 / self.fps

    def render(self) -> list[np.ndarray]:
        """The frames (H, W, 3) uint8, rendered now."""
        width, height = self._size
        renderer = mujoco.Renderer(self._model, height, width)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        if self.camera == 'overview':
            camera = overview_camera(np.array(self.torso))
        else:
            camera = mujoco.MjvCamera()
            camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            camera.trackbodyid = self._root
            camera.distance, camera.azimuth, camera.elevation = 3.2, 135.0, -15.0
        data = mujoco.MjData(self._model)
        frames = []
        try:
            for qpos in self.configurations:
                data.qpos[:] = qpos
                mujoco.mj_forward(self._model, data)
                renderer.update_scene(data, camera=camera)
                frames.append(renderer.render().copy())
        finally:
            renderer.close()
        return frames

    def save(self, path: str | Path) -> Path:
        """Render the frames so far and write them (:func:`write_video`); return the path."""
        return write_video(self.render(), path, self.fps)

    def close(self) -> None:
        """Drop the frames taken."""
        self.configurations.clear()
        self.torso.clear()


class NodeVideo(VideoRecorder):
    """A :class:`VideoRecorder` bound to the file it writes when the run ends.

    Args:
        path: The .gif or .mp4 to write.
        biped: The model filmed.
    """

    def __init__(self, path: str | Path, biped: Any) -> None:
        super().__init__(biped)
        self.path = Path(path)

    @classmethod
    def start(cls, path: str | Path, biped: Any, warn: Any) -> NodeVideo | None:
        """A recorder for ``path``, or None after ``warn('no video: why')`` if it cannot be."""
        problem = rendering_problem(biped.model)
        if problem is None and str(path).lower().endswith('.mp4'):
            try:
                import imageio.v3  # noqa: F401 - only whether it is there
            except ImportError:
                problem = '.mp4 needs imageio with its ffmpeg plugin'
        if problem:
            warn(f'no video: {problem}')
            return None
        return cls(path, biped)

    def finish(self) -> str:
        """Render and write the frames taken; what was done, as a sentence."""
        frames = len(self)
        if not frames:
            return 'no video: no frame was taken'
        try:
            path = self.save(self.path)
        except (ImportError, OSError, RuntimeError, ValueError) as error:
            return f'no video: {type(error).__name__}: {error}'
        finally:
            self.close()
        return f'video: {path} ({frames} frames)'


def shrink_gif(source: str | Path, target: str | Path, width: int = 320, fps: float = 10.0,
               colors: int = 64, seconds: float | None = None) -> Path:
    """Write a smaller copy of the GIF ``source``: ``width`` px wide, ``fps``, ``colors``.

    Frames are dropped to the new rate (and after ``seconds`` if given); each keeps the
    source's aspect ratio; one palette for all (:func:`write_video`).
    """
    from PIL import Image, ImageSequence

    with Image.open(source) as gif:
        period = gif.info.get('duration', 40) / 1000.0
        frames, due = [], 0.0
        for k, frame in enumerate(ImageSequence.Iterator(gif)):
            t = k * period
            if seconds is not None and t >= seconds:
                break
            if t + 1e-9 < due:
                continue
            due += 1.0 / fps
            rgb = frame.convert('RGB')
            height = round(rgb.height * width / rgb.width)
            frames.append(np.asarray(rgb.resize((width, height), Image.LANCZOS)))
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    _gif(frames, target, fps, colors)
    return target


def main(argv: list[str] | None = None) -> int:
    """``python -m bipedplan_ros.humanoid.video shrink IN.gif OUT.gif [options]``."""
    parser = argparse.ArgumentParser(prog='python -m bipedplan_ros.humanoid.video',
                                     description='Make a small GIF of a longer one.')
    parser.add_argument('command', choices=['shrink'])
    parser.add_argument('source')
    parser.add_argument('target')
    parser.add_argument('--width', type=int, default=320, help='[px] (default 320)')
    parser.add_argument('--fps', type=float, default=10.0, help='frames a second (default 10)')
    parser.add_argument('--colors', type=int, default=64, help='palette size (default 64)')
    parser.add_argument('--seconds', type=float, help='only the first seconds')
    args = parser.parse_args(argv)
    path = shrink_gif(args.source, args.target, args.width, args.fps, args.colors, args.seconds)
    print(f'{path} ({path.stat().st_size / 1024:.0f} KiB)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
