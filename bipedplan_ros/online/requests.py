# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What the user asked the planner for: a goal pose or explicit footholds.

A request waits here until the next replan makes it the walk (or, when starting now would
not keep the CoM bounded, until a later one). The goal itself is remembered after that: a
walk that a push carried away from it walks on to it, a few times at most.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .params import PlannerParams
from .walk import mid_point, stance_for, Walk
from ..core.constants import MAX_GOAL_DISTANCE
from ..core.footsteps import (check_pose, Footstep, LEFT, nominal_footsteps, other_side, rotation,
                              side_sign)
from ..exceptions import InvalidInput

MAX_FOOTSTEPS = 200      # longest explicit footstep list accepted
GOAL_TOLERANCE = 0.03    # [m] a walk that ends farther from its goal walks on to it
# ... and this close when the planner identifies the robot's natural frequency: a walk on to
# the goal from standing then lands where it is asked to (on a robot whose omega is off, the
# sway of its weight shifts moves its two steps by centimetres, and walking on does not help).
IDENTIFIED_GOAL_TOLERANCE = 0.015
MAX_GOAL_RETRIES = 3     # times a walk is restarted towards the same goal

Goal = tuple[float, float, float]
Steps = tuple[np.ndarray, np.ndarray]


class Requests:
    """The pending request (goal or footholds) and the goal the walk is heading to."""

    def __init__(self) -> None:
        self.pending_goal: Goal | None = None
        self.pending_steps: Steps | None = None
        self.goal: Goal | None = None          # the goal of the walk (kept for retries)
        self.goal_retries = 0
        self.tolerance = GOAL_TOLERANCE        # [m] how close a walk must end to its goal

    @property
    def pending(self) -> bool:
        """A goal or footholds wait to become the walk."""
        return self.pending_goal is not None or self.pending_steps is not None

    def set_goal(self, x: float, y: float, yaw: float,
                 feet: dict[str, Footstep] | None) -> None:
        """Ask to walk to ``(x, y, yaw)`` [m, m, rad] (see :meth:`Planner.set_goal`)."""
        x, y, yaw = check_pose(x, y, yaw)
        if feet is not None:
            mid = mid_point(feet)
            dist = float(np.hypot(x - mid[0], y - mid[1]))
            if dist > MAX_GOAL_DISTANCE:
                raise InvalidInput(f'goal ({x:.3g}, {y:.3g}) is {dist:.3g} m away, beyond '
                                   f'the {MAX_GOAL_DISTANCE:g} m the planner accepts')
        self.pending_goal = (x, y, yaw)
        self.goal = (x, y, yaw)
        self.goal_retries = 0
        self.pending_steps = None

    def set_footsteps(self, positions: Any, yaws: Any, feet: dict[str, Footstep] | None,
                      params: PlannerParams) -> list[str]:
        """Ask to walk on explicit footholds (see :meth:`Planner.set_footsteps`)."""
        pos, yaw = _checked_footholds(positions, yaws)
        if feet is not None:
            far = float(np.max(np.hypot(*(pos - mid_point(feet)).T)))
            if far > MAX_GOAL_DISTANCE:
                raise InvalidInput(f'a footstep is {far:.3g} m away, beyond the '
                                   f'{MAX_GOAL_DISTANCE:g} m the planner accepts')
        self.pending_steps = (pos.copy(), yaw.copy())
        self.pending_goal = None
        self.goal = None
        return limit_notices(pos, yaw, feet, params)

    def clear(self) -> None:
        """Drop the pending request and the goal."""
        self.pending_goal = None
        self.pending_steps = None
        self.goal = None

    def take(self) -> tuple[Goal | None, Steps | None]:
        """The pending request, no longer pending."""
        out = (self.pending_goal, self.pending_steps)
        self.pending_goal = self.pending_steps = None
        return out

    def put_back(self, request: tuple[Goal | None, Steps | None]) -> None:
        """Make ``request`` (from :meth:`take`) pending again."""
        self.pending_goal, self.pending_steps = request

    def goal_far(self, feet: dict[str, Footstep]) -> bool:
        """Standing, away from the remembered goal, with retries left (else forget it)."""
        far = self.would_retry(feet)
        if not far:
            self.goal = None
        return far

    def would_retry(self, feet: dict[str, Footstep]) -> bool:
        """:meth:`goal_far` on ``feet``, changing nothing."""
        if self.goal is None:
            return False
        mid = mid_point(feet)
        return (bool(np.hypot(self.goal[0] - mid[0], self.goal[1] - mid[1]) > self.tolerance)
                and self.goal_retries < MAX_GOAL_RETRIES)


