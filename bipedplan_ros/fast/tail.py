# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The footholds beyond the horizon kept within the step limits of the adapted ones.

Only the horizon's footholds are solved for; after a push moved them, the walk's later
footholds (still the ones asked for) may lie farther from the last adapted one than a step
can reach. Each later foothold is taken as the one nearest to the foothold asked for
within the step limits of the one before it — the step increment in its step frame
clipped to the length and width limits — so the footsteps a plan lists are steps the
robot can take, and they return to the walk asked for as soon as the limits allow.
:func:`project_tail` is compiled (it runs at every replan, over up to ~100 steps);
:func:`project_tail_reference` is the same with numpy, one step at a time.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel, M, V


@kernel(f'void({V}, {M}, {V}, {V}, {V}, {M})')
def project_tail(prev: np.ndarray, nominal: np.ndarray, yaws: np.ndarray, signs: np.ndarray,
                 limits: np.ndarray, out: np.ndarray) -> None:
    """``out[j]``: the foothold nearest to ``nominal[j]`` within the limits of the one before.

    Heading ``yaws[j]``, side sign ``signs[j]`` (+1 left), within ``limits`` = (max step length,
    min width, max width) of ``out[j - 1]`` (of ``prev`` for j = 0).
    """
    px = prev[0]
    py = prev[1]
    length, w_min, w_max = limits[0], limits[1], limits[2]
    for j in range(nominal.shape[0]):
        c = math.cos(yaws[j])
        s = math.sin(yaws[j])
        dx = nominal[j, 0] - px
        dy = nominal[j, 1] - py
        ax = min(max(c * dx + s * dy, -length), length)            # R^T d, clipped
        lateral = min(max((c * dy - s * dx) * signs[j], w_min), w_max)
        ay = lateral * signs[j]
        px += c * ax - s * ay
        py += s * ax + c * ay
        out[j, 0] = px
        out[j, 1] = py


def project_tail_reference(prev: np.ndarray, nominal: np.ndarray, yaws: np.ndarray,
                           signs: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """:func:`project_tail` with numpy."""
    out = np.empty_like(nominal)
    last = np.asarray(prev, dtype=float)
    for j, (target, yaw, sign) in enumerate(zip(nominal, yaws, signs)):
        rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        step = rot.T @ (target - last)
        step[0] = np.clip(step[0], -limits[0], limits[0])
        step[1] = sign * np.clip(sign * step[1], limits[1], limits[2])
        last = last + rot @ step
        out[j] = last
    return out
