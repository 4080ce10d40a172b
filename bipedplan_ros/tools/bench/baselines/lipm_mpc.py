# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""A LIPM walking MPC in the style of Wieber (2006) / Herdt (2010), built with ``qpmpc``.

Per axis, state :math:`x = (c, \dot c, \ddot c)` sampled every ``period`` [s], jerk input,
the ZMP :math:`p = c - (z_c/g)\,\ddot c` kept inside the support of the fixed footholds at
each sample of the horizon, a terminal cost towards the support centre at the horizon's
end (at rest there when the walk ends, at the nominal walking speed otherwise) and a small
jerk cost — the formulation of qpmpc's humanoid stepping example — plus a stage cost
towards the support centre and the nominal speed (Herdt's centring and velocity terms).
Weights jerk 1e-3, stage 1, terminal 100: with the example's (terminal 1, no stage cost)
the CoM sloshes between the toes for seconds after a push instead of settling. The
footholds and timing are given: this MPC cannot move them.

Re-solved at every control cycle of ``control_dt`` [s], the horizon's first interval is one
control cycle long and the ``steps`` after it are ``period`` long (transition matrices per
interval), so the ZMP at the next cycle is constrained too: with the first sample ``period``
away the ZMP applied between would be free.

Two ways to re-solve at every control cycle:

- ``rebuild``: a new :class:`qpmpc.MPCProblem` and :class:`qpmpc.MPCQP` per cycle;
- ``inplace``: one ``MPCQP`` built once; the initial state, goal and support bounds are
  updated in place. qpmpc 3.3.0's ``MPCQP.update_constraint_vector`` recomputes
  ``h = e - C Phi x0`` from the inequality vector ``e`` stacked at construction, so moving
  support bounds would be silently ignored: :meth:`LipmMpc._update_inplace` re-stacks
  ``e`` from the problem's current ``ineq_vector`` first.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .gait import Gait

SOLVERS = ('proxqp', 'quadprog', 'daqp')
UNBOUNDED = 1e3  # [m] bound of an unconstrained sample
TABLE_DT = 0.001  # [s] grid of the tabulated support


class LipmMpc:
    """One axis (0: x, 1: y) of the walking MPC over a fixed :class:`Gait`."""

    def __init__(self, gait: Gait, axis: int, omega: float, period: float = 0.1,
                 steps: int = 16, solver: str = 'proxqp', mode: str = 'inplace',
                 jerk_weight: float = 1e-3, terminal_weight: float = 100.0,
                 stage_weight: float = 1.0, control_dt: float = 0.005) -> None:
        import qpmpc

        if mode not in ('rebuild', 'inplace'):
            raise ValueError(f'mode must be rebuild or inplace, got {mode!r}')
        self._qpmpc = qpmpc
        self.gait, self.axis, self.omega = gait, axis, omega
        self.period, self.control_dt = period, control_dt
        self.steps = steps + 1                 # one control cycle, then steps x period
        self.offsets = np.concatenate([[0.0], control_dt + period * np.arange(steps)])
        self.solver, self.mode = solver, mode
        self.jerk_weight, self.terminal_weight = jerk_weight, terminal_weight
        self.stage_weight = stage_weight
        self.a = [_transition(control_dt)] + [_transition(period)] * steps
        self.b = [_input(control_dt)] + [_input(period)] * steps
        self._tabulate()
        self.zmp_row = np.array([1.0, 0.0, -1.0 / omega ** 2])
        self.ineq = np.array([self.zmp_row, -self.zmp_row])
        self._problem = None
        self._qp = None
        self.solver_ns = 0          # [ns] CPU time of the last QP solver call alone

    # ---------------------------------------------------------------- problem data
    def _tabulate(self) -> None:
        """Support bounds, centre and nominal speed on a 1 ms grid.

        The scenario lookup stays out of the timed solve; touchdowns fall on the grid.
        """
        gait = self.gait
        times = TABLE_DT * np.arange(int((gait.end_time + 5.0) / TABLE_DT) + 1)
        centre, lower, upper = gait.support(times)
        stride = np.diff(gait.footholds[:, 0])
        speed = float(np.mean(stride[stride > 0])) / gait.step_duration \
            if self.axis == 0 and np.any(stride > 0) else 0.0
        walking = (times >= gait.touchdowns[0]) & (times < gait.end_time)
        self._table = np.stack([upper[:, self.axis], -lower[:, self.axis],
                                centre[:, self.axis], np.where(walking, speed, 0.0)], axis=1)

    def support_rows(self, times: np.ndarray) -> np.ndarray:
        """The tabulated (upper, -lower, centre, nominal speed) of this axis at ``times``.

        The MPC's bounds at a sample are the first two columns: at a support switch the
        float time decides which side of it the sample is (on the 1 ms grid).
        """
        index = np.clip(np.floor(times / TABLE_DT + 1e-6).astype(int), 0,
                        len(self._table) - 1)
        return self._table[index]

    def _bounds(self, t: float) -> list[np.ndarray]:
        # Sample 0 is the measured state, which no input changes: left unconstrained.
        rows = self.support_rows(t + self.offsets)
        bounds = list(rows[:, :2])
        bounds[0] = np.array([UNBOUNDED, UNBOUNDED])
        return bounds

    def _goal(self, t: float) -> np.ndarray:
        row = self.support_rows(np.array([t + self.offsets[-1] + self.period]))[0]
        return np.array([row[2], row[3], 0.0])

    def _targets(self, t: float) -> np.ndarray:
        """Stage targets (c, dc, ddc) at the horizon samples.

        The support centre, the nominal speed, no acceleration (CoM centring and velocity tracking,
        Herdt-style).
        """
        rows = self.support_rows(t + self.offsets)
        return np.stack([rows[:, 2], rows[:, 3], np.zeros(len(rows))], axis=1)

    def _new_problem(self, t: float, state: np.ndarray) -> Any:
        return self._qpmpc.MPCProblem(
            transition_state_matrix=self.a, transition_input_matrix=self.b,
            ineq_state_matrix=self.ineq, ineq_input_matrix=None,
            ineq_vector=self._bounds(t), nb_timesteps=self.steps,
            terminal_cost_weight=self.terminal_weight,
            stage_state_cost_weight=self.stage_weight or None,
            stage_input_cost_weight=self.jerk_weight, initial_state=state,
            goal_state=self._goal(t), target_states=self._targets(t))

    def _update_inplace(self, t: float, state: np.ndarray) -> Any:
        if self._qp is None:
            self._problem = self._new_problem(t, state)
            self._qp = self._qpmpc.MPCQP(self._problem)
            return self._qp
        problem, qp = self._problem, self._qp
        problem.update_initial_state(state)
        problem.update_goal_state(self._goal(t))
        problem.update_target_states(self._targets(t))
        problem.ineq_vector = self._bounds(t)
        # qpmpc 3.3.0 bug: update_constraint_vector() reuses the e stacked at construction.
        qp.e = np.hstack([problem.get_ineq_vector(k) for k in range(problem.nb_timesteps)])
        qp.update_constraint_vector(problem)
        qp.update_cost_vector(problem)
        return qp

    # ---------------------------------------------------------------------- solving
    def solve(self, t: float, state: np.ndarray) -> np.ndarray:
        """Jerks (steps,) [m/s^3] from the axis state ``(c, dc, ddc)`` at time ``t`` [s].

        Raises:
            RuntimeError: the QP solver found no solution (infeasible support bounds).
        """
        import qpsolvers

        if self.mode == 'rebuild':
            self._problem = self._new_problem(t, np.asarray(state, dtype=float))
            qp = self._qpmpc.MPCQP(self._problem)
        else:
            qp = self._update_inplace(t, np.asarray(state, dtype=float))
        begin = time.process_time_ns()
        solution = qpsolvers.solve_problem(qp.problem, solver=self.solver)
        self.solver_ns = time.process_time_ns() - begin
        if not solution.found:
            raise RuntimeError(f'{self.solver}: no solution at t = {t:.3f} s')
        return np.asarray(solution.x, dtype=float)

    def predicted_zmp(self, state: np.ndarray, jerks: np.ndarray) -> np.ndarray:
        """ZMP at the horizon samples ``t + offsets`` for the given jerks [m] (steps,)."""
        out = np.empty(self.steps)
        x = np.asarray(state, dtype=float).copy()
        for k in range(self.steps):
            out[k] = self.zmp_row @ x
            x = self.a[k] @ x + self.b[k][:, 0] * jerks[k]
        return out


def _transition(dt: float) -> np.ndarray:
    return np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])


def _input(dt: float) -> np.ndarray:
    return np.array([[dt ** 3 / 6.0], [dt * dt / 2.0], [dt]])


def advance(state: np.ndarray, jerk: float, dt: float) -> np.ndarray:
    """Integrate the cart-table (triple integrator) over ``dt`` [s] at constant jerk."""
    c, v, a = state
    return np.array([c + v * dt + a * dt * dt / 2.0 + jerk * dt ** 3 / 6.0,
                     v + a * dt + jerk * dt * dt / 2.0, a + jerk * dt])