def _checked_footholds(positions: Any, yaws: Any) -> tuple[np.ndarray, np.ndarray]:
    """``positions`` (N, 2) and ``yaws`` (N,) as finite arrays, or :class:`InvalidInput`."""
    try:
        pos = np.asarray(positions, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidInput(f'footstep positions are not numbers: {err}') from None
    if pos.ndim != 2 or pos.shape[1] != 2 or pos.shape[0] == 0:
        raise InvalidInput(f'footstep positions must have shape (N, 2), N >= 1, '
                           f'got {pos.shape}')
    if pos.shape[0] > MAX_FOOTSTEPS:
        raise InvalidInput(f'{pos.shape[0]} footsteps exceed the {MAX_FOOTSTEPS} accepted')
    try:
        yaw = np.zeros(pos.shape[0]) if yaws is None else np.asarray(yaws, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidInput(f'footstep yaws are not numbers: {err}') from None
    if yaw.shape != (pos.shape[0],):
        raise InvalidInput(f'footstep yaws must have shape ({pos.shape[0]},), '
                           f'got {yaw.shape}')
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(yaw))):
        raise InvalidInput('footstep positions and yaws must be finite')
    return pos, yaw


def limit_notices(pos: np.ndarray, yaw: np.ndarray, feet: dict[str, Footstep] | None,
                  params: PlannerParams) -> list[str]:
    """One sentence per foothold of an explicit list that the step limits will move."""
    if feet is None:
        return []
    p = params
    _, swing = stance_for(feet, pos[0] - mid_point(feet))
    side = swing.side
    prev = feet[other_side(side)].position
    notices = []
    for k, (xy, heading) in enumerate(zip(pos, yaw)):
        step = rotation(float(heading)).T @ (xy - prev)
        lateral = step[1] * side_sign(side)
        if abs(step[0]) > p.max_step_length + 1e-9:
            notices.append(f'foothold {k} is {abs(step[0]):.3f} m ahead of the previous '
                           f'one, beyond max_step_length {p.max_step_length:g} m')
        if lateral < p.min_step_width - 1e-9:
            what = 'crosses the other foot' if lateral < 0.0 else 'is too narrow'
            notices.append(f'foothold {k} ({side}) {what}: width {lateral:.3f} m, below '
                           f'min_step_width {p.min_step_width:g} m')
        elif lateral > p.max_step_width + 1e-9:
            notices.append(f'foothold {k} ({side}) is {lateral:.3f} m wide, beyond '
                           f'max_step_width {p.max_step_width:g} m')
        prev = xy
        side = other_side(side)
    return notices


def requested_steps(goal: Goal | None, steps: Steps | None, walk: Walk, t: float,
                    feet: dict[str, Footstep], x_u: np.ndarray,
                    params: PlannerParams) -> tuple[Footstep, Footstep, list[Footstep]]:
    """(stance, swing, nominal footholds) of the walk a request asks for at ``t``.

    Walking already, the sides continue from the last transition begun. From rest, the
    foot on the side of the motion swings first — for a goal from an off-centre rest, the
    foot on the capture point's side.
    """
    p = params
    fixed = [e for e in walk if e.time <= t or e.shift]
    last = fixed[-1].foot if fixed else None
    mid = mid_point(feet)
    if last is not None:
        stance, swing = feet[last.side], feet[other_side(last.side)]
    if goal is not None:
        if last is None:
            lean = rotation(feet[LEFT].yaw).T @ (x_u - mid)
            off_centre = abs(float(lean[1])) > 0.25 * p.nominal_step_width
            toward = np.array(goal[:2]) - mid
            stance, swing = stance_for(feet, x_u - mid if off_centre else toward)
        lateral = max(0.8 * min(p.max_step_width - p.nominal_step_width,
                                p.nominal_step_width - p.min_step_width), 0.02)
        nominal = nominal_footsteps(stance, swing, goal, max(p.nominal_step_length, 0.01),
                                    p.nominal_step_width, lateral)
        return stance, swing, nominal
    pos, yaws = steps
    if last is None:
        stance, swing = stance_for(feet, pos[0] - mid)
    side = swing.side
    nominal = []
    for xy, yaw in zip(pos, yaws):
        nominal.append(Footstep(xy, float(yaw), side, math.nan))
        side = other_side(side)
    return stance, swing, nominal
