# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bringup --video``: whether the run can be filmed here, and how long the robot needs.

The humanoid films itself (``humanoid_sim``'s ``video`` parameter): it keeps the state of
each frame during the run and renders and writes them when it stops, which takes a while,
so bringup gives it :func:`stop_grace` more seconds to stop. Offscreen rendering needs
OpenGL without a display: bringup sets ``MUJOCO_GL=egl`` for its processes unless it is
set already. Where filming is impossible (the LIP robot, no OpenGL, .mp4 without imageio)
:func:`video_problem` says why, and the run goes on without a video.
"""

from __future__ import annotations

import importlib.util
import os

#: [s] per frame the humanoid renders and writes when it stops (a software renderer,
#: about five times what it measured), and what it needs besides.
SECONDS_PER_FRAME = 0.25
BASE_GRACE = 10.0
FPS = 25.0


def video_problem(path: str, robot: str) -> str | None:
    """Why the run cannot be filmed into ``path`` with ``robot``, or None if it can."""
    if robot != 'humanoid':
        return 'the LIP robot has no body to film (--robot humanoid has)'
    if path.lower().endswith('.mp4') and (importlib.util.find_spec('imageio') is None
                                          or importlib.util.find_spec('imageio_ffmpeg') is None):
        return '.mp4 needs imageio and imageio-ffmpeg (pip install imageio[ffmpeg]); try .gif'
    os.environ.setdefault('MUJOCO_GL', 'egl')
    from ...humanoid.model import load_biped
    from ...humanoid.video import rendering_problem

    return rendering_problem(load_biped().model)


def stop_grace(duration: float) -> float:
    """More seconds [s] the humanoid gets to stop after filming ``duration`` seconds."""
    return BASE_GRACE + SECONDS_PER_FRAME * FPS * duration
