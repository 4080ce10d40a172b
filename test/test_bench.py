# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The benchmark baselines' maths on tiny cases (no timing asserts)."""

import math

import numpy as np
import pytest

from bipedplan_ros.tools.bench.baselines.gait import lip_step, walk_gait
from bipedplan_ros.tools.bench.baselines.preview import preview_gains, track

OMEGA = math.sqrt(9.81 / 0.8)


def test_lip_step_solves_the_pendulum_equation():
    """lip_step matches the closed form x(t) = p + (x0 - p) cosh + v0 sinh / omega."""
    x, v = lip_step(OMEGA, np.array([0.03]), np.array([0.2]), np.array([0.01]), 0.3)
    c, s = math.cosh(OMEGA * 0.3), math.sinh(OMEGA * 0.3)
    assert x[0] == pytest.approx(0.01 + 0.02 * c + 0.2 * s / OMEGA, abs=1e-12)
    assert v[0] == pytest.approx(0.02 * OMEGA * s + 0.2 * c, abs=1e-12)


def test_gait_support_switches_at_touchdowns():
    """The walk's support centre is the foothold between touchdowns, between feet at rest."""
    gait = walk_gait(4, 0.2, 0.2, 0.5, 1.0)
    centre, lower, upper = gait.support(np.array([0.2, 0.7, 1.2, 10.0]))
    np.testing.assert_allclose(centre, [[0.0, 0.0], [0.0, -0.1], [0.2, 0.1], [0.6, 0.0]])
    assert np.all(lower <= centre) and np.all(centre <= upper)


def test_preview_gains_satisfy_the_riccati_equation_structure():
    """The first preview gain is minus the integral gain and the gains decay (Katayama)."""
    gains = preview_gains(0.005, 1.6)
    assert gains.g_d.size == 320
    assert gains.g_d[0] == pytest.approx(-gains.g_i)
    assert abs(gains.g_d[-1]) < 0.02 * abs(gains.g_d).max()


def test_preview_control_tracks_a_zmp_step():
    """Preview control's ZMP follows a 0.1 m step within 1 mm from 0.3 s after it on."""
    gains = preview_gains(0.005, 1.6)
    reference = np.r_[np.zeros(400), 0.1 * np.ones(1000)]
    out = track(gains, reference)
    assert np.max(np.abs(out['zmp'][460:] - 0.1)) < 1e-3
    assert np.max(np.abs(out['zmp'][:340])) < 2e-3      # anticipation starts late
    assert out['com'][-1] == pytest.approx(0.1, abs=1e-4)


def test_preview_control_clipped_zmp_stays_in_the_foot():
    """With the ZMP clipped to +-0.1 m, a small push is absorbed with the ZMP in the foot."""
    gains = preview_gains(0.005, 1.6)
    n = 1200 + gains.g_d.size + 1
    out = track(gains, np.zeros(n), -0.1 * np.ones(n), 0.1 * np.ones(n), pushes={0: 0.1})
    assert np.max(np.abs(out['zmp'])) <= 0.1 + 1e-12
    assert abs(out['velocity'][-1]) < 1e-3 and abs(out['com'][-1]) < 1e-3


def test_mpc_in_place_update_matches_a_rebuild():
    """The in-place MPC (e re-stacked) gives the rebuilt MPC's jerks after the bounds move."""
    pytest.importorskip('qpmpc')
    pytest.importorskip('quadprog')
    from bipedplan_ros.tools.bench.baselines.lipm_mpc import LipmMpc

    gait = walk_gait(4, 0.2, 0.2, 0.5, 1.0, 0.1)
    state = np.array([0.02, 0.1, 0.0])
    inplace = LipmMpc(gait, 0, OMEGA, solver='quadprog', mode='inplace')
    inplace.solve(0.0, state)
    for t in (0.6, 1.3):              # the support moved under the horizon
        rebuilt = LipmMpc(gait, 0, OMEGA, solver='quadprog', mode='rebuild').solve(t, state)
        np.testing.assert_allclose(inplace.solve(t, state), rebuilt, atol=1e-8)


def test_mpc_keeps_the_predicted_zmp_in_the_support():
    """Every constrained sample of the MPC's predicted ZMP lies in the fixed support."""
    pytest.importorskip('qpmpc')
    pytest.importorskip('quadprog')
    from bipedplan_ros.tools.bench.baselines.lipm_mpc import LipmMpc

    gait = walk_gait(4, 0.2, 0.2, 0.5, 1.0, 0.1)
    mpc = LipmMpc(gait, 0, OMEGA, solver='quadprog', mode='rebuild')
    t, state = 1.1, np.array([0.15, 0.35, 0.0])
    zmp = mpc.predicted_zmp(state, mpc.solve(t, state))
    _, lower, upper = gait.support(t + mpc.offsets)
    assert np.all(zmp[1:] >= lower[1:, 0] - 1e-6) and np.all(zmp[1:] <= upper[1:, 0] + 1e-6)


def test_placo_walks_on_the_box_biped():
    """placo loads the box biped's URDF and its planned ZMP reaches each footstep."""
    pytest.importorskip('placo')
    from bipedplan_ros.tools.bench.baselines.placo_wpg import PlacoWalk

    walk = PlacoWalk(steps=4)
    assert {'trunk', 'left_foot', 'right_foot', 'left_hip_yaw'} <= set(
        walk.robot.frame_names())
    traj = walk.plan()
    t = 1.25                          # mid single support of the first step
    support = traj.get_support(t)
    zmp = traj.get_p_world_ZMP(t, walk.omega)[:2]
    assert not traj.support_is_both(t)
    assert np.linalg.norm(zmp - support.frame()[:2, 3]) < 0.02
