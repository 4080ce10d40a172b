# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""bipedplan in closed loop with an ideal LIP robot, the set-up of the timing and push runs."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .settings import CONTROL_DT


class LipLoop:
    """bipedplan in closed loop with an ideal LIP robot: replan every ``dt`` from the state.

    Between replans the robot follows the plan exactly (its closed-form CoM), so the only
    disturbances are the pushes applied to :attr:`vel`.
    """

    def __init__(self, planner: Any, dt: float = CONTROL_DT) -> None:
        self.planner = planner
        self.dt = dt
        self.t = 0.0
        self.pos = np.zeros(2)
        self.vel = np.zeros(2)
        self.plan = None
        self._next = np.zeros(1)

    def step(self, timed: Callable[[Any], Any] | None = None) -> Any:
        """Replan from the state (through ``timed`` when given), advance by ``dt``; the plan."""
        if timed is None:
            plan = self.planner.replan(self.t, self.pos, self.vel)
        else:
            plan = timed(self)
        self._next[0] = self.t + self.dt
        out = plan.evaluate(self._next.copy())
        self.pos = np.array(out['com'][0])
        self.vel = np.array(out['com_velocity'][0])
        self.t += self.dt
        self.plan = plan
        return plan
