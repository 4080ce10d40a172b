# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The humanoid's closed loop without ROS: the planner driving :class:`~.robot.HumanoidRobot`.

Physics runs at the model's 1 ms step, the controller every ``control_period`` (2 ms,
500 Hz). Each control period the planner replans from the measured whole-body CoM state
(push recovery), the sole references follow the new plan (:mod:`.feet`), and the robot
takes one period on the plan's ZMP and soles.

Everything is deterministic: the same inputs give the same run.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import time

import numpy as np

from . import SWING_FOOT_ACCELERATION
from .controller import ControllerGains, References
from .feet import SIDES, SoleReference, SoleReferences
from .model import Biped
from .robot import CONTROL_PERIOD, HumanoidRobot, Push, PUSH_DURATION
from ..online.params import PlannerParams
from ..online.planner import Planner

__all__ = ['CONTROL_PERIOD', 'HUMANOID_PARAMS', 'PUSH_DURATION', 'HumanoidSimulation', 'Log',
           'Push', 'Summary']

#: The planner parameters the humanoid runs with by default: the planner's defaults but
#: :data:`SWING_FOOT_ACCELERATION`.
HUMANOID_PARAMS = PlannerParams(swing_foot_acceleration=SWING_FOOT_ACCELERATION)


@dataclass
class Log:
    """What happened in each control period.

    Time [s], CoM [m] (3,) and velocity [m/s] (3,), the measured centre of pressure [m]
    (2,) (NaN without contact), the planned ZMP [m] (2,), the ZMP the controller asked for
    [m] (2,), and whether the plan was walking.
    """

    time: list = field(default_factory=list)
    com: list = field(default_factory=list)
    com_velocity: list = field(default_factory=list)
    cop: list = field(default_factory=list)
    planned_zmp: list = field(default_factory=list)
    commanded_zmp: list = field(default_factory=list)
    walking: list = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        """The log as arrays, one row per control period."""
        return {name: np.array(values) for name, values in vars(self).items()}


@dataclass(frozen=True)
class Summary:
    """What a run leaves: the figures the tests and the report use.

    Attributes:
        fell: The fall detector fired.
        fall_time: When [s] (NaN if it did not).
        final_com: [m] (2,).
        final_com_velocity: [m/s] (2,).
        final_yaw: Heading of the torso [rad].
        zmp_tracking_rms: RMS of the measured CoP against the planned ZMP over the run [m].
        zmp_tracking_rms_walking: The same over the periods whose plan was walking [m]
            (NaN if none was).
        real_time_factor: Simulated time over wall time [-].
        cpu_real_time_factor: Simulated time over this thread's CPU time [-]: what the
            loop would run at on a core of its own (on a shared machine the wall time
            includes the other processes' turns).
        duration: Simulated time [s].
    """

    fell: bool
    fall_time: float
    final_com: np.ndarray
    final_com_velocity: np.ndarray
    final_yaw: float
    zmp_tracking_rms: float
    zmp_tracking_rms_walking: float
    real_time_factor: float
    cpu_real_time_factor: float
    duration: float


def _rms(errors: np.ndarray) -> float:
    errors = errors[np.all(np.isfinite(errors), axis=1)]
    return float(np.sqrt(np.mean(np.sum(errors**2, axis=1)))) if len(errors) else math.nan


