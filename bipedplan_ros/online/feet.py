# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Where each sole is planned to be: the schedule of a plan's swings, and its poses.

A plan's footsteps (free then later ones) alternate sides; step k's swing lifts off when
the ZMP transition before it has ended (the previous touchdown plus the double-support
window, as in the swing compensation) and lands at its touchdown, starting from the
foothold of its side before it (the foot on the ground, for the first of each side).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from ..core.footsteps import Footstep, LEFT, RIGHT, wrap_angle
from ..fast.feet import BUMP, foot_poses, QUINTIC, sole_poses

SIDES = (LEFT, RIGHT)
_last_starts: tuple = (None, None, np.zeros((2, 3)))    # the last soles and their poses
_last_signs: tuple = ((), np.zeros(0))                 # the last sides and their signs


def sole_starts(left: Footstep, right: Footstep) -> np.ndarray:
    """(x, y, yaw) of the left and the right sole (2, 3); the last array again for the same soles.

    (The soles on the ground change at touchdowns only; read only.)
    """
    global _last_starts
    last = _last_starts      # (one read and one write: planners in other threads see whole ones)
    if last[0] is not left or last[1] is not right:
        last = _last_starts = (left, right, np.array(
            [[*left.position, left.yaw], [*right.position, right.yaw]], dtype=float))
    return last[2]


def side_signs(sides: tuple[str, ...]) -> np.ndarray:
    """+1 left, -1 right, per side; the last call's array again for the same tuple (read only).

    (Every plan of a horizon has its sides as the same tuple: a walk's 100 footsteps took 4 us
    per plan.)
    """
    global _last_signs
    last = _last_signs       # (one read and one write: planners in other threads see whole ones)
    if last[0] is not sides:
        last = _last_signs = (sides, np.array([1.0 if side == LEFT else -1.0 for side in sides]))
    return last[1]


@dataclass(frozen=True)
class FootSchedule:
    """One sole's start pose (x, y, yaw) and its swings (lift-off, landing, end pose)."""

    start: np.ndarray       # (3,)
    lift: np.ndarray        # (K,) [s]
    land: np.ndarray        # (K,) [s]
    end: np.ndarray         # (K, 3)

    def poses(self, t: np.ndarray, apex: float) -> tuple[np.ndarray, np.ndarray]:
        """Poses (N, 4) x, y, z, yaw and in support (N,) bool at times ``t``."""
        out = np.empty((t.shape[0], 4))
        support = np.empty(t.shape[0])
        foot_poses(t, self.start, self.lift, self.land, self.end, QUINTIC, float(apex), BUMP,
                   support, out, np.empty(3))
        return out, support > 0.5


def schedules(feet: dict[str, Footstep], positions: np.ndarray, yaws: np.ndarray,
              touchdowns: np.ndarray, sides: tuple[str, ...], first_lift: float,
              window: float) -> dict[str, FootSchedule]:
    """The schedule of each side for the footsteps after the feet on the ground.

    The footsteps are positions (K, 2), yaws, touchdowns and sides, after the feet on the ground
    ``feet``; the first swing lifts off at ``first_lift`` (inf: not before its touchdown's window).
    """
    lifts: dict[str, list[float]] = {LEFT: [], RIGHT: []}
    lands: dict[str, list[float]] = {LEFT: [], RIGHT: []}
    ends: dict[str, list[list[float]]] = {LEFT: [], RIGHT: []}
    heading = {side: float(feet[side].yaw) for side in SIDES}
    previous = None
    for k, side in enumerate(sides):
        land = float(touchdowns[k])
        lift = first_lift if previous is None else previous + window
        lift = min(lift, land) if math.isfinite(lift) else land
        lifts[side].append(lift)
        lands[side].append(land)
        heading[side] += wrap_angle(float(yaws[k]) - heading[side])   # (the shorter turn)
        ends[side].append([float(positions[k, 0]), float(positions[k, 1]), heading[side]])
        previous = land
    return {side: FootSchedule(np.array([*feet[side].position, feet[side].yaw], dtype=float),
                               np.array(lifts[side]), np.array(lands[side]),
                               np.array(ends[side], dtype=float).reshape(-1, 3))
            for side in SIDES}


FOOT_KEYS = ('left_foot', 'right_foot', 'left_foot_yaw', 'right_foot_yaw', 'left_support',
             'right_support')


def foot_references(plan_schedules: dict[str, FootSchedule], t: np.ndarray,
                    apex: float) -> dict[str, np.ndarray]:
    """The soles at times ``t``.

    ``'<side>_foot'`` (N, 3) [m], ``'<side>_foot_yaw'`` (N,) [rad], ``'<side>_support'`` (N,) bool,
    for both sides.
    """
    out = {}
    for side in SIDES:
        poses, support = plan_schedules[side].poses(t, apex)
        out[f'{side}_foot'] = poses[:, :3]
        out[f'{side}_foot_yaw'] = poses[:, 3]
        out[f'{side}_support'] = support
    return out


