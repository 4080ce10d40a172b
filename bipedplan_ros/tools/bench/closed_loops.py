# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Every method in closed loop with the imperfect :class:`~..robot.LipRobot`, the same way.

The robustness and tail sections drive bipedplan and the fixed-foothold baselines through
one loop (:func:`drive`): every control period the method gets the state the robot
*measures* (noisy) and returns something with ``evaluate(times)['zmp']`` that the robot
applies (late by its delay, through its lag, on its own ω). The scenario is the same for
all: standing at the origin, then a walk to a goal 2 m ahead along the footholds bipedplan
schedules for it (0.2 m steps, touchdowns 0.75 s + 0.5 s k, 0.1 s transitions), with a push.

- :class:`BipedplanMethod`: ``Planner.replan`` from the measured state (optionally with
  ``control_delay``, ``zmp_lag`` and the estimator's parameters), and the evaluation of the
  node's references (every 0.04 s over the plan) when timing it; the robustness section
  sweeps it with :data:`ROBUST` (``bipedplan``) and with the defaults (``bipedplan (no
  estimator)``);
- :class:`PreviewMethod`, :class:`MpcMethod`: Kajita's preview servo and the qpmpc LIPM
  MPC on the fixed :func:`scenario_gait`, their cart-table state made from the measured CoM
  and velocity and the ZMP they last commanded (:math:`\ddot c = \omega^2 (c - p)`); the
  ZMP they command is clipped into the gait's support when the robot applies it. With
  ``compensate`` they predict the measured state over the robot's delay under the ZMP
  already sent (:class:`InFlight`), as ``control_delay`` does for bipedplan.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
import time
from typing import Any, Callable, Sequence

import numpy as np

from .settings import (COM_HEIGHT, MPC_PERIOD, MPC_STEPS, OMEGA, planner_params, PREVIEW,
                       STEP_DURATION, STEP_LENGTH, STEP_WIDTH)
from ..robot import Imperfections, LipRobot
from ...core.constants import GRAVITY

ROBOT_DT = 0.002                 # [s] the robot's control period (500 Hz)
GOAL = (2.0, 0.0, 0.0)           # [m, m, rad] 2 m ahead
PUSH = (1.3, (0.1, 0.05))        # [s, (m/s, m/s)] mid-walk, in the second step's support
DURATION = 12.0                  # [s] the walk ends at 6.25 s; 5.75 s to settle (the MPC needs 5)
FIRST_TOUCHDOWN = 0.75           # [s] bipedplan's first touchdown for this goal
REST_WINDOW = 0.5                # [s] the final window that must be at rest on the goal
GOAL_TOLERANCE = 0.03            # [m]
REST_SPEED = 0.05                # [m/s]
REFERENCE_PERIOD = 0.04          # [s] the node's sample_period
#: bipedplan's parameters for a robot that is not its LIP (README, "A robot that is not the
#: planner's LIP"): the state filtered over 30 ms, the robot's omega identified over ~1 s.
ROBUST = {'state_filter_time': 0.03, 'omega_estimation_time': 1.0}


@dataclass(frozen=True)
class Compensation:
    """What a method is told about the robot it drives.

    True (as a bool) when it compensates the robot's pure delay; ``lag`` [s] is the robot's
    first-order ZMP lag when it compensates that (0: it does not).
    """

    delay: bool = False
    lag: float = 0.0

    def __bool__(self) -> bool:
        return self.delay


def scenario_gait() -> Any:
    """The baselines' fixed footholds: the 11 steps bipedplan takes to the goal."""
    from .baselines.gait import walk_gait

    steps = int(round(GOAL[0] / STEP_LENGTH)) + 1
    return walk_gait(steps, STEP_LENGTH, STEP_WIDTH, STEP_DURATION, FIRST_TOUCHDOWN,
                     0.2 * STEP_DURATION)


class ZmpCommand:
    """A baseline's ZMP command as a plan the robot can apply.

    The same ZMP at any time, clipped into the support of the moment it is applied (a
    robot cannot push outside its feet).
    """

    __slots__ = ('zmp', 'support')

    def __init__(self, zmp: np.ndarray, support: Callable[[float], tuple[Any, Any]]) -> None:
        self.zmp = zmp
        self.support = support

    def evaluate(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """``{'zmp': (N, 2)}`` [m]: the command clipped into the support at each time."""
        out = np.empty((len(times), 2))
        for k, t in enumerate(times):
            lower, upper = self.support(float(t))
            out[k] = np.minimum(np.maximum(self.zmp, lower), upper)
        return {'zmp': out}


class InFlight:
    """The ZMP commands a delayed robot has yet to apply, to predict where it will act from.

    Exact LIP steps on the model's ω under each, oldest first.

    Args:
        steps: Control periods of delay (0: nothing to predict).
        dt: Control period [s].
        start: [m] (2,) the ZMP assumed in flight before the first command.
    """

    def __init__(self, steps: int, dt: float, start: np.ndarray) -> None:
        self.dt = dt
        self.queue: deque = deque([np.array(start, dtype=float)] * steps, maxlen=steps or 1)
        self.steps = steps
        grow = OMEGA * dt
        self._c, self._s = np.cosh(grow), np.sinh(grow)

    def predict(self, position: np.ndarray, velocity: np.ndarray) -> tuple[np.ndarray,
                                                                           np.ndarray]:
        """(position, velocity) [m, m/s] after the commands in flight."""
        c, s = self._c, self._s
        for zmp in list(self.queue)[:self.steps]:
            d = position - zmp
            position, velocity = zmp + c * d + s * velocity / OMEGA, OMEGA * s * d + c * velocity
        return position, velocity

    def add(self, zmp: np.ndarray) -> None:
        """A command just sent (it acts once those before it have)."""
        if self.steps:
            self.queue.append(np.array(zmp, dtype=float))


class BipedplanMethod:
    """bipedplan: replan from every measured state.

    Args:
        control_delay: [s] ``PlannerParams.control_delay``.
        references: Also evaluate the node's references (every 0.04 s over the plan) each
            cycle, as planner_node does (part of the timed cycle).
        prepare: After each cycle (:meth:`idle`), build the next touchdown's horizon when it
            comes within 1.5 periods, as planner_node does after publishing.
        params: More :class:`PlannerParams` (``zmp_lag``, the estimator's).
    """

    name = 'bipedplan'

    def __init__(self, control_delay: float = 0.0, references: bool = False,
                 prepare: bool = False, **params: Any) -> None:
        from ...online.planner import Planner, PREPARE_MARGIN

        self.planner = Planner(planner_params(control_delay=control_delay, **params))
        self._within = PREPARE_MARGIN * ROBOT_DT
        self.references = references
        if prepare:
            self.idle = self._prepare

    def _prepare(self) -> None:
        """The work of the time until the next state (:meth:`Planner.prepare`)."""
        self.planner.prepare(self._within)

    def start(self, t: float, position: np.ndarray, velocity: np.ndarray) -> None:
        """Stand from the first state, then the goal."""
        self.planner.replan(t, position, velocity)
        self.planner.set_goal(*GOAL)

    def command(self, t: float, position: np.ndarray, velocity: np.ndarray) -> Any:
        """The plan from this state (and its references evaluated, when asked)."""
        plan = self.planner.replan(t, position, velocity)
        if self.references:
            plan.evaluate(plan.sample_times(REFERENCE_PERIOD))
        return plan


class _CartTableMethod:
    """What the preview servo and the MPC share.

    The gait, the support clip, the command last sent, the cart-table state from a
    measurement and the delay prediction.
    """

    def __init__(self, delay: float, compensate: bool, dt: float) -> None:
        self.gait = scenario_gait()
        self.dt = dt
        self.ahead = int(round(delay / dt)) if compensate else 0
        self.last = np.zeros(2)                     # [m] the ZMP commanded last
        self.in_flight = InFlight(self.ahead, dt, self.last)
        times = dt * np.arange(int((DURATION + PREVIEW + delay + 1.0) / dt) + 1)
        self.reference, self.lower, self.upper = self.gait.support(times)

    def support(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) [m] of the support at ``t`` [s] (the tabulated gait)."""
        k = min(int(t / self.dt + 1e-6), len(self.lower) - 1)
        return self.lower[k], self.upper[k]

    def states(self, position: np.ndarray, velocity: np.ndarray) -> list[np.ndarray]:
        """Per axis (c, dc, ddc) at the time the command will act.

        Predicted over the delay when compensating; the acceleration is that of the ZMP
        last commanded.
        """
        position, velocity = self.in_flight.predict(position, velocity)
        return [np.array([position[a], velocity[a], OMEGA ** 2 * (position[a] - self.last[a])])
                for a in range(2)]

    def send(self, zmp: np.ndarray, t: float) -> ZmpCommand:
        """The command for the robot: ``zmp`` clipped into the support when it will act.

        ``t`` [s] is now; the clipped ZMP is remembered as sent (the cart-table state of
        the next cycle is that of the clipped ZMP).
        """
        lower, upper = self.support(t + self.ahead * self.dt)
        zmp = np.minimum(np.maximum(zmp, lower), upper)
        self.last = zmp
        self.in_flight.add(zmp)
        return ZmpCommand(zmp, self.support)

    def start(self, t: float, position: np.ndarray, velocity: np.ndarray) -> None:
        """Nothing to do: the gait is fixed."""


class PreviewMethod(_CartTableMethod):
    """Kajita's preview servo (1.6 s preview at the robot's period) on the fixed gait."""

    name = 'preview control'

    def __init__(self, delay: float = 0.0, compensate: bool = False,
                 dt: float = ROBOT_DT) -> None:
        from .baselines.preview import PreviewController, preview_gains

        super().__init__(delay, compensate, dt)
        self.gains = preview_gains(dt, PREVIEW, COM_HEIGHT, GRAVITY)
        self.servos = [PreviewController(self.gains), PreviewController(self.gains)]
        self.taps = self.gains.g_d.size

    def command(self, t: float, position: np.ndarray, velocity: np.ndarray) -> ZmpCommand:
        """The servo's ZMP at the next sample, from the (predicted) measured state."""
        g = self.gains
        k = int(round(t / self.dt)) + self.ahead
        zmp = np.empty(2)
        for axis, state in enumerate(self.states(position, velocity)):
            u = self.servos[axis].jerk(state, self.last[axis],
                                       self.reference[k:k + self.taps + 1, axis])
            zmp[axis] = g.c @ (g.a @ state + g.b * u)
        return self.send(zmp, t)


class MpcMethod(_CartTableMethod):
    """The qpmpc LIPM MPC (quadprog, updated in place, 16 x 0.1 s) on the fixed gait.

    Raises from :meth:`command`:
        RuntimeError: the QP has no solution (the support cannot hold the CoM).
    """

    name = 'LIPM MPC'

    def __init__(self, delay: float = 0.0, compensate: bool = False, dt: float = ROBOT_DT,
                 solver: str = 'quadprog') -> None:
        from .baselines.lipm_mpc import LipmMpc

        super().__init__(delay, compensate, dt)
        self.mpcs = [LipmMpc(self.gait, axis, OMEGA, MPC_PERIOD, MPC_STEPS, solver, 'inplace',
                             control_dt=dt) for axis in range(2)]

    def command(self, t: float, position: np.ndarray, velocity: np.ndarray) -> ZmpCommand:
        """The MPC's ZMP one control period on, solved from the (predicted) measured state."""
        from .baselines.lipm_mpc import advance

        when = t + self.ahead * self.dt
        zmp = np.empty(2)
        for axis, state in enumerate(self.states(position, velocity)):
            jerk = self.mpcs[axis].solve(when, state)[0]
            zmp[axis] = self.mpcs[axis].zmp_row @ advance(state, jerk, self.dt)
        return self.send(zmp, t)


@dataclass
class Outcome:
    """How a closed-loop walk ended, and the CPU time of each of its cycles."""

    success: bool
    diverged: bool
    failure: str                  # '' on success, else why
    final_error: float            # [m] worst distance from the goal in the final window
    final_speed: float            # [m/s] fastest in the final window
    cycle_ns: list[int] = field(default_factory=list)
    idle_ns: list[int] = field(default_factory=list)   # the method's work after each cycle


def _verdict(positions: np.ndarray, velocities: np.ndarray,
             window: int) -> tuple[bool, str, float, float]:
    """(success, failure, worst goal distance, worst speed) over the final ``window``."""
    error = float(np.max(np.linalg.norm(positions[-window:] - GOAL[:2], axis=1)))
    speed = float(np.max(np.linalg.norm(velocities[-window:], axis=1)))
    if error >= GOAL_TOLERANCE:
        return False, f'{1e3 * error:.0f} mm off the goal', error, speed
    if speed >= REST_SPEED:
        return False, f'moving at {speed:.2f} m/s', error, speed
    return True, '', error, speed


def drive(method: Any, imperfections: Imperfections = Imperfections(),
          duration: float = DURATION, pushes: Sequence[tuple] = (PUSH,),
          stuck: bool = False, timed: bool = False) -> Outcome:
    """Run ``method`` with a :class:`LipRobot` of these imperfections for ``duration`` [s].

    Success: never diverged (|v| < 5 m/s, within 5 m of the goal) and, over the last
    :data:`REST_WINDOW`, the CoM within :data:`GOAL_TOLERANCE` of the goal and slower than
    :data:`REST_SPEED`. ``stuck``: the robot does not move (its measured state stays the
    first one) while the method walks to the goal; ``timed``: the CPU time
    (``time.process_time_ns``) of each ``method.command``.
    """
    robot = LipRobot(OMEGA, ROBOT_DT, imperfections)
    method.start(*robot.measure())
    pending = sorted(pushes)
    steps = int(round(duration / ROBOT_DT))
    positions, velocities = np.zeros((steps, 2)), np.zeros((steps, 2))
    cycles: list[int] = []
    idles: list[int] = []
    idle = getattr(method, 'idle', None)
    clock = time.process_time_ns
    held = robot.measure()
    for k in range(steps):
        while not stuck and pending and pending[0][0] <= robot.t + 1e-9:
            robot.push(pending.pop(0)[1])
        t, position, velocity = robot.measure()
        if stuck:
            position, velocity = held[1], held[2]
        begin = clock() if timed else 0
        try:
            plan = method.command(t, position, velocity)
        except RuntimeError as exc:          # a baseline's QP without solution
            return Outcome(False, True, f'no solution at {t:.2f} s ({exc})'[:80], np.inf,
                           np.inf, cycles, idles)
        if timed:
            cycles.append(clock() - begin)
        if idle is not None:            # (after the command went out: not the state's wait)
            begin = clock() if timed else 0
            idle()
            if timed:
                idles.append(clock() - begin)
        if stuck:
            robot.t += ROBOT_DT
            continue
        robot.step(plan)
        positions[k], velocities[k] = robot.position, robot.velocity
        if not (np.linalg.norm(robot.velocity) < 5.0
                and np.linalg.norm(robot.position - GOAL[:2]) < 5.0):
            return Outcome(False, True, f'diverged at {robot.t:.2f} s', np.inf, np.inf, cycles,
                           idles)
    if stuck:
        return Outcome(True, False, '', 0.0, 0.0, cycles, idles)
    ok, why, error, speed = _verdict(positions, velocities, int(round(REST_WINDOW / ROBOT_DT)))
    return Outcome(ok, False, why, error, speed, cycles, idles)


def _bipedplan(delay: float, compensate: Any, **params: Any) -> BipedplanMethod:
    """bipedplan told the robot's delay (control_delay) and lag (zmp_lag) if compensating."""
    return BipedplanMethod(delay if compensate else 0.0,
                           zmp_lag=float(getattr(compensate, 'lag', 0.0)), **params)


METHODS: dict[str, Callable[..., Any]] = {
    'bipedplan': lambda delay, compensate: _bipedplan(delay, compensate, **ROBUST),
    'bipedplan (no estimator)': lambda delay, compensate: _bipedplan(delay, compensate),
    'preview control': lambda delay, compensate: PreviewMethod(delay, compensate),
    'LIPM MPC': lambda delay, compensate: MpcMethod(delay, compensate),
}
"""Factories ``(true delay [s], compensate) -> method`` of the methods swept.

``compensate`` is a bool or a :class:`Compensation` (true when the delay is compensated; its
``lag`` the robot's ZMP lag for the methods in :data:`LAG_MODELS`)."""

#: The methods that can be told a first-order ZMP lag (the baselines have no model of one).
LAG_MODELS = frozenset({'bipedplan', 'bipedplan (no estimator)'})

__all__ = ['BipedplanMethod', 'Compensation', 'GOAL', 'InFlight', 'LAG_MODELS', 'METHODS',
           'MpcMethod', 'Outcome', 'PUSH', 'PreviewMethod', 'ROBUST', 'ZmpCommand', 'drive',
           'scenario_gait']
