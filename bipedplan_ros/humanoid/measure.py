# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What the simulation measures on the robot: CoM state, centre of pressure, falls.

All read from a MuJoCo ``MjData`` after a physics step; nothing here changes the state.
"""

from __future__ import annotations

import mujoco
import numpy as np

FALL_HEIGHT = 0.45   # [m] a torso origin (the pelvis) lower than this has fallen


def com_state(biped, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """Whole-body CoM [m] (3,) and its velocity [m/s] (3,).

    MuJoCo's ``subtree_com`` and ``subtree_linvel`` of the root body, for the positions
    and velocities in ``data`` (the position stage must have run, e.g. ``mj_step1``).
    """
    mujoco.mj_subtreeVel(biped.model, data)
    root = biped.root_body
    return data.subtree_com[root].copy(), data.subtree_linvel[root].copy()


def momentum_velocity(biped, data: mujoco.MjData, height: float) -> np.ndarray:
    r"""The CoM velocity the centroidal angular momentum :math:`L` lends [m/s] (2,).

    About the CoM, the moment balance of the whole robot on flat ground is

    .. math:: \ddot x_c = \omega^2 (x_c - p_x) - \frac{\dot L_y}{m z_c}, \qquad
              \ddot y_c = \omega^2 (y_c - p_y) + \frac{\dot L_x}{m z_c},

    so :math:`\dot x_c + L_y / (m z_c)` and :math:`\dot y_c - L_x / (m z_c)` obey the LIP
    exactly. A swinging leg trades angular momentum back and forth within every step;
    added to the measured velocity this term takes that exchange out of the state the
    planner sees, which would otherwise read it as a push. Needs :func:`com_state` first
    (``subtree_angmom``).
    """
    momentum = data.subtree_angmom[biped.root_body]
    scale = 1.0 / (biped.total_mass * height)
    return np.array([momentum[1] * scale, -momentum[0] * scale])


class ContactReader:
    """Centre of pressure and floor contacts of the soles.

    Args:
        biped: The :class:`~bipedplan_ros.humanoid.model.Biped`.
    """

    def __init__(self, biped) -> None:
        self.biped = biped
        model = biped.model
        self.floor = model.geom('floor').id
        self.soles = {geom: side for side, geom in biped.sole_geoms.items()}
        self._force = np.zeros(6)

    def floor_contacts(self, data: mujoco.MjData):
        """(contact index, robot geom) of every contact with the floor."""
        for i in range(data.ncon):
            contact = data.contact[i]
            if contact.geom1 == self.floor:
                yield i, int(contact.geom2)
            elif contact.geom2 == self.floor:
                yield i, int(contact.geom1)

    def centre_of_pressure(self, data: mujoco.MjData) -> tuple[np.ndarray | None, float]:
        """Centre of pressure [m] (2,) and sum [N] of the floor's normal forces on the soles.

        (None, 0) when no sole touches the floor.

        On a flat floor at z = 0 the tangential forces act in the floor plane and add no
        moment about it, so the centre of pressure is the ZMP.
        """
        total = 0.0
        moment = np.zeros(2)
        for i, geom in self.floor_contacts(data):
            if geom not in self.soles:
                continue
            mujoco.mj_contactForce(self.biped.model, data, i, self._force)
            normal = abs(self._force[0])
            total += normal
            moment += normal * data.contact[i].pos[:2]
        if total <= 1e-6:
            return None, 0.0
        return moment / total, total

    def fallen(self, data: mujoco.MjData) -> bool:
        """Whether the robot has fallen.

        The torso is below :data:`FALL_HEIGHT`, or a body other than a sole touches the
        floor.
        """
        if data.xpos[self.biped.root_body][2] < FALL_HEIGHT:
            return True
        return any(geom not in self.soles for _, geom in self.floor_contacts(data))