class References(dict):
    """What :meth:`Plan.evaluate` returns.

    ``zmp``, ``com``, ``com_velocity``, ``dcm``, and, made when first read, the soles
    (:data:`FOOT_KEYS`).
    """

    __slots__ = ('_feet', '__weakref__')

    def __init__(self, values: dict, feet: object = None) -> None:
        super().__init__(values)
        self._feet = feet           # () -> the foot references, or None

    def __missing__(self, key: str) -> np.ndarray:
        if key not in FOOT_KEYS or self._feet is None:
            raise KeyError(key)
        self.update(self._feet())
        return dict.__getitem__(self, key)


class PlanFeet:
    """How a :class:`~bipedplan_ros.online.plan.Plan` gives its footsteps and its soles.

    Uses the plan's fields ``footsteps``, ``stance``, ``ground``, ``first_lift``, ``unit``,
    ``swing_height``, its arrays ``_feet``, ``_sides``, its cache ``_schedules`` (the soles on the
    ground and the footsteps as the kernel reads them) and its check of evaluation times
    ``_check_times``. The soles are :func:`schedules` and :func:`foot_references` in one compiled
    call (:func:`~bipedplan_ros.fast.feet.sole_poses`).
    """

    def footstep_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The footholds still to touch down as arrays.

        Positions (K, 2) [m], yaws (K,) [rad], touchdown times (K,) [s].
        """
        if self._feet is None:
            steps = self.footsteps
            self._feet = (np.array([s.position for s in steps], dtype=float).reshape(-1, 2),
                          np.array([s.yaw for s in steps], dtype=float),
                          np.array([s.touchdown_time for s in steps], dtype=float))
        return self._feet

    def footstep_sides(self) -> tuple[str, ...]:
        """The sides ('left', 'right') of the footholds still to touch down."""
        if self._sides is None:
            self._sides = tuple(s.side for s in self.footsteps)
        return self._sides

    def _sole_schedules(self) -> tuple:
        """The soles on the ground at t0 and the footsteps, as :func:`sole_poses` reads them.

        (start (2, 3), positions (K, 2), yaws (K,), touchdowns (K,), side signs (K,)); made once.
        ValueError as :meth:`feet`.
        """
        if self._schedules is None:
            ground = self.ground or {s.side: s for s in self.stance}
            missing = [side for side in SIDES if side not in ground]
            if missing:
                raise ValueError(f'no pose of the {missing[0]} sole at t0 for its references: '
                                 'a plan made during a swing needs ground (both soles by side, '
                                 'the swinging one where it lifted off)')
            xy, yaws, touchdowns = self.footstep_arrays()
            self._schedules = (
                sole_starts(ground[LEFT], ground[RIGHT]),
                np.ascontiguousarray(xy, dtype=float).reshape(-1, 2),
                np.ascontiguousarray(yaws, dtype=float),
                np.ascontiguousarray(touchdowns, dtype=float),
                side_signs(self.footstep_sides()))
        return self._schedules

    def feet(self, t: Any) -> dict[str, np.ndarray]:
        """The soles' planned poses at times ``t`` >= t0.

        ``left_foot``, ``right_foot`` (N, 3) [m], ``left_foot_yaw``, ``right_foot_yaw`` (N,) [rad]
        and ``left_support``, ``right_support`` (N,) bool — on the foothold in support, else
        swinging from lift-off to the adapted touchdown (:mod:`bipedplan_ros.online.feet`). Also in
        :meth:`evaluate`'s result, made when first read.

        Raises:
            ValueError: the plan knows one sole only (made by hand during a swing, without
                ``ground``), or a time before t0.
        """
        arr = np.asarray(t, dtype=float)
        flat = np.ascontiguousarray(arr.reshape(-1))
        self._check_times(flat)
        start, xy, yaws, touchdowns, signs = self._sole_schedules()
        poses = np.empty((2, flat.shape[0], 4))
        support = np.empty((2, flat.shape[0]))
        sole_poses(start, xy, yaws, touchdowns, signs, float(self.first_lift),
                   self.unit.d if self.unit else 0.0, flat, float(self.swing_height), QUINTIC,
                   BUMP, poses, support)
        held = support > 0.5
        out = {'left_foot': poses[0, :, :3], 'right_foot': poses[1, :, :3],
               'left_foot_yaw': poses[0, :, 3], 'right_foot_yaw': poses[1, :, 3],
               'left_support': held[0], 'right_support': held[1]}
        if arr.ndim == 1:
            return out
        return {k: v.reshape(arr.shape + v.shape[1:]) for k, v in out.items()}
