# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The humanoid's closed loop without ROS: MuJoCo, the planner and the controller.

Physics runs at the model's 1 ms step, the controller every ``control_period`` (2 ms,
500 Hz). Each control period the planner replans from the measured whole-body CoM state
(push recovery), the sole references follow the new plan, and the controller turns both
into servo targets held over the period. A push is a horizontal force on the torso for
``duration`` seconds that changes the CoM velocity by the push's Δv (the force is
:math:`M \\Delta v / T`: an external impulse changes the total momentum by exactly that).

Everything is deterministic: the same inputs give the same run.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..core.footsteps import Footstep
from ..online.params import PlannerParams
from ..online.planner import Planner
from .controller import ControllerGains, Measured, References, WholeBodyController
from .feet import SIDES, SoleReferences
from .measure import ContactReader, com_state, momentum_velocity
from .model import Biped, load_biped

PUSH_DURATION = 0.1      # [s] default duration of a push
CONTROL_PERIOD = 0.002   # [s] 500 Hz


@dataclass(frozen=True)
class Push:
    """A push on the torso: the CoM velocity changes by ``velocity`` over ``duration``.

    Attributes:
        time: Start [s].
        velocity: Δv of the CoM [m/s] (2,).
        duration: [s].
    """

    time: float
    velocity: tuple[float, float]
    duration: float = PUSH_DURATION


@dataclass
class Log:
    """Per control period: time [s], CoM [m] (3,) and velocity [m/s] (3,), the measured
    centre of pressure [m] (2,) (NaN without contact), the planned ZMP [m] (2,), the ZMP
    the controller asked for [m] (2,), and whether the plan was walking."""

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
    duration: float


def _rms(errors: np.ndarray) -> float:
    errors = errors[np.all(np.isfinite(errors), axis=1)]
    return float(np.sqrt(np.mean(np.sum(errors**2, axis=1)))) if len(errors) else math.nan


class HumanoidSimulation:
    """The biped walking on the planner's references (module docstring).

    Args:
        params: Planner parameters (the LIP height, step timing, swing height, ...).
        biped: The model; loaded from the package by default.
        control_period: [s], a whole number of physics steps.
        gains: Controller gains.
    """

    def __init__(self, params: PlannerParams | None = None, biped: Biped | None = None,
                 control_period: float = CONTROL_PERIOD,
                 gains: ControllerGains | None = None,
                 momentum_correction: bool = True) -> None:
        self.momentum_correction = momentum_correction
        self.params = params or PlannerParams()
        self.biped = biped or load_biped()
        self.model = self.biped.model
        self.data = mujoco.MjData(self.model)
        self.substeps = round(control_period / self.model.opt.timestep)
        self.control_period = self.substeps * self.model.opt.timestep
        self.biped.stand(self.data)
        self.contacts = ContactReader(self.biped)
        feet = self._feet_on_floor()
        self.planner = Planner(self.params, left=feet['left'], right=feet['right'])
        self.soles = SoleReferences(self.params.swing_height)
        self.controller = WholeBodyController(self.biped, self.params.com_height,
                                              self.control_period, self.params.gravity,
                                              gains)
        self.pushes: list[Push] = []
        self.log = Log()
        self.fall_time = math.nan
        self.plan = None
        self._wall = 0.0
        measured = self._measure()
        self.controller.reset(measured)
        self._replan(measured)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    @property
    def fallen(self) -> bool:
        """The fall detector has fired."""
        return not math.isnan(self.fall_time)

    def _feet_on_floor(self) -> dict[str, Footstep]:
        feet = {}
        for side in SIDES:
            site = self.biped.sole_sites[side]
            rotation = self.data.site_xmat[site].reshape(3, 3)
            feet[side] = Footstep(self.data.site_xpos[site][:2].copy(),
                                  math.atan2(rotation[1, 0], rotation[0, 0]), side, -math.inf)
        return feet

    def torso_yaw(self) -> float:
        """The torso's heading [rad]."""
        rotation = self.data.xmat[self.biped.root_body].reshape(3, 3)
        return math.atan2(rotation[1, 0], rotation[0, 0])

    def set_goal(self, x: float, y: float, yaw: float = 0.0) -> None:
        """Walk to the pose ``(x, y, yaw)`` of the feet's mid-point [m, m, rad]."""
        self.planner.set_goal(x, y, yaw)

    def add_push(self, push: Push) -> None:
        """Schedule a push."""
        self.pushes.append(push)

    def _measure(self) -> Measured:
        com, velocity = com_state(self.biped, self.data)
        return Measured(self.time, self.data.qpos.copy(), self.data.qvel.copy(), com, velocity)

    def _replan(self, measured: Measured) -> References:
        t = measured.time
        velocity = measured.com_velocity[:2]
        if self.momentum_correction:
            velocity = velocity + momentum_velocity(self.biped, self.data, measured.com[2])
        self.plan = self.planner.replan(t, measured.com[:2], velocity)
        self.soles.update(self.plan, t)
        sample = self.plan.evaluate(np.array([t]))
        return References(sample['zmp'][0], sample['dcm'][0],
                          self.soles.at(t + self.control_period))

    def push_force(self, t: float) -> np.ndarray:
        """The horizontal force on the torso at ``t`` [N] (2,): M Δv / T during each push."""
        force = np.zeros(2)
        for push in self.pushes:
            if push.time <= t < push.time + push.duration:
                force += self.biped.total_mass * np.asarray(push.velocity) / push.duration
        return force

    def step(self) -> None:
        """Advance one control period: measure, replan, control, physics."""
        start = time.perf_counter()
        mujoco.mj_step1(self.model, self.data)
        measured = self._measure()
        references = self._replan(measured)
        command = self.controller.step(measured, references)
        self.data.ctrl[:] = command.actuator_controls(self.biped.kp, self.biped.kv)
        self.data.xfrc_applied[self.biped.root_body, :2] = self.push_force(measured.time)
        mujoco.mj_step2(self.model, self.data)
        cop, _ = self.contacts.centre_of_pressure(self.data)
        for _ in range(self.substeps - 1):
            self.data.xfrc_applied[self.biped.root_body, :2] = self.push_force(self.time)
            mujoco.mj_step(self.model, self.data)
        self._wall += time.perf_counter() - start
        self._record(measured, references, command.zmp, cop)
        if not self.fallen and self.contacts.fallen(self.data):
            self.fall_time = self.time

    def _record(self, measured: Measured, references: References, commanded: np.ndarray,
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
        mujoco.mj_forward(self.model, self.data)      # (the CoM of the present state)
        measured = self._measure()
        simulated = arrays['time'][-1] - arrays['time'][0] + self.control_period
        return Summary(
            fell=self.fallen, fall_time=self.fall_time, final_com=measured.com[:2],
            final_com_velocity=measured.com_velocity[:2],
            final_yaw=self.torso_yaw(),
            zmp_tracking_rms=_rms(errors),
            zmp_tracking_rms_walking=_rms(errors[walking]) if walking.any() else math.nan,
            real_time_factor=simulated / self._wall if self._wall > 0 else math.nan,
            duration=simulated)
