# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Whole-body controller: CoM and sole references to joint targets and torques.

One class, :class:`WholeBodyController`, with one call per control period,
``step(measured, references) -> JointCommand``; a user can swap in their own with the
same call. Each period it

1. takes the ZMP to realise, :math:`p_d`: the planned ZMP plus a capture-point feedback
   :math:`k_\xi (\xi - \xi_{ref})` (zero by default: the planner replans from every
   measured state, so its capture point is the measured one), kept where the support
   soles can put it (:func:`~.wrench.foot_shares`);
2. asks for the LIP acceleration of the *measured* CoM about it,
   :math:`\ddot x_c = \omega^2 (x_c - p_d)` (eq. (1)), less (a share of) what the IK
   motion's centroidal angular momentum rate :math:`\dot L` takes, :math:`\dot L_y /
   (m z_c)` in x (the moment balance of :func:`~.measure.momentum_velocity`), so that the
   centre of pressure stays at :math:`p_d` while a leg swings; and integrates a commanded
   CoM from it, pulled towards the measured CoM and velocity so the two never drift apart;
3. solves a differential IK (mink) from the measured floating base and its own last
   joint command, for the commanded CoM at ``com_height``, both soles (a supporting one
   where it touched down, a swinging one on its reference), the torso upright along the
   feet's heading, and a posture close to the standing one;
4. sends the IK joint positions and velocities as servo targets, with the feed-forward
   torques of the IK's joint accelerations and of the soles pushing the LIP's ground
   reaction at :math:`p_d`, on the measured configuration (:class:`~.wrench.FeedForward`).

Why each part is there (measured on the biped): open-loop IK falls, the servos' lag
making the body lag the IK and the ZMP run off the foot. Without the ground-reaction
feed-forward the servos sag under the load; without the inertial one the swing foot lags
its reference and lands late, the CoP stays on the rear foot through the double support
and every step speeds the robot up; an IK on its own floating base instead of the
measured one lets yaw and pitch errors accumulate in where the feet land; without the
angular momentum term the swing leg moves the CoP by +-5 cm within every step.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import mink
import mujoco
import numpy as np

from .feet import SIDES, SoleReference
from .measure import momentum_velocity
from .wrench import FeedForward, foot_shares
from ..core.basis import quintic_coefficients
from ..core.constants import GRAVITY

LIFT_BLEND = 0.15    # [s] time a swing takes to go from where the foot is to its reference
_LIFT_QUINTIC = quintic_coefficients(LIFT_BLEND)


@dataclass(frozen=True)
class ControllerGains:
    """Gains of :class:`WholeBodyController`; units in brackets."""

    dcm_feedback: float = 0.0       # [-] k_xi: ZMP shift per metre of capture-point error
    com_position_pull: float = 2.0  # [1/s] commanded CoM towards the measured one
    com_velocity_pull: float = 20.0  # [1/s] commanded CoM velocity towards the measured one
    com_cost: float = 10.0          # IK weights
    sole_position_cost: float = 20.0
    sole_orientation_cost: float = 5.0
    torso_cost: float = 2.0
    posture_cost: float = 0.02
    ik_damping: float = 1e-4
    sole_margin: float = 0.01       # [m] the realised ZMP stays this far inside the soles
    inertia_feedforward: float = 1.0  # [-] share of M qdd of the IK's motion fed forward
    acceleration_filter: float = 0.5  # [-] low-pass of the IK's accelerations
    # [-] share of the IK motion's angular momentum rate fed into the CoM acceleration
    # (0.3-0.5 walk best; the whole of it destabilises: the IK's rate also holds its
    # response to the measured base, which this would feed back)
    momentum_feedforward: float = 0.3


@dataclass(frozen=True)
class Measured:
    """What the controller reads from the robot at one instant.

    Attributes:
        time: [s].
        qpos: Full configuration (free joint first) (nq,).
        qvel: Full velocity (nv,).
        com: Whole-body CoM [m] (3,).
        com_velocity: Its velocity [m/s] (3,).
    """

    time: float
    qpos: np.ndarray
    qvel: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray


@dataclass(frozen=True)
class References:
    """The plan at one instant, as the controller tracks it.

    Attributes:
        zmp: Planned ZMP [m] (2,).
        dcm: Planned capture point [m] (2,).
        soles: Sole references by side (:class:`~.feet.SoleReference`).
    """

    zmp: np.ndarray
    dcm: np.ndarray
    soles: dict[str, SoleReference]


@dataclass(frozen=True)
class JointCommand:
    """Servo targets for the 12 actuated joints, in actuator order.

    Attributes:
        position: [rad] (12,).
        velocity: [rad/s] (12,).
        torque: Feed-forward [Nm] (12,).
        zmp: The ZMP the controller asked the feet for [m] (2,).
    """

    position: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray
    zmp: np.ndarray

    def actuator_controls(self, kp: np.ndarray, kv: np.ndarray) -> np.ndarray:
        """The ``ctrl`` of position actuators that apply this command.

        A position actuator's force is ``kp (ctrl - q) - kv qdot``; this ``ctrl`` makes it
        ``torque + kp (position - q) + kv (velocity - qdot)``.
        """
        return self.position + (self.torque + kv * self.velocity) / kp


def _yaw_pose(yaw: float, position: np.ndarray) -> mink.SE3:
    """The pose of heading ``yaw`` [rad] at ``position`` (3,) [m].

    Made from its quaternion directly: ``SO3.from_rpy_radians`` composes three rotations
    (~30 us each time, a sixth of the IK's cost at 500 Hz with three targets).
    """
    half = 0.5 * yaw
    return mink.SE3(wxyz_xyz=np.array([math.cos(half), 0.0, 0.0, math.sin(half),
                                       position[0], position[1], position[2]]))


class WholeBodyController:
    """CoM/sole tracking by differential IK with LIP feed-forward (module docstring).

    Args:
        biped: The :class:`~bipedplan_ros.humanoid.model.Biped`.
        com_height: LIP height z_c [m].
        period: Control period [s].
        gravity: [m/s^2].
        gains: :class:`ControllerGains`.
    """

    def __init__(self, biped, com_height: float, period: float, gravity: float = GRAVITY,
                 gains: ControllerGains | None = None) -> None:
        self.biped = biped
        self.com_height = float(com_height)
        self.period = float(period)
        self.gravity = float(gravity)
        self.omega = math.sqrt(gravity / com_height)
        self.gains = gains or ControllerGains()
        self.mass = biped.total_mass
        self.feedforward = FeedForward(biped)
        self._build_ik()
        self._com = np.zeros(3)
        self._com_velocity = np.zeros(3)
        self._anchors: dict[str, tuple[np.ndarray, float]] = {}
        self._lifts: dict[str, tuple[float, np.ndarray, float]] = {}
        self._previous_velocity: np.ndarray | None = None
        self._acceleration = np.zeros(biped.model.nu)
        self._momentum: np.ndarray | None = None
        self._momentum_rate = np.zeros(3)
        self._leg_joints = {side: np.array([i for i, name in enumerate(biped.joint_names)
                                            if name.startswith(side)]) for side in SIDES}

    def _build_ik(self) -> None:
        g, model = self.gains, self.biped.model
        self.configuration = mink.Configuration(model, self.biped.stand_posture())
        self.com_task = mink.ComTask(cost=g.com_cost)
        self.sole_tasks = {side: mink.FrameTask(f'{side}_sole', 'site',
                                                position_cost=g.sole_position_cost,
                                                orientation_cost=g.sole_orientation_cost)
                           for side in SIDES}
        self.torso_task = mink.FrameTask('torso', 'body', position_cost=0.0,
                                         orientation_cost=g.torso_cost)
        self.posture_task = mink.PostureTask(model, cost=g.posture_cost)
        self.posture_task.set_target(self.biped.stand_posture())
        self.tasks = [self.com_task, *self.sole_tasks.values(), self.torso_task,
                      self.posture_task]
        self.limits = [mink.ConfigurationLimit(model)]
        # The limited joints' qpos addresses, row by row of the limit (for _within_limits).
        limit = self.limits[0]
        self._limit_qpos = model.jnt_qposadr[model.dof_jntid[limit.indices]]

    def reset(self, measured: Measured) -> None:
        """Start from the measured state.

        The IK at the measured configuration, the commanded CoM at the measured one.
        """
        self.configuration.update(np.array(measured.qpos, dtype=float))
        self._com = np.array(measured.com, dtype=float)
        self._com_velocity = np.array(measured.com_velocity, dtype=float)
        self._anchors.clear()
        self._lifts.clear()
        self._previous_velocity = None
        self._acceleration[:] = 0.0
        self._momentum = None
        self._momentum_rate[:] = 0.0

    def step(self, measured: Measured, references: References) -> JointCommand:
        """Joint targets and torques for the next control period."""
        self.feedforward.update(measured.qpos, measured.qvel)
        targets = {side: self._sole_target(side, ref, measured.time)
                   for side, ref in references.soles.items()}
        soles = {side: (targets[side][0][:2], targets[side][1])
                 for side, ref in references.soles.items() if ref.support}
        zmp = self._desired_zmp(measured, references)
        shares = foot_shares(zmp, soles, self.gains.sole_margin)
        realised = (sum(share * cop for share, cop in shares.values()) if shares
                    else np.asarray(zmp, dtype=float))
        acceleration = np.zeros(3)
        acceleration[:2] = self.omega**2 * (measured.com[:2] - realised)
        # The CoM acceleration that, with the IK's own angular momentum rate, keeps the
        # centre of pressure at the realised ZMP (the moment balance of measure.py).
        rate = self.gains.momentum_feedforward * self._momentum_rate
        acceleration[:2] += np.array([-rate[1], rate[0]]) / (self.mass * self.com_height)
        self._advance_com(measured, acceleration)
        velocity = self._solve_ik(measured, targets)
        force = self.mass * np.array([acceleration[0], acceleration[1], self.gravity])
        wrenches = {s: (share * force, np.array([cop[0], cop[1], 0.0]))
                    for s, (share, cop) in shares.items()}
        joint_velocity = self.biped.joint_velocities(velocity).copy()
        acceleration = self._joint_acceleration(joint_velocity)
        if acceleration is not None:
            for side in soles:         # (a supporting leg's joints move with the body)
                acceleration[self._leg_joints[side]] = 0.0
        torque = self.feedforward.torques(wrenches, acceleration)
        q = self.configuration.q
        return JointCommand(self.biped.joint_positions(q).copy(), joint_velocity, torque,
                            realised)

    def _joint_acceleration(self, joint_velocity: np.ndarray) -> np.ndarray | None:
        """The IK's joint accelerations, low-passed (None at the first step)."""
        previous, self._previous_velocity = self._previous_velocity, joint_velocity
        if previous is None or self.gains.inertia_feedforward <= 0.0:
            return None
        raw = (joint_velocity - previous) / self.period
        keep = self.gains.acceleration_filter
        self._acceleration = keep * self._acceleration + (1.0 - keep) * raw
        return self.gains.inertia_feedforward * self._acceleration.copy()

    def _sole_target(self, side: str, reference: SoleReference,
                     t: float) -> tuple[np.ndarray, float]:
        """Where the IK holds a sole: position (3,) [m] and yaw [rad].

        A supporting sole stays where it touched down (measured then), so a landing a
        little off the foothold is not dragged over the floor; a swinging one follows its
        reference, plus what the landing was off by, faded out over the first
        :data:`LIFT_BLEND` seconds of the swing.
        """
        if reference.support:
            if side not in self._anchors:
                self._anchors[side] = self._measured_sole(side)
                self._lifts.pop(side, None)
            return self._anchors[side]
        if side in self._anchors:
            position, yaw = self._anchors.pop(side)
            self._lifts[side] = (t, position - reference.position,
                                 yaw - reference.yaw)
        if side not in self._lifts:
            return reference.position, reference.yaw
        start, offset, yaw_offset = self._lifts[side]
        s = min(t - start, LIFT_BLEND)
        fade = 1.0 - float(np.polyval(_LIFT_QUINTIC[::-1], s))
        return reference.position + fade * offset, reference.yaw + fade * yaw_offset

    def _measured_sole(self, side: str) -> tuple[np.ndarray, float]:
        """The sole's measured pose on the floor: position (3,) with z = 0, yaw."""
        data = self.feedforward.data
        site = self.biped.sole_sites[side]
        rotation = data.site_xmat[site].reshape(3, 3)
        position = np.array([*data.site_xpos[site][:2], 0.0])
        return position, math.atan2(rotation[1, 0], rotation[0, 0])

    def _desired_zmp(self, measured: Measured, references: References) -> np.ndarray:
        """The planned ZMP plus the capture-point feedback (zero gain by default).

        The measured capture point takes the CoM velocity plus what the centroidal angular
        momentum lends it (:func:`~.measure.momentum_velocity`), as the planner does.
        """
        if self.gains.dcm_feedback == 0.0:
            return references.zmp
        data = self.feedforward.data
        mujoco.mj_subtreeVel(self.biped.model, data)
        velocity = measured.com_velocity[:2] + momentum_velocity(self.biped, data,
                                                                 self.com_height)
        dcm = measured.com[:2] + velocity / self.omega
        return references.zmp + self.gains.dcm_feedback * (dcm - references.dcm)

    def _advance_com(self, measured: Measured, acceleration: np.ndarray) -> None:
        """Integrate the commanded CoM one period under ``acceleration``.

        It is pulled towards the measured CoM; its height is held at ``com_height``.
        """
        g, dt = self.gains, self.period
        self._com_velocity += dt * (acceleration + g.com_velocity_pull
                                    * (measured.com_velocity - self._com_velocity))
        self._com += dt * (self._com_velocity + g.com_position_pull
                           * (measured.com - self._com))
        self._com[2] = self.com_height
        self._com_velocity[2] = 0.0

    def _solve_ik(self, measured: Measured,
                  soles: dict[str, tuple[np.ndarray, float]]) -> np.ndarray:
        """One IK step; returns the configuration velocity.

        From the measured floating base and the commanded joints towards the commanded CoM
        and the sole targets (position (3,), yaw by side).
        """
        configuration = self.configuration
        configuration.data.qpos[:7] = measured.qpos[:7]
        configuration.update()
        self.com_task.set_target(self._com)
        yaws = []
        for side, task in self.sole_tasks.items():
            position, yaw = soles[side]
            task.set_target(_yaw_pose(yaw, position))
            yaws.append(yaw)
        heading = math.atan2(sum(math.sin(y) for y in yaws), sum(math.cos(y) for y in yaws))
        self.torso_task.set_target(_yaw_pose(heading, np.zeros(3)))
        velocity = self._ik_velocity()
        self._track_momentum(velocity)
        # (No forward kinematics after it: the next step updates from the measured base.)
        mujoco.mj_integratePos(self.biped.model, configuration.data.qpos, velocity,
                               self.period)
        return velocity

    def _ik_velocity(self) -> np.ndarray:
        """The IK QP's minimiser: mink's objective solved directly, daqp only at a limit.

        Without the joint limits the QP is its normal equations, H dq = -c; where that
        step stays within the limits it is the QP's minimiser too, as mink's daqp solve
        would give (to its tolerance), at a third of the cost of building and solving the
        constrained problem (qpsolvers' conversions, the limit rows). Walking, the limits
        are almost never met.
        """
        problem = mink.build_ik(self.configuration, self.tasks, self.period,
                                damping=self.gains.ik_damping, limits=[])
        step = np.linalg.solve(problem.P, -problem.q)
        if not self._within_limits(step):
            return mink.solve_ik(self.configuration, self.tasks, self.period, solver='daqp',
                                 damping=self.gains.ik_damping, limits=self.limits)
        return step / self.period

    def _within_limits(self, step: np.ndarray) -> bool:
        """The displacement ``step`` (nv,) keeps the joints within mink's limit rows."""
        limit, q = self.limits[0], self.configuration.data.qpos[self._limit_qpos]
        moved = step[limit.indices]
        upper = limit.gain * (limit.upper[self._limit_qpos] - q)
        lower = limit.gain * (q - limit.lower[self._limit_qpos])
        return bool(np.all(moved <= upper) and np.all(-moved <= lower))

    def _track_momentum(self, velocity: np.ndarray) -> None:
        """The centroidal angular momentum of the IK's motion and its rate, low-passed."""
        model, data = self.biped.model, self.configuration.data
        data.qvel[:] = velocity
        mujoco.mj_comVel(model, data)
        mujoco.mj_subtreeVel(model, data)
        momentum = data.subtree_angmom[self.biped.root_body].copy()
        if self._momentum is not None:
            keep = self.gains.acceleration_filter
            raw = (momentum - self._momentum) / self.period
            self._momentum_rate = keep * self._momentum_rate + (1.0 - keep) * raw
        self._momentum = momentum
