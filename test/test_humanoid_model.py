# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The biped model: the planner's sizes, and it stands on a plain posture hold."""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip('mujoco')

from bipedplan_ros import PlannerParams  # noqa: E402
from bipedplan_ros.core.constants import FOOT_LENGTH, FOOT_WIDTH  # noqa: E402
from bipedplan_ros.humanoid.model import load_biped, model_path, SIDES  # noqa: E402


@pytest.fixture(scope='module')
def biped():
    return load_biped()


def test_model_file_is_found() -> None:
    """The model file is found from the checkout or the install."""
    assert model_path().name == 'biped.xml'


def test_masses_match_planner_defaults(biped) -> None:
    """Total mass and each leg's mass are the planner's total_mass and swing_leg_mass."""
    params = PlannerParams()
    assert biped.total_mass == pytest.approx(params.total_mass)
    for side in SIDES:
        assert biped.leg_mass(side) == pytest.approx(params.swing_leg_mass)


def test_sole_is_the_planner_foot(biped) -> None:
    """Each sole is a FOOT_LENGTH x FOOT_WIDTH box centred under its site."""
    model = biped.model
    for side in SIDES:
        size = model.geom_size[biped.sole_geoms[side]]
        assert 2 * size[0] == pytest.approx(FOOT_LENGTH)
        assert 2 * size[1] == pytest.approx(FOOT_WIDTH)


def test_stand_keyframe_com_and_soles(biped) -> None:
    """In the stand keyframe the CoM is com_height above the flat soles, centred between them."""
    data = mujoco.MjData(biped.model)
    biped.stand(data)
    com = data.subtree_com[biped.root_body]
    soles = np.array([data.site_xpos[biped.sole_sites[s]] for s in SIDES])
    assert np.abs(soles[:, 2]).max() < 1e-4
    assert com[2] == pytest.approx(PlannerParams().com_height, abs=1e-3)
    assert np.abs(com[:2] - soles[:, :2].mean(axis=0)).max() < 1e-3
    for side in SIDES:
        rotation = data.site_xmat[biped.sole_sites[side]].reshape(3, 3)
        assert rotation[2, 2] == pytest.approx(1.0)


def test_stands_five_seconds_on_posture_hold(biped) -> None:
    """Holding the keyframe posture with the position servos, it stands 5 s on flat feet."""
    model = biped.model
    data = mujoco.MjData(model)
    biped.stand(data)
    start = data.subtree_com[biped.root_body].copy()
    for _ in range(round(5.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    com = data.subtree_com[biped.root_body]
    # (The servos alone let the bent knees sag a little: the CoM settles back and lower,
    # well inside the support, the soles flat and the only bodies on the floor.)
    assert abs(com[2] - start[2]) < 0.03
    assert abs(com[0] - start[0]) < 0.05 and abs(com[1] - start[1]) < 0.01
    touching = {model.geom_bodyid[g] for c in data.contact[:data.ncon]
                for g in (c.geom1, c.geom2) if g != model.geom('floor').id}
    assert touching == {model.geom_bodyid[biped.sole_geoms[s]] for s in SIDES}
    # (The servos alone damp the sway on the ankles lightly: it is small, not zero.)
    assert np.abs(data.qvel).max() < 0.1
