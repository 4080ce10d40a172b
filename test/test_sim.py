# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""sim_node: the exact LIP step against an independent integrator, and the node in-process."""

from __future__ import annotations

import math
from typing import Iterator

from geometry_msgs.msg import Vector3Stamped
import numpy as np
import pytest
import rclpy
from scipy.integrate import solve_ivp

from bipedplan_ros.ros.paths import CdrPath, PathArrays, read_path
from bipedplan_ros.ros.sim_node import lip_step, SimNode, ZmpReference

OMEGA = math.sqrt(9.81 / 0.8)
T0 = 1_797_000_000_000_000_000


def _integrate(position, velocity, zmp_of_t, duration) -> tuple[np.ndarray, np.ndarray]:
    """solve_ivp of x'' = omega^2 (x - zmp(t)) in x and y, tight tolerances."""
    def rhs(t, s) -> np.ndarray:
        return np.concatenate((s[2:], OMEGA**2 * (s[:2] - zmp_of_t(t))))

    sol = solve_ivp(rhs, (0.0, duration), np.concatenate((position, velocity)),
                    rtol=1e-11, atol=1e-12, max_step=duration / 50)
    return sol.y[:2, -1], sol.y[2:, -1]


def test_lip_step_matches_an_independent_integrator_for_a_linear_zmp() -> None:
    """The closed-form step equals solve_ivp of eq. (1) in both axes.

    For random states and linearly moving ZMPs (residual below 1e-8).
    """
    rng = np.random.default_rng(7)
    for _ in range(20):
        x, v = rng.normal(0, 0.2, 2), rng.normal(0, 0.5, 2)
        p0, p1 = rng.normal(0, 0.2, 2), rng.normal(0, 0.2, 2)
        duration = rng.uniform(0.001, 0.3)
        got = lip_step(x, v, p0, p1, duration, OMEGA)
        want = _integrate(x, v, lambda t: p0 + (p1 - p0) * t / duration, duration)
        assert np.allclose(got[0], want[0], atol=1e-8)
        assert np.allclose(got[1], want[1], atol=1e-8)


def test_lip_step_composes_exactly() -> None:
    """Two half steps under the same linear ZMP give the one full step.

    No integration error accumulates with the rate.
    """
    x, v = np.array([0.1, -0.05]), np.array([0.3, 0.2])
    p0, p1 = np.array([0.0, 0.1]), np.array([0.2, -0.1])
    mid = (p0 + p1) / 2
    half = lip_step(*lip_step(x, v, p0, mid, 0.05, OMEGA), mid, p1, 0.05, OMEGA)
    full = lip_step(x, v, p0, p1, 0.1, OMEGA)
    assert np.allclose(half[0], full[0], atol=1e-13) and np.allclose(half[1], full[1],
                                                                     atol=1e-13)


def _reference(stamps_ns, points) -> PathArrays:
    buffer = CdrPath('world')
    xyz = np.column_stack((points, np.zeros(len(points))))
    buffer.write(int(stamps_ns[0]), np.asarray(stamps_ns), xyz)
    return read_path(buffer.data())


def test_zmp_reference_holds_then_interpolates_between_pose_stamps() -> None:
    """Before any reference the ZMP is held at the initial CoM.

    Afterwards it is linear between the poses and held at the ends; breakpoints are the pose stamps
    inside.
    """
    zmp = ZmpReference(np.array([0.3, 0.1]))
    assert np.allclose(zmp.at(T0), [0.3, 0.1])
    stamps = T0 + np.array([0, 100, 300]) * 10**6
    zmp.set(_reference(stamps, np.array([[0.0, 0.0], [0.1, 0.2], [0.1, -0.2]])))
    assert np.allclose(zmp.at(T0 + 50 * 10**6), [0.05, 0.1])
    assert np.allclose(zmp.at(T0 + 200 * 10**6), [0.1, 0.0])
    assert np.allclose(zmp.at(T0 - 10**9), [0.0, 0.0])
    assert np.allclose(zmp.at(T0 + 10**10), [0.1, -0.2])
    assert zmp.breakpoints(T0 + 50 * 10**6, T0 + 400 * 10**6) == [int(s) for s in stamps[1:]]


@pytest.fixture
def sim() -> Iterator[SimNode]:
    """A SimNode in a private context (not spun: the test drives it)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = SimNode(context=context)
    yield node
    node.destroy_node()
    context.try_shutdown()


def test_sim_node_integrates_exactly_across_reference_poses_and_takes_pushes(sim) -> None:
    """Advancing the node across reference poses equals solve_ivp; pushes act at once.

    Over a long interval that crosses reference poses the node equals solve_ivp under the
    piecewise-linear ZMP; a push adds its velocity at once.
    """
    start = sim._t_ns
    stamps = start + np.array([0, 37, 101, 180, 260]) * 10**6
    points = np.array([[0.0, 0.0], [0.02, 0.05], [0.05, -0.04], [0.1, 0.0], [0.1, 0.0]])
    sim._zmp.set(_reference(stamps, points))
    sim._velocity = np.array([0.1, 0.05])
    sim.advance(start + 250 * 10**6)
    times = (stamps - start) / 1e9

    def zmp_of_t(t) -> np.ndarray:
        return np.array([np.interp(t, times, points[:, 0]), np.interp(t, times, points[:, 1])])

    want_x, want_v = _integrate(np.zeros(2), np.array([0.1, 0.05]), zmp_of_t, 0.25)
    assert np.allclose(sim._position, want_x, atol=1e-7)
    assert np.allclose(sim._velocity, want_v, atol=1e-7)

    sim._t_ns += 100 * 10**9  # the integration is ahead of the clock: the push alone acts
    before = sim._velocity.copy()
    push = Vector3Stamped()
    push.vector.x, push.vector.y = 0.2, -0.3
    sim._on_push(push)
    assert np.allclose(sim._velocity - before, [0.2, -0.3])
    push.vector.x = math.nan
    sim._on_push(push)
    assert np.allclose(sim._velocity - before, [0.2, -0.3])


def test_sim_node_parameters_and_state_message(sim) -> None:
    """The node declares rate, com_height, gravity, initial_x.

    initial_y and world_frame (defaults 500 Hz, 0.8 m, 9.81, origin, 'world') and publishes
    Odometry in world with child frame base_link, identity orientation and z = com_height.
    """
    values = {name: sim.get_parameter(name).value for name in
              ('rate', 'com_height', 'gravity', 'initial_x', 'initial_y', 'world_frame')}
    assert values == {'rate': 500.0, 'com_height': 0.8, 'gravity': 9.81, 'initial_x': 0.0,
                      'initial_y': 0.0, 'world_frame': 'world'}
    state = sim._state
    assert state.header.frame_id == 'world' and state.child_frame_id == 'base_link'
    assert state.pose.pose.orientation.w == 1.0 and state.pose.pose.position.z == 0.8
