# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Standing balance: hold the capture point with the ankles, bring the CoM back between the feet.

The ZMP rests at ``mid + R a`` now and moves (the ZMP basis) to ``mid + R b`` one step
duration later, both inside the rectangle of the two footprints; ``b`` is weighted far more
than ``a``, so the ZMP goes beyond the capture point just enough to carry the CoM back
towards the middle. Not capturable when the capture point is outside the feet: the planner
then steps.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .horizon import double_support
from .parametric import ParametricBoxQP
from .params import PlannerParams
from ..core.footsteps import Footstep, LEFT, RIGHT
from ..core.qp import BoxQPResult
from ..fast.unit import UnitTransition

REST_WEIGHT = 100.0      # cost of the later ZMP offset b against the present one a


class StandingSolve(NamedTuple):
    """One standing solve."""

    qp: ParametricBoxQP
    result: BoxQPResult
    e_mat: np.ndarray        # (2, 4) the boundedness equality E a = beta
    beta: np.ndarray
    targets: np.ndarray      # (2, 2) [m] the ZMP now and one step duration later
    times: np.ndarray        # (1,) [s] when it moves
    fast: bool               # solved from the held limits


class StandingBalance:
    """The standing QP of the feet on the ground.

    Kept while they and the parameters do (one memo keyed on exactly those); ``enabled=False``
    builds it at every solve.
    """

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self._memo: tuple | None = None

    def _problem(self, params: PlannerParams, feet: dict[str, Footstep],
                 unit: UnitTransition) -> tuple[ParametricBoxQP, np.ndarray, np.ndarray,
                                                np.ndarray]:
        left, right = feet[LEFT], feet[RIGHT]
        key = (params, left, right)
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1]
        mid = 0.5 * (left.position + right.position)
        rot, half = double_support(left, right)
        bmat = np.zeros((2, 2, 4))
        bmat[0, :, :2] = rot
        bmat[1, :, 2:] = rot
        qp = ParametricBoxQP(np.diag([1.0, 1.0, REST_WEIGHT, REST_WEIGHT]), np.zeros(4), bmat,
                             np.array([mid, mid]), np.tile(-half, 2), np.tile(half, 2),
                             np.zeros(4))
        # (The weights of a ZMP moving one step duration from now: 1 - X, X with X = x_u*(-T).)
        problem = (qp, unit.boundedness_weights(0.0, np.array([params.step_duration])), mid, rot)
        if self.enabled:
            self._memo = (key, problem)
        return problem

    def prepare(self, params: PlannerParams, feet: dict[str, Footstep],
                unit: UnitTransition) -> bool:
        """Build the QP of these feet now (idle time: a walk about to end on them).

        The next solve on the same feet and parameters finds it made. Returns whether it was not
        made yet (nothing when the memo is off).
        """
        if not self.enabled:
            return False
        before = self._memo
        self._problem(params, feet, unit)     # (its memo's key decides whether it is made)
        return self._memo is not before

    def solve(self, t: float, x_u: np.ndarray, params: PlannerParams,
              feet: dict[str, Footstep], unit: UnitTransition) -> StandingSolve:
        """The standing solve for the capture point ``x_u`` at ``t``."""
        qp, psi, mid, rot = self._problem(params, feet, unit)
        fast_before = qp.fast_solves
        sol, e_mat, beta = qp.solve(psi, x_u)
        targets = np.array([mid + rot @ sol.a[:2], mid + rot @ sol.a[2:]])
        return StandingSolve(qp, sol, e_mat, beta, targets, np.array([t + params.step_duration]),
                             qp.fast_solves > fast_before)
