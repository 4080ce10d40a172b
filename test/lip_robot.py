# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""An ideal 2-D LIP robot for closed-loop tests of the planner (no ROS).

The robot's actual ZMP is the planned ZMP at its own time; between two replans its state is
propagated exactly (closed form of the core) under the plan in force.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bipedplan_ros import LipTrajectory, Planner, PlannerParams


@dataclass
class Run:
    """What a closed-loop run leaves behind."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    plans_not_capturable: int
    planner: Planner
    plans: list = field(default_factory=list)

    @property
    def final_position(self) -> np.ndarray:
        return self.positions[-1]

    @property
    def final_velocity(self) -> np.ndarray:
        return self.velocities[-1]


def propagate(plan, t: float, position: np.ndarray, velocity: np.ndarray,
              t_next: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact LIP state at ``t_next`` from ``(position, velocity)`` at ``t`` under ``plan``.

    Through the general core (piecewise polynomials), independent of Plan's closed form.
    """
    zx, zy = plan.zmp_polynomials()
    if plan.equivalent_zmp_x is not None:
        zx, zy = plan.equivalent_zmp_x, plan.equivalent_zmp_y
    tx = LipTrajectory(plan.omega, zx, t, position[0], velocity[0])
    ty = LipTrajectory(plan.omega, zy, t, position[1], velocity[1])
    return (np.array([float(tx.com(t_next)), float(ty.com(t_next))]),
            np.array([float(tx.com_velocity(t_next)), float(ty.com_velocity(t_next))]))


def run_closed_loop(params: PlannerParams | None = None, goal=None, footsteps=None,
                    pushes=(), duration: float = 8.0, period: float = 0.005,
                    replan: bool = True, keep_plans: bool = False,
                    start=(0.0, 0.0)) -> Run:
    """Drive the ideal robot with the planner replanning every ``period`` seconds.

    Args:
        params: Planner parameters (default: the defaults).
        goal: (x, y, yaw) set at t = 0, or None.
        footsteps: (positions (N, 2), yaws (N,)) set at t = 0, or None.
        pushes: (time [s], (dvx, dvy) [m/s]) impulsive velocity changes.
        duration: Simulated time [s].
        period: Replanning period [s].
        replan: False keeps the first plan (the robot is then open loop).
        keep_plans: Keep every plan in the run (memory grows with the duration).
        start: Initial CoM position (x, y) [m], at rest.
    """
    planner = Planner(params or PlannerParams())
    x = np.array(start, dtype=float)
    v = np.zeros(2)
    t = 0.0
    planner.replan(t, x, v)
    if goal is not None:
        planner.set_goal(*goal)
    if footsteps is not None:
        planner.set_footsteps(*footsteps)
    plan = planner.replan(t, x, v)
    pending = sorted(pushes)
    steps = int(round(duration / period))
    times, xs, vs, plans = [t], [x], [v], []
    not_capturable = 0
    for k in range(steps):
        while pending and pending[0][0] <= t + 1e-12:
            v = v + np.asarray(pending.pop(0)[1], dtype=float)
        if replan and k > 0:
            plan = planner.replan(t, x, v)
        if not plan.capturable:
            not_capturable += 1
        if keep_plans:
            plans.append(plan)
        t_next = (k + 1) * period
        x, v = plan.propagate(t, x, v, t_next)
        t = t_next
        times.append(t)
        xs.append(x)
        vs.append(v)
        if not np.all(np.isfinite(x)) or np.abs(x).max() > 1e3 or np.abs(v).max() > 20.0:
            break                   # (diverged: a biped at 20 m/s has long fallen)
    return Run(np.array(times), np.array(xs), np.array(vs), not_capturable, planner, plans)
