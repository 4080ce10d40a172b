# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The MuJoCo biped in closed loop with the planner (no ROS).

It stands, walks, turns, and recovers from pushes, its centre of pressure on the planned
ZMP.

Each scenario runs once (module fixtures) and several tests read its summary. The loop has
no random numbers: a run is the same on every machine and every time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip('mujoco')
pytest.importorskip('mink')

from bipedplan_ros.humanoid.sim import HumanoidSimulation, Push, Summary  # noqa: E402

ARRIVAL = 0.05        # [m] final CoM from the goal
AT_REST = 0.02        # [m/s] final CoM speed
ZMP_RMS = 0.02        # [m] measured CoP against the planned ZMP while walking


def _run(duration: float, goal=None, pushes=()) -> tuple[HumanoidSimulation, Summary]:
    sim = HumanoidSimulation()
    if goal is not None:
        sim.set_goal(*goal)
    for push in pushes:
        sim.add_push(push)
    return sim, sim.run(duration)


def _assert_at(summary: Summary, goal_xy) -> None:
    assert not summary.fell, f'fell at {summary.fall_time:.3f} s'
    assert np.linalg.norm(summary.final_com - np.asarray(goal_xy)) < ARRIVAL
    assert np.linalg.norm(summary.final_com_velocity) < AT_REST


@pytest.fixture(scope='module')
def walk_ahead():
    return _run(8.0, goal=(2.0, 0.0, 0.0))


def test_stands_five_seconds() -> None:
    """Without a goal it stands 5 s where it started, at rest."""
    sim, summary = _run(5.0)
    _assert_at(summary, (0.0, 0.0))
    com = sim.log.arrays()['com']
    assert np.abs(com[:, 2] - sim.params.com_height).max() < 0.01


def test_walks_two_metres_ahead(walk_ahead) -> None:
    """Sent to a goal 2 m ahead it arrives within 5 cm and at rest, without falling."""
    _, summary = walk_ahead
    _assert_at(summary, (2.0, 0.0))


def test_centre_of_pressure_tracks_planned_zmp(walk_ahead) -> None:
    """While walking, the measured CoP stays within 2 cm RMS of the planned ZMP."""
    sim, summary = walk_ahead
    assert sim.log.arrays()['walking'].sum() > 1000        # (it really walked, > 2 s)
    assert summary.zmp_tracking_rms_walking < ZMP_RMS


def test_walks_one_metre_aside() -> None:
    """Sent to a goal 1 m to its left it arrives within 5 cm and at rest."""
    _, summary = _run(9.0, goal=(0.0, 1.0, 0.0))
    _assert_at(summary, (0.0, 1.0))
    assert summary.zmp_tracking_rms_walking < ZMP_RMS


def test_turns_ninety_degrees() -> None:
    """Turning on the spot by 90 degrees it ends facing +y, where it started, at rest."""
    _, summary = _run(6.0, goal=(0.0, 0.0, math.pi / 2))
    _assert_at(summary, (0.0, 0.0))
    assert abs(summary.final_yaw - math.pi / 2) < 0.1


@pytest.mark.parametrize('velocity', [(0.3, 0.0), (0.0, 0.2)], ids=['forward', 'lateral'])
def test_recovers_push_while_walking(velocity) -> None:
    """A push (0.3 m/s forward, 0.2 m/s sideways) mid-walk is absorbed: it still arrives."""
    _, summary = _run(8.0, goal=(2.0, 0.0, 0.0), pushes=[Push(2.0, velocity)])
    _assert_at(summary, (2.0, 0.0))


@pytest.mark.parametrize('velocity', [(0.3, 0.0), (0.0, 0.2)], ids=['forward', 'lateral'])
def test_recovers_push_while_standing(velocity) -> None:
    """A push on a standing robot is absorbed and it comes back to rest on its feet."""
    sim, summary = _run(5.0, pushes=[Push(1.0, velocity)])
    assert not summary.fell
    assert np.linalg.norm(summary.final_com_velocity) < AT_REST
    feet = np.array([foot.position for foot in sim.planner.feet.values()])
    assert np.linalg.norm(summary.final_com - feet.mean(axis=0)) < ARRIVAL


def test_push_impulse_is_mass_times_velocity_change() -> None:
    """A push's force on the torso, over its duration, is the robot's mass times its Δv."""
    sim = HumanoidSimulation()
    sim.add_push(Push(0.5, (0.3, -0.1), duration=0.1))
    step = sim.model.opt.timestep
    impulse = sum(sim.push_force(k * step) for k in range(round(1.0 / step))) * step
    assert impulse == pytest.approx(sim.biped.total_mass * np.array([0.3, -0.1]))


def test_push_speeds_the_com_up() -> None:
    """During a 0.3 m/s push the CoM gains most of it (the ankles already brake)."""
    sim = HumanoidSimulation()
    sim.add_push(Push(0.5, (0.3, 0.0), duration=0.1))
    sim.run(0.5)
    before = sim.log.arrays()['com_velocity'][-1, :2]
    sim.run(0.1)
    after = sim.log.arrays()['com_velocity'][-1, :2]
    assert 0.2 < after[0] - before[0] < 0.3
    assert abs(after[1] - before[1]) < 0.01


def test_fixed_foothold_baseline_absorbs_an_ankle_sized_push() -> None:
    """On one plan held from the start, the capture-point feedback alone absorbs 0.2 m/s.

    The baseline of the push frontier (humanoid.bench): stepping in place on fixed
    footholds and timing, pushed forward mid-step, it comes to rest without falling.
    """
    from bipedplan_ros.humanoid.bench import humanoid_trial

    assert humanoid_trial('forward', 0.5, fixed=True)(0.2)