class HumanoidSimulation:
    """The biped walking on the planner's references (module docstring).

    Args:
        params: Planner parameters (the LIP height, step timing, swing height, ...);
            :data:`HUMANOID_PARAMS` by default.
        biped: The model; loaded from the package by default.
        control_period: [s], a whole number of physics steps.
        gains: Controller gains.
        momentum_correction: Plan from the CoM velocity plus what the centroidal angular
            momentum lends it (:meth:`~.robot.HumanoidRobot.planner_velocity`), not from
            the bare CoM velocity.
    """

    def __init__(self, params: PlannerParams | None = None, biped: Biped | None = None,
                 control_period: float = CONTROL_PERIOD,
                 gains: ControllerGains | None = None,
                 momentum_correction: bool = True) -> None:
        self.params = params or HUMANOID_PARAMS
        self.momentum_correction = momentum_correction
        self.robot = HumanoidRobot(self.params.com_height, self.params.gravity, biped,
                                   control_period, gains)
        self.biped, self.model, self.data = self.robot.biped, self.robot.model, self.robot.data
        self.control_period = self.robot.control_period
        feet = self.robot.feet_on_floor()
        self.planner = Planner(self.params, left=feet['left'], right=feet['right'])
        self.soles = SoleReferences(self.params.swing_height)
        self.log = Log()
        self.plan = None
        self.recorder = None      # a VideoRecorder (humanoid.video) to film the run
        self._held = None         # the plan kept by hold_plan
        self._wall = 0.0
        self._cpu = 0.0           # [s] this thread's CPU time in step()
        self._replan()

    @property
    def controller(self):
        """The robot's whole-body controller."""
        return self.robot.controller

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.robot.time

    @property
    def fallen(self) -> bool:
        """The fall detector has fired."""
        return self.robot.fallen

    @property
    def fall_time(self) -> float:
        """When the fall detector fired [s] (NaN if it has not)."""
        return self.robot.fall_time

    def torso_yaw(self) -> float:
        """The torso's heading [rad]."""
        return self.robot.torso_yaw()

    def set_goal(self, x: float, y: float, yaw: float = 0.0) -> None:
        """Walk to the pose ``(x, y, yaw)`` of the feet's mid-point [m, m, rad]."""
        self.planner.set_goal(x, y, yaw)

    def add_push(self, push: Push) -> None:
        """Schedule a push."""
        self.robot.add_push(push)

    def push_force(self, t: float) -> np.ndarray:
        """The horizontal force on the torso at ``t`` [N] (2,): M Δv / T during each push."""
        return self.robot.push_force(t)

    def hold_plan(self) -> None:
        """Keep the present plan from now on: no replanning, fixed footholds and timing.

        The fixed-foothold baseline: the robot then tracks one precomputed ZMP, capture
        point and sole plan (:meth:`~bipedplan_ros.online.plan.Plan.feet`), and only the
        controller's capture-point feedback (``ControllerGains.dcm_feedback``, which it
        should then be given) corrects what a push does, within the support.
        """
        self._held = self.plan

    def _held_references(self, t: float) -> References:
        """The held plan's ZMP, capture point and soles at ``t``."""
        plan = self._held
        sample = plan.evaluate(np.array([t]))
        feet = plan.feet(np.array([t + self.control_period]))
        soles = {side: SoleReference(feet[f'{side}_foot'][0].copy(),
                                     float(feet[f'{side}_foot_yaw'][0]), np.zeros(3), 0.0,
                                     bool(feet[f'{side}_support'][0]))
                 for side in SIDES}
        return References(sample['zmp'][0], sample['dcm'][0], soles)

    def _replan(self) -> References:
        measured = self.robot.measured
        t = measured.time
        if self._held is not None:
            return self._held_references(t)
        velocity = (self.robot.planner_velocity() if self.momentum_correction
                    else measured.com_velocity[:2])
        self.plan = self.planner.replan(t, measured.com[:2], velocity)
        self.soles.update(self.plan, t)
        sample = self.plan.evaluate(np.array([t]))
        return References(sample['zmp'][0], sample['dcm'][0],
                          self.soles.at(t + self.control_period))

    def step(self) -> None:
        """Advance one control period: replan from the measured state, control, physics."""
        start, cpu = time.perf_counter(), time.thread_time()
        measured = self.robot.measured
        references = self._replan()
        command = self.robot.step(references)
        self._wall += time.perf_counter() - start
        self._cpu += time.thread_time() - cpu
        self._record(measured, references, command.zmp, self.robot.cop)
        if self.recorder is not None:
            self.recorder.capture(self.data)

    def _record(self, measured, references: References, commanded: np.ndarray,
                cop: np.ndarray | None) -> None:
        log = self.log
        log.time.append(measured.time)
        log.com.append(measured.com)
        log.com_velocity.append(measured.com_velocity)
        log.cop.append(cop if cop is not None else np.full(2, np.nan))
        log.planned_zmp.append(references.zmp)
        log.commanded_zmp.append(commanded)
        log.walking.append(self.plan.walking)

    def run(self, duration: float, stop_on_fall: bool = True) -> Summary:
        """Simulate ``duration`` more seconds (stopping at a fall) and summarise the run."""
        end = self.time + duration
        while self.time < end - 1e-9 and not (stop_on_fall and self.fallen):
            self.step()
        return self.summary()

    def summary(self) -> Summary:
        """The figures of the run so far."""
        arrays = self.log.arrays()
        errors = arrays['cop'] - arrays['planned_zmp']
        walking = arrays['walking'].astype(bool)
        measured = self.robot.measured
        simulated = arrays['time'][-1] - arrays['time'][0] + self.control_period
        return Summary(
            fell=self.fallen, fall_time=self.fall_time, final_com=measured.com[:2],
            final_com_velocity=measured.com_velocity[:2], final_yaw=self.torso_yaw(),
            zmp_tracking_rms=_rms(errors),
            zmp_tracking_rms_walking=_rms(errors[walking]) if walking.any() else math.nan,
            real_time_factor=simulated / self._wall if self._wall > 0 else math.nan,
            cpu_real_time_factor=simulated / self._cpu if self._cpu > 0 else math.nan,
            duration=simulated)
