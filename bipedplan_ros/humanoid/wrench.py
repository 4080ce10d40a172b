# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""Contact wrenches that realise a desired ZMP, and the joint torques that produce them.

The LIP's ground reaction is one force along the line from the ZMP :math:`p` to the CoM,

.. math:: f = m \begin{pmatrix} \omega^2 (x_c - p) \\ g \end{pmatrix},

applied at :math:`p` on the ground (eq. (1) of the paper read as a force balance). On two
feet it is shared along the segment between the soles' centres: the share of each foot is
where :math:`p` projects on that segment, and each foot's centre of pressure is its centre
moved by what the projection left over, kept on its sole.

With the wrenches :math:`w_i` on the soles, the actuated rows of the equation of motion
:math:`M \ddot q + h = S^\top \tau + \sum_i J_i^\top w_i` give the
feed-forward torque :math:`\tau = (M \ddot q + h - \sum_i J_i^\top w_i)_{act}`, with
:math:`\ddot q` the joints' planned accelerations: inertia, gravity and Coriolis of every
link plus what the stance legs must push.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..core.constants import FOOT_LENGTH, FOOT_WIDTH


def _sole_clamp(point: np.ndarray, centre: np.ndarray, yaw: float,
                margin: float) -> np.ndarray:
    """``point`` (2,) moved inside the sole at ``centre`` with heading ``yaw``.

    It is kept ``margin`` [m] from the sole's edges.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[c, s], [-s, c]]) @ (point - centre)
    half = np.array([FOOT_LENGTH / 2 - margin, FOOT_WIDTH / 2 - margin])
    local = np.clip(local, -half, half)
    return centre + np.array([[c, -s], [s, c]]) @ local


def foot_shares(zmp: np.ndarray, soles: dict[str, tuple[np.ndarray, float]],
                margin: float = 0.01) -> dict[str, tuple[float, np.ndarray]]:
    """How the ground reaction at ``zmp`` splits between the support soles.

    Returns:
        Per side: (share of the total force [-], centre of pressure on that sole (2,) [m]);
        empty without a support sole.
    """
    sides = list(soles)
    if not sides:
        return {}                         # (in the air: no ground reaction)
    if len(sides) == 1:
        centre, yaw = soles[sides[0]]
        return {sides[0]: (1.0, _sole_clamp(zmp, centre, yaw, margin))}
    (a, yaw_a), (b, yaw_b) = soles[sides[0]], soles[sides[1]]
    axis = b - a
    length2 = float(axis @ axis)
    share_b = 0.5 if length2 < 1e-12 else float(np.clip((zmp - a) @ axis / length2, 0.0, 1.0))
    offset = zmp - (a + share_b * axis)
    return {sides[0]: (1.0 - share_b, _sole_clamp(a + offset, a, yaw_a, margin)),
            sides[1]: (share_b, _sole_clamp(b + offset, b, yaw_b, margin))}


class FeedForward:
    """Feed-forward joint torques for desired sole wrenches.

    Computed on the controller's own copy of the model: it never reads the simulation's
    data.

    Args:
        biped: The :class:`~bipedplan_ros.humanoid.model.Biped`.
    """

    def __init__(self, biped) -> None:
        self.biped = biped
        self.data = mujoco.MjData(biped.model)
        nv = biped.model.nv
        self._jacp = np.zeros((3, nv))
        self._jacr = np.zeros((3, nv))
        self._bias = np.zeros(nv)
        self._acceleration = np.zeros(nv)
        self._inertial = np.zeros(nv)

    def update(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Take the measured configuration and velocity: kinematics and bias forces."""
        model, data = self.biped.model, self.data
        data.qpos[:] = qpos
        data.qvel[:] = qvel
        # (Only what the bias forces and the Jacobians need: no collision detection.)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_comVel(model, data)
        mujoco.mj_rne(model, data, 0, self._bias)
        mujoco.mj_makeM(model, data)

    def torques(self, wrenches: dict[str, tuple[np.ndarray, np.ndarray]],
                joint_acceleration: np.ndarray | None = None) -> np.ndarray:
        r"""Actuated torques [Nm] (12,) on the state of the last :meth:`update`.

        .. math:: \tau = (M \ddot q + h - \sum_i J_i^\top w_i)_{act}

        Args:
            wrenches: Per side, the ground's force on the sole (3,) [N] and where it acts
                (3,) [m], world frame.
            joint_acceleration: Desired accelerations of the actuated joints [rad/s^2]
                (12,), the floating base's taken as zero; None for none.
        """
        model, data = self.biped.model, self.data
        generalized = self._bias.copy()
        if joint_acceleration is not None:
            self._acceleration[self.biped.dof_index] = joint_acceleration
            mujoco.mj_mulM(model, data, self._inertial, self._acceleration)
            generalized += self._inertial
        for side, (force, point) in wrenches.items():
            body = model.site_bodyid[self.biped.sole_sites[side]]
            mujoco.mj_jac(model, data, self._jacp, self._jacr, point, body)
            generalized -= self._jacp.T @ force
        return generalized[self.biped.dof_index]
