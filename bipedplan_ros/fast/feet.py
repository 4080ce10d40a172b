# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The soles' planned poses: on a foothold in support, a swing between footholds.

One foot's schedule is a start pose and its swings in time order: swing k lifts off at
``lift[k]``, lands at ``land[k]`` on ``end[k]``, starting from the foothold before it (the
start pose for the first). During a swing, with :math:`s` the swing's phase, the sole moves
horizontally along the rest-to-rest quintic of Fig. 5 (24) and its yaw with it, at the
height of the smooth bump (apex at mid-swing) — the profiles of
:mod:`bipedplan_ros.core.basis` that the swing compensation (21)–(24) uses.
:func:`foot_poses` is compiled, and :func:`sole_poses` makes both feet's schedules from a
plan's footsteps and their poses in one compiled call (it runs at every replan for the foot
references); :func:`foot_poses_reference` is the same with numpy.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel, M, T, V
from ..core.basis import bump_coefficients, quintic_coefficients

QUINTIC = np.ascontiguousarray(quintic_coefficients(1.0), dtype=float)   # q(s), s in [0, 1]
BUMP = np.ascontiguousarray(bump_coefficients(1.0, 1.0), dtype=float)    # z(s) / apex


@kernel(f'void({V}, {V}, {V}, {V}, {M}, {V}, float64, {V}, {V}, {M}, {V})')
def foot_poses(t: np.ndarray, start: np.ndarray, lift: np.ndarray, land: np.ndarray,
               end: np.ndarray, quintic: np.ndarray, apex: float, bump: np.ndarray,
               support: np.ndarray, out: np.ndarray, scratch: np.ndarray) -> None:
    """A foot's poses (x, y, z, yaw) and support at times ``t`` (N,).

    The poses go into ``out`` (N, 4) and 1.0 / 0.0 for in support / swinging into ``support`` (N,),
    for a foot starting at ``start`` (x, y, yaw) whose swing k (``lift``, ``land`` (K,)) ends at
    ``end[k]`` (x, y, yaw); ``quintic`` and ``bump`` are the ascending coefficients of the profiles
    on [0, 1]; ``scratch`` (3,).
    """
    for i in range(t.shape[0]):
        ti = t[i]
        scratch[0] = start[0]
        scratch[1] = start[1]
        scratch[2] = start[2]
        moving = -1
        for k in range(lift.shape[0]):
            if ti >= land[k]:
                scratch[0] = end[k, 0]
                scratch[1] = end[k, 1]
                scratch[2] = end[k, 2]
            elif ti > lift[k]:
                moving = k
                break
            else:
                break
        if moving < 0:
            out[i, 0] = scratch[0]
            out[i, 1] = scratch[1]
            out[i, 2] = 0.0
            out[i, 3] = scratch[2]
            support[i] = 1.0
            continue
        s = (ti - lift[moving]) / (land[moving] - lift[moving])
        q = 0.0
        for j in range(quintic.shape[0] - 1, -1, -1):
            q = q * s + quintic[j]
        z = 0.0
        for j in range(bump.shape[0] - 1, -1, -1):
            z = z * s + bump[j]
        out[i, 0] = scratch[0] + (end[moving, 0] - scratch[0]) * q
        out[i, 1] = scratch[1] + (end[moving, 1] - scratch[1]) * q
        out[i, 2] = apex * z
        out[i, 3] = scratch[2] + (end[moving, 2] - scratch[2]) * q
        support[i] = 0.0


@kernel(f'void({M}, {M}, {V}, {V}, {V}, float64, float64, {V}, float64, {V}, {V}, {T}, {M})')
def sole_poses(ground: np.ndarray, xy: np.ndarray, yaws: np.ndarray, touchdowns: np.ndarray,
               signs: np.ndarray, first_lift: float, window: float, t: np.ndarray, apex: float,
               quintic: np.ndarray, bump: np.ndarray, out: np.ndarray,
               support: np.ndarray) -> None:
    """Both soles' poses at times ``t`` (N,) straight from a plan's footsteps, in one call.

    ``ground`` (2, 3): the left and the right sole (x, y, yaw) on the ground at the plan's start;
    footstep k at ``xy[k]``, heading ``yaws[k]``, touching down at ``touchdowns[k]``, on the side
    of ``signs[k]`` (+1 left). Its swing lifts off at ``first_lift`` (k = 0) or ``window`` after
    the touchdown before it, not after its own, and turns the shorter way. ``out`` (2, N, 4) gets
    x, y, z, yaw and ``support`` (2, N) 1.0 / 0.0 for in support / swinging, left then right:
    :func:`~bipedplan_ros.online.feet.schedules` then :func:`foot_poses` for each side. Only the
    swings that lift off by the last time are read (a swing lifts off after the touchdown before
    it): a walk lists every step to its goal, a plan is sampled over its horizon.
    """
    t_max = -math.inf
    for i in range(t.shape[0]):
        t_max = max(t_max, t[i])
    k_all = 0                      # the swings that lift off by t_max: up to the first after it
    while k_all < touchdowns.shape[0] and (k_all == 0 or touchdowns[k_all - 1] <= t_max):
        k_all += 1
    lift = np.empty(k_all)
    land = np.empty(k_all)
    end = np.empty((k_all, 3))
    scratch = np.empty(3)
    for side in range(2):
        sign = 1.0 if side == 0 else -1.0
        heading = ground[side, 2]
        count = 0
        previous = math.nan
        for k in range(k_all):
            if signs[k] == sign:
                up = first_lift if k == 0 else previous + window
                lift[count] = min(up, touchdowns[k]) if math.isfinite(up) else touchdowns[k]
                land[count] = touchdowns[k]
                heading += (yaws[k] - heading + math.pi) % (2.0 * math.pi) - math.pi
                end[count, 0] = xy[k, 0]
                end[count, 1] = xy[k, 1]
                end[count, 2] = heading
                count += 1
            previous = touchdowns[k]
        foot_poses(t, ground[side], lift[:count], land[:count], end[:count], quintic, apex,
                   bump, support[side], out[side], scratch)


def foot_poses_reference(t: np.ndarray, start: np.ndarray, lift: np.ndarray, land: np.ndarray,
                         end: np.ndarray, apex: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`foot_poses` with numpy: ``(poses (N, 4), in support (N,) bool)``."""
    poses = np.tile(np.append(start[:2], [0.0, start[2]]), (len(t), 1))
    support = np.ones(len(t), dtype=bool)
    before = np.asarray(start, dtype=float)
    for k in range(len(lift)):
        after = end[k]
        swinging = (t > lift[k]) & (t < land[k])
        s = (t[swinging] - lift[k]) / (land[k] - lift[k])
        q = np.polynomial.polynomial.polyval(s, QUINTIC)
        poses[swinging, :2] = before[:2] + np.outer(q, after[:2] - before[:2])
        poses[swinging, 2] = apex * np.polynomial.polynomial.polyval(s, BUMP)
        poses[swinging, 3] = before[2] + q * (after[2] - before[2])
        support[swinging] = False
        landed = t >= land[k]
        poses[landed] = np.append(after[:2], [0.0, after[2]])
        before = after
    return poses, support
