# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The package's 12-DoF biped model (``models/biped.xml``): where it is and its names.

:class:`Biped` is what the controller and the simulation need to know about the model —
the free joint, the soles, the actuated joints in actuator order and their servo gains —
looked up once by name, so nothing else indexes MuJoCo arrays by hand.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import sys

import mujoco
import numpy as np

MODEL_FILE = 'biped.xml'
SIDES = ('left', 'right')
LEG_JOINTS = ('hip_yaw', 'hip_roll', 'hip_pitch', 'knee', 'ankle_pitch', 'ankle_roll')
ROOT_BODY = 'torso'
STAND_KEY = 'stand'


def model_path(name: str = MODEL_FILE) -> Path:
    """The installed model file.

    Looked for in the colcon share directory, the pip prefix's
    ``share/bipedplan/models``, then the checkout's ``models/``.

    Raises:
        FileNotFoundError: it is in none of them.
    """
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory('bipedplan')) / 'models' / name)
    except (ImportError, LookupError, OSError, ValueError):   # (no ament index)
        candidates = []
    candidates.append(Path(sys.prefix) / 'share' / 'bipedplan' / 'models' / name)
    candidates.append(Path(__file__).resolve().parents[2] / 'models' / name)
    for path in candidates:
        if path.is_file():
            return path
    raise FileNotFoundError(f'{name} not found in ' + ', '.join(str(p) for p in candidates))


@dataclass(frozen=True)
class Biped:
    """A loaded biped model and the indices of what the controller uses.

    Attributes:
        model: The MuJoCo model.
        root_body: Body id of the torso (the free-floating base, root of the CoM subtree).
        sole_sites: Site id of each sole's centre (bottom face), by side.
        sole_geoms: Geom id of each sole, by side.
        joint_names: The 12 actuated joints in actuator order.
        qpos_index: Their qpos addresses (12,).
        dof_index: Their dof addresses (12,).
        kp: Position gain of each actuator [Nm/rad] (12,).
        kv: Velocity gain of each actuator [Nm s/rad] (12,).
        torque_limit: Peak torque of each actuator [Nm] (12,).
    """

    model: mujoco.MjModel
    root_body: int
    sole_sites: dict[str, int]
    sole_geoms: dict[str, int]
    joint_names: tuple[str, ...]
    qpos_index: np.ndarray
    dof_index: np.ndarray
    kp: np.ndarray
    kv: np.ndarray
    torque_limit: np.ndarray

    @property
    def total_mass(self) -> float:
        """Mass of the whole robot [kg]."""
        return float(self.model.body_subtreemass[self.root_body])

    def leg_mass(self, side: str) -> float:
        """Mass of everything below the pelvis on one side [kg]."""
        body = self.model.body(f'{side}_hip_yaw_link').id
        return float(self.model.body_subtreemass[body])

    def stand(self, data: mujoco.MjData) -> None:
        """Reset ``data`` to the bent-knee standing keyframe and run forward kinematics."""
        mujoco.mj_resetDataKeyframe(self.model, data, self.model.key(STAND_KEY).id)
        mujoco.mj_forward(self.model, data)

    def stand_posture(self) -> np.ndarray:
        """The full configuration of the standing keyframe (nq,)."""
        return self.model.key(STAND_KEY).qpos.copy()

    def joint_positions(self, qpos: np.ndarray) -> np.ndarray:
        """The actuated joints' angles from a full configuration [rad] (12,)."""
        return qpos[self.qpos_index]

    def joint_velocities(self, qvel: np.ndarray) -> np.ndarray:
        """The actuated joints' velocities from a full velocity [rad/s] (12,)."""
        return qvel[self.dof_index]


def load_biped(path: str | Path | None = None) -> Biped:
    """Load the biped (by default :func:`model_path`) and look its parts up by name."""
    model = mujoco.MjModel.from_xml_path(str(path or model_path()))
    names = tuple(f'{side}_{joint}' for side in SIDES for joint in LEG_JOINTS)
    actuated = tuple(model.joint(model.actuator_trnid[a, 0]).name for a in range(model.nu))
    if actuated != names:
        raise ValueError(f'actuators drive {actuated}, expected {names}')
    joints = [model.joint(n) for n in names]
    return Biped(
        model=model,
        root_body=model.body(ROOT_BODY).id,
        sole_sites={s: model.site(f'{s}_sole').id for s in SIDES},
        sole_geoms={s: model.geom(f'{s}_sole').id for s in SIDES},
        joint_names=names,
        qpos_index=np.array([int(j.qposadr[0]) for j in joints]),
        dof_index=np.array([int(j.dofadr[0]) for j in joints]),
        kp=model.actuator_gainprm[:, 0].copy(),
        kv=-model.actuator_biasprm[:, 2].copy(),
        torque_limit=model.actuator_forcerange[:, 1].copy(),
    )
