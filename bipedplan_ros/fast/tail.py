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


#: [m] A foothold this close to the one asked for is taken as it (where the walk asked for is
#: reachable from it on, the rest of the tail is then the walk asked for).
ON_WALK = 1e-12


def tail_frames(yaws: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """(K, 3): each step's (cos yaw, sin yaw, side sign), what :func:`project_tail` reads.

    Fixed while the tail is (made once per horizon, not at every replan).
    """
    yaws = np.asarray(yaws, dtype=float)
    out = np.empty((yaws.shape[0], 3))
    out[:, 0] = np.cos(yaws)
    out[:, 1] = np.sin(yaws)
    out[:, 2] = signs
    return out


@kernel(f'int64({M}, {M}, {V})')
def reachable_from(nominal: np.ndarray, frames: np.ndarray, limits: np.ndarray) -> int:
    """The first index from which every step of the walk asked for is within the limits.

    Step j goes from ``nominal[j - 1]`` to ``nominal[j]``; "within" with a margin far above
    :data:`ON_WALK`. 1 when every step is (the first has no foothold before it here). Compiled
    (once per horizon, over up to ~100 steps); :func:`reachable_from_reference` with numpy.
    """
    margin = 1e-9
    length, w_min, w_max = limits[0] - margin, limits[1] + margin, limits[2] - margin
    for j in range(nominal.shape[0] - 1, 0, -1):        # (the last step outside decides)
        dx = nominal[j, 0] - nominal[j - 1, 0]
        dy = nominal[j, 1] - nominal[j - 1, 1]
        c = frames[j, 0]
        s = frames[j, 1]
        along = c * dx + s * dy
        lateral = (c * dy - s * dx) * frames[j, 2]
        if not (abs(along) < length and lateral > w_min and lateral < w_max):
            return j + 1
    return 1


def reachable_from_reference(nominal: np.ndarray, frames: np.ndarray, limits: np.ndarray) -> int:
    """:func:`reachable_from` with numpy."""
    if nominal.shape[0] < 2:
        return 1
    d = np.diff(nominal, axis=0)
    c, s, sign = frames[1:, 0], frames[1:, 1], frames[1:, 2]
    along = c * d[:, 0] + s * d[:, 1]
    lateral = (c * d[:, 1] - s * d[:, 0]) * sign
    margin = 1e-9
    inside = ((np.abs(along) < limits[0] - margin) & (lateral > limits[1] + margin)
              & (lateral < limits[2] - margin))
    outside = np.flatnonzero(~inside)
    return int(outside[-1]) + 2 if outside.size else 1


@kernel(f'void({V}, {M}, {M}, {V}, int64, {M})')
def project_tail(prev: np.ndarray, nominal: np.ndarray, frames: np.ndarray, limits: np.ndarray,
                 settled: int, out: np.ndarray) -> None:
    """``out[j]``: the foothold nearest to ``nominal[j]`` within the limits of the one before.

    Heading and side of step j in ``frames[j]`` (:func:`tail_frames`: cos, sin of its yaw, side
    sign +1 left), within ``limits`` = (max step length, min width, max width) of ``out[j - 1]``
    (of ``prev`` for j = 0). From index ``settled`` on (:func:`reachable_from`) the walk asked
    for is within the limits: once a foothold is back on it, the rest is copied.
    """
    px = prev[0]
    py = prev[1]
    length, w_min, w_max = limits[0], limits[1], limits[2]
    k = nominal.shape[0]
    for j in range(k):
        c = frames[j, 0]
        s = frames[j, 1]
        sign = frames[j, 2]
        dx = nominal[j, 0] - px
        dy = nominal[j, 1] - py
        ax = min(max(c * dx + s * dy, -length), length)            # R^T d, clipped
        lateral = min(max((c * dy - s * dx) * sign, w_min), w_max)
        ay = lateral * sign
        px += c * ax - s * ay
        py += s * ax + c * ay
        out[j, 0] = px
        out[j, 1] = py
        if (j + 1 >= settled and abs(px - nominal[j, 0]) <= ON_WALK
                and abs(py - nominal[j, 1]) <= ON_WALK):
            out[j + 1:] = nominal[j + 1:]
            return


def project_tail_reference(prev: np.ndarray, nominal: np.ndarray, yaws: np.ndarray,
                           signs: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """:func:`project_tail` with numpy, from the yaws and side signs."""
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
