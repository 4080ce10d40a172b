# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""A linear inverted pendulum robot that is not the planner's model: for tests and benchmarks.

Real robots differ from the planner's LIP in the ways a whole-body controller adds: the
pendulum's natural frequency is off (a CoM height estimate that is wrong), a new plan acts
only some time after the state it was planned from was measured (a pure delay: estimation,
a bus, a torque loop — the robot applies, at each instant, the reference of the plan made
that long before), the ZMP follows its reference smoothly (a first-order lag), and the
state is measured with noise. :class:`LipRobot` integrates the LIP exactly over each
control period with the ZMP it applies held constant (what a controller running at that
rate does), with any mix of those imperfections, seeded.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
import math
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Imperfections:
    """How the robot differs from the planner's model."""

    omega_ratio: float = 1.0     # [-] the robot's natural frequency / the planner's
    delay: float = 0.0           # [s] pure delay of the ZMP after its reference
    lag: float = 0.0             # [s] time constant of the ZMP's first-order lag
    position_noise: float = 0.0  # [m] standard deviation of the measured CoM position
    velocity_noise: float = 0.0  # [m/s] standard deviation of the measured CoM velocity
    seed: int = 0

    def describe(self) -> str:
        """A short label: the imperfections that are set."""
        parts = []
        if self.omega_ratio != 1.0:
            parts.append(f'omega x{self.omega_ratio:g}')
        if self.delay:
            parts.append(f'delay {1e3 * self.delay:g} ms')
        if self.lag:
            parts.append(f'lag {1e3 * self.lag:g} ms')
        if self.position_noise or self.velocity_noise:
            parts.append(f'noise {1e3 * self.position_noise:g} mm / '
                         f'{1e2 * self.velocity_noise:g} cm/s')
        return ', '.join(parts) or 'ideal'


@dataclass
class LipRobot:
    """The robot: true state, the ZMP it applies, and what it measures.

    Args:
        omega: The planner's natural frequency [1/s] (the robot's is ``omega_ratio`` times).
        dt: Control period [s].
        imperfections: How it differs from the model.
    """

    omega: float
    dt: float = 0.002
    imperfections: Imperfections = field(default_factory=Imperfections)
    t: float = 0.0
    position: np.ndarray = field(default_factory=lambda: np.zeros(2))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self) -> None:
        imp = self.imperfections
        self.true_omega = self.omega * imp.omega_ratio
        self._rng = np.random.default_rng(imp.seed)
        self._queue: deque = deque()
        self._delay_steps = int(round(imp.delay / self.dt))
        self._zmp: np.ndarray | None = None     # the ZMP applied (after delay and lag)
        self._sample = np.empty(1)

    def measure(self) -> tuple[float, np.ndarray, np.ndarray]:
        """``(t, position, velocity)`` as measured (with noise)."""
        imp = self.imperfections
        pos, vel = self.position, self.velocity
        if imp.position_noise or imp.velocity_noise:
            pos = pos + self._rng.normal(0.0, imp.position_noise, 2)
            vel = vel + self._rng.normal(0.0, imp.velocity_noise, 2)
        return self.t, pos.copy(), vel.copy()

    def push(self, delta_v: np.ndarray) -> None:
        """Change the CoM velocity by ``delta_v`` [m/s] at once."""
        self.velocity = self.velocity + np.asarray(delta_v, dtype=float)

    def step(self, plan: object) -> None:
        """Advance one control period.

        ``plan`` is the one made from the state measured now (it acts ``delay`` later: until then
        the older ones do).
        """
        imp = self.imperfections
        self._queue.append(plan)
        acting = self._queue[0] if len(self._queue) <= self._delay_steps else \
            self._queue.popleft()
        self._sample[0] = self.t
        command = acting.evaluate(self._sample.copy())['zmp'][0]
        if self._zmp is None:
            self._zmp = command.copy()
        elif imp.lag > 0.0:
            self._zmp = self._zmp + (command - self._zmp) * (1.0 - math.exp(-self.dt / imp.lag))
        else:
            self._zmp = command.copy()
        w = self.true_omega
        x_u = self.position + self.velocity / w - self._zmp
        x_s = self.position - self.velocity / w - self._zmp
        grow, decay = math.exp(w * self.dt), math.exp(-w * self.dt)
        x_u, x_s = x_u * grow, x_s * decay
        self.position = self._zmp + 0.5 * (x_u + x_s)
        self.velocity = 0.5 * w * (x_u - x_s)
        self.t += self.dt

    @property
    def applied_zmp(self) -> np.ndarray | None:
        """[m] The ZMP the robot applied last (None before the first step)."""
        return None if self._zmp is None else self._zmp.copy()


@dataclass
class WalkResult:
    """What a closed-loop walk leaves: the robot's trajectory and how the plans went."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    not_capturable: int
    diverged: bool
    final_plan: object

    @property
    def final_position(self) -> np.ndarray:
        """[m] Where the CoM ended."""
        return self.positions[-1]

    @property
    def final_speed(self) -> float:
        """[m/s] How fast the CoM moved at the end."""
        return float(np.linalg.norm(self.velocities[-1]))


def walk(planner: object, robot: LipRobot, goal: tuple[float, float, float],
         duration: float, pushes: tuple = (),
         on_replan: Callable[[float, object], None] | None = None) -> WalkResult:
    """Drive ``robot`` with ``planner`` to ``goal`` for ``duration`` [s].

    Every control period, replan from the measured state and apply the plan's ZMP now; ``pushes``
    are ``(time [s], (dvx, dvy) [m/s])``; ``on_replan(cpu_seconds, plan)`` sees each replan (its
    CPU time includes no evaluation: the robot samples the plan).
    """
    import time

    t, pos, vel = robot.measure()
    planner.replan(t, pos, vel)
    planner.set_goal(*goal)
    pending = sorted(pushes)
    times, positions, velocities = [], [], []
    not_capturable, diverged, plan = 0, False, None
    for _ in range(int(round(duration / robot.dt))):
        while pending and pending[0][0] <= robot.t + 1e-9:
            robot.push(pending.pop(0)[1])
        t, pos, vel = robot.measure()
        start = time.perf_counter()
        plan = planner.replan(t, pos, vel)
        if on_replan is not None:
            on_replan(time.perf_counter() - start, plan)
        not_capturable += not plan.capturable
        robot.step(plan)
        times.append(robot.t)
        positions.append(robot.position.copy())
        velocities.append(robot.velocity.copy())
        if not np.all(np.abs(robot.velocity) < 5.0):
            diverged = True
            break
    return WalkResult(np.array(times), np.array(positions), np.array(velocities),
                      not_capturable, diverged, plan)
