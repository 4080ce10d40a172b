# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""placo's walk pattern generator (LIPM QP over the supports) on a biped of boxes.

placo's ``HumanoidRobot`` loads a URDF with the frames ``trunk``, ``left_foot``,
``right_foot`` and ``left_hip_yaw`` / ``right_hip_yaw``; :func:`biped_urdf` writes one for
the benchmark: a box trunk and two legs of boxes (hip yaw, roll, pitch, knee, ankle pitch,
roll), the soles at the foot frames' origins.
"""

from __future__ import annotations

import os
import tempfile
from typing import Any

import numpy as np

from ....core.constants import FOOT_LENGTH, FOOT_THICKNESS, FOOT_WIDTH, GRAVITY

HIP_OFFSET = 0.1   # [m] lateral hip offset = half the nominal step width
THIGH = 0.4        # [m]
SHIN = 0.4         # [m]
ANKLE = 0.05       # [m]


def _box_link(name: str, mass: float, size: tuple[float, float, float],
              offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> str:
    x, y, z = size
    ixx, iyy, izz = (mass * (y * y + z * z) / 12.0, mass * (x * x + z * z) / 12.0,
                     mass * (x * x + y * y) / 12.0)
    xyz = ' '.join(f'{v:g}' for v in offset)
    box = f'<origin xyz="{xyz}"/><geometry><box size="{x:g} {y:g} {z:g}"/></geometry>'
    return (f'  <link name="{name}">\n'
            f'    <inertial><mass value="{mass:g}"/><origin xyz="{xyz}"/>'
            f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" '
            f'izz="{izz:.6g}"/></inertial>\n'
            f'    <visual>{box}</visual>\n    <collision>{box}</collision>\n  </link>\n')


def _joint(name: str, parent: str, child: str, xyz: str, axis: str) -> str:
    return (f'  <joint name="{name}" type="revolute">\n'
            f'    <parent link="{parent}"/><child link="{child}"/>\n'
            f'    <origin xyz="{xyz}"/><axis xyz="{axis}"/>\n'
            '    <limit lower="-1.5" upper="1.5" effort="200" velocity="10"/>\n  </joint>\n')


def biped_urdf() -> str:
    """URDF text of the benchmark biped: 30 kg trunk, two 9.3 kg legs of boxes."""
    parts = ['<?xml version="1.0"?>\n',
             '<!-- Copyright 2026 bipedplan maintainers. Licensed under the Apache License, '
             'Version 2.0. A biped of boxes for bipedplan bench (placo baseline). -->\n',
             '<robot name="bipedplan_bench_biped">\n',
             _box_link('trunk', 30.0, (0.2, 0.3, 0.4), (0.0, 0.0, 0.2))]
    for side, sign in (('left', 1.0), ('right', -1.0)):
        chain = [('hip_yaw', f'0 {sign * HIP_OFFSET:g} 0', '0 0 1', 0.5, (0.05, 0.05, 0.05),
                  (0.0, 0.0, 0.0)),
                 ('hip_roll', '0 0 0', '1 0 0', 0.5, (0.05, 0.05, 0.05), (0.0, 0.0, 0.0)),
                 ('hip_pitch', '0 0 0', '0 1 0', 4.0, (0.08, 0.08, THIGH), (0, 0, -THIGH / 2)),
                 ('knee', f'0 0 {-THIGH:g}', '0 1 0', 3.0, (0.07, 0.07, SHIN),
                  (0, 0, -SHIN / 2)),
                 ('ankle_pitch', f'0 0 {-SHIN:g}', '0 1 0', 0.3, (0.04, 0.04, 0.04),
                  (0.0, 0.0, 0.0)),
                 ('ankle_roll', f'0 0 {-ANKLE:g}', '1 0 0', 1.0,
                  (FOOT_LENGTH, FOOT_WIDTH, FOOT_THICKNESS), (0.0, 0.0, 0.5 * FOOT_THICKNESS))]
        parent = 'trunk'
        for k, (joint, xyz, axis, mass, size, offset) in enumerate(chain):
            child = f'{side}_foot' if k == len(chain) - 1 else f'{side}_{joint}_link'
            parts.append(_joint(f'{side}_{joint}', parent, child, xyz, axis))
            parts.append(_box_link(child, mass, size, offset))
            parent = child
    parts.append('</robot>\n')
    return ''.join(parts)


def write_urdf(directory: str | None = None) -> str:
    """Write :func:`biped_urdf` to ``directory`` (a new temporary one by default)."""
    directory = directory or tempfile.mkdtemp(prefix='bipedplan_biped_')
    path = os.path.join(directory, 'robot.urdf')
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(biped_urdf())
    return path


class PlacoWalk:
    """placo's walk pattern generator with the benchmark's gait parameters.

    Args:
        step_duration: Single support duration [s] (no double support: the step basis).
        com_height: LIPM height [m] (placo's ``walk_com_height``).
        step_length: Forward step [m] of the repetitive footstep planner.
        steps: Footsteps planned.
        timesteps_per_step: Samples of one single support (placo's dt = duration / this).
        horizon: Planned horizon [s] (placo's ``planned_timesteps`` = horizon / dt).
    """

    def __init__(self, step_duration: float = 0.5, com_height: float = 0.8,
                 step_length: float = 0.2, width: float = 0.2, steps: int = 6,
                 timesteps_per_step: int = 10, horizon: float = 1.6,
                 max_step: float = 0.4) -> None:
        import placo

        self._placo = placo
        p = placo.HumanoidParameters()
        p.single_support_duration = step_duration
        p.single_support_timesteps = timesteps_per_step
        p.double_support_ratio = 0.0
        p.startend_double_support_ratio = 1.0
        p.walk_com_height = com_height
        p.feet_spacing = width
        p.foot_length = FOOT_LENGTH
        p.foot_width = FOOT_WIDTH
        p.zmp_margin = 0.0
        p.walk_max_dx_forward = max_step
        p.walk_max_dx_backward = max_step
        p.walk_max_dy = 0.2
        p.walk_max_dtheta = 0.3
        p.planned_timesteps = int(round(horizon / p.dt()))
        # update_supports' QP: where the next ZMP may be in a right support's frame (mirrored
        # for a left one) and the DCM offset box; empty by default (placo raises), and
        # placo's polygon constraint wants the vertices clockwise.
        p.op_space_polygon = [np.array(v) for v in ((-max_step, 0.4), (max_step, 0.4),
                                                    (max_step, 0.05), (-max_step, 0.05))]
        p.dcm_offset_polygon = [np.array(v) for v in ((-0.1, 0.05), (0.1, 0.05),
                                                      (0.1, -0.05), (-0.1, -0.05))]
        self.parameters = p
        self.omega = float(np.sqrt(GRAVITY / com_height))
        self.urdf = write_urdf()
        self.robot = placo.HumanoidRobot(self.urdf)
        self.robot.update_kinematics()
        self.wpg = placo.WalkPatternGenerator(self.robot, p)
        self.footsteps_planner = placo.FootstepsPlannerRepetitive(p)
        self.footsteps_planner.configure(step_length, 0.0, 0.0, steps)
        self.trajectory = None
        self.supports = None

    def plan(self, com: np.ndarray | None = None) -> Any:
        """First plan from standing (CoM ``com`` (3,) [m], default above the feet)."""
        placo = self._placo
        left = placo.flatten_on_floor(self.robot.get_T_world_left())
        right = placo.flatten_on_floor(self.robot.get_T_world_right())
        footsteps = self.footsteps_planner.plan(placo.HumanoidRobot_Side.left, left, right)
        self.supports = placo.FootstepsPlanner.make_supports(
            footsteps, 0.0, True, self.parameters.has_double_support(), True)
        if com is None:
            mid = 0.5 * (left[:3, 3] + right[:3, 3])
            com = np.array([mid[0], mid[1], self.parameters.walk_com_height])
        self.trajectory = self.wpg.plan(self.supports, com, 0.0)
        return self.trajectory

    def can_replan(self, t: float) -> bool:
        """placo replans only where a support can be replaced (not the last ones)."""
        return bool(self.wpg.can_replan_supports(self.trajectory, t))

    def replan(self, t: float, last: float) -> Any:
        """Re-plan the supports (footstep planner) and the CoM from time ``t`` [s]."""
        supports = self.wpg.replan_supports(self.footsteps_planner, self.trajectory, t, last)
        self.supports = supports
        self.trajectory = self.wpg.replan(supports, self.trajectory, t)
        return self.trajectory

    def update_supports(self, t: float, dcm: np.ndarray) -> Any:
        """placo's DCM viability update of the current step (timing and target)."""
        self.supports = self.wpg.update_supports(t, self.supports, np.asarray(dcm[:2], float))
        return self.supports

    def sample(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """CoM, ZMP and DCM (N, 2) [m] of the current trajectory."""
        traj = self.trajectory
        com = np.array([traj.get_p_world_CoM(t)[:2] for t in times])
        zmp = np.array([traj.get_p_world_ZMP(t, self.omega)[:2] for t in times])
        dcm = np.array([traj.get_p_world_DCM(t, self.omega)[:2] for t in times])
        return {'com': com, 'zmp': zmp, 'dcm': dcm}
