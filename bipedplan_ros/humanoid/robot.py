# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The simulated biped: MuJoCo physics, the whole-body controller, what it measures.

:class:`HumanoidRobot` is the robot side of a closed loop, with no planner: each control
period it is given the references (ZMP and soles at that time, :class:`~.controller.
References`), the controller turns them into servo targets held over the period, and the
physics runs ``substeps`` steps of the model's 1 ms. The planner side is either the
in-process loop (:mod:`.sim`) or the ``humanoid_sim`` node's topics.

A push is a horizontal force on the torso for ``duration`` seconds that changes the CoM
velocity by the push's Δv: the force is :math:`M \Delta v / T`, since an external
impulse changes the total momentum by exactly that.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import mujoco
import numpy as np

from .controller import ControllerGains, JointCommand, Measured, References, WholeBodyController
from .feet import SIDES
from .measure import com_state, ContactReader, momentum_velocity
from .model import Biped, load_biped
from ..core.footsteps import Footstep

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


class HumanoidRobot:
    """The biped standing in its keyframe, driven one control period at a time.

    Args:
        com_height: LIP height the controller holds [m].
        gravity: [m/s^2] (the model's gravity is MuJoCo's default, 9.81).
        biped: The model; loaded from the package by default.
        control_period: [s], a whole number of physics steps.
        gains: Controller gains.
    """

    def __init__(self, com_height: float, gravity: float, biped: Biped | None = None,
                 control_period: float = CONTROL_PERIOD,
                 gains: ControllerGains | None = None) -> None:
        self.biped = biped or load_biped()
        self.model = self.biped.model
        self.data = mujoco.MjData(self.model)
        self.substeps = max(1, round(control_period / self.model.opt.timestep))
        self.control_period = self.substeps * self.model.opt.timestep
        self.biped.stand(self.data)            # (positions and velocities computed)
        self.contacts = ContactReader(self.biped)
        self.controller = WholeBodyController(self.biped, com_height, self.control_period,
                                              gravity, gains)
        self.pushes: list[Push] = []
        self.fall_time = math.nan
        self.cop: np.ndarray | None = None
        self.command: JointCommand | None = None
        self.measured = self.measure()
        self.controller.reset(self.measured)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    @property
    def fallen(self) -> bool:
        """The fall detector has fired."""
        return not math.isnan(self.fall_time)

    def measure(self) -> Measured:
        """The measured state now: configuration, whole-body CoM and its velocity."""
        com, velocity = com_state(self.biped, self.data)
        return Measured(self.time, self.data.qpos.copy(), self.data.qvel.copy(), com, velocity)

    def planner_velocity(self) -> np.ndarray:
        """The CoM velocity to plan from [m/s] (2,).

        The measured one plus what the centroidal angular momentum lends it
        (:func:`~.measure.momentum_velocity`).
        """
        return self.measured.com_velocity[:2] + momentum_velocity(
            self.biped, self.data, self.controller.com_height)

    def feet_on_floor(self) -> dict[str, Footstep]:
        """Where the soles are, as footholds (for a planner's initial feet)."""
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

    def add_push(self, push: Push) -> None:
        """Schedule a push."""
        self.pushes.append(push)

    def push_force(self, t: float) -> np.ndarray:
        """The horizontal force on the torso at ``t`` [N] (2,): M Δv / T during each push."""
        force = np.zeros(2)
        for push in self.pushes:
            if push.time <= t < push.time + push.duration:
                force += self.biped.total_mass * np.asarray(push.velocity) / push.duration
        return force

    def step(self, references: References) -> JointCommand:
        """Control on ``references`` and simulate one control period; then measure.

        Sets :attr:`cop` (the centre of pressure of the period's first physics step, None
        in the air), :attr:`measured` (the state at the period's end) and, once,
        :attr:`fall_time`.
        """
        model, data, root = self.model, self.data, self.biped.root_body
        command = self.controller.step(self.measured, references)
        data.ctrl[:] = command.actuator_controls(self.biped.kp, self.biped.kv)
        for k in range(self.substeps):
            data.xfrc_applied[root, :2] = self.push_force(self.time)
            if k == 0:
                mujoco.mj_step2(model, data)   # (the first stage ran with the measurement)
                self.cop, _ = self.contacts.centre_of_pressure(data)
            else:
                mujoco.mj_step(model, data)
        mujoco.mj_step1(model, data)           # positions and velocities of the new state
        self.measured = self.measure()
        self.command = command
        if not self.fallen and self.contacts.fallen(data):
            self.fall_time = self.time
        return command
