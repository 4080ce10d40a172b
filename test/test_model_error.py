# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The planner on a LIP robot that is not its model.

Plans that act late (control_delay), a wrong natural frequency, the robot of
bipedplan_ros.tools.robot itself.
"""

from __future__ import annotations

import numpy as np
import pytest

from bipedplan_ros import Planner, PlannerParams
from bipedplan_ros.tools.robot import Imperfections, LipRobot, walk

GOAL = (2.0, 0.0, 0.0)


def test_control_delay_keeps_the_committed_zmp_and_starts_at_the_measured_state():
    """With control_delay d, every plan starts at the measured state.

    Its ZMP until t + d is the one the previous plan committed, and it is bounded from the state
    predicted at t + d.
    """
    delay = 0.05
    planner = Planner(PlannerParams(control_delay=delay))
    x, v, t = np.zeros(2), np.zeros(2), 0.0
    planner.replan(t, x, v)
    planner.set_goal(*GOAL)
    previous = None
    checked = 0
    for step in range(300):
        if step == 120:
            v = v + [0.15, 0.05]
        plan = planner.replan(t, x, v)
        assert plan.t0 == t
        np.testing.assert_array_equal(plan.position, x)
        if previous is not None and step > 1:
            window = t + np.linspace(0.0, delay, 11)
            np.testing.assert_allclose(plan.evaluate(window)['zmp'],
                                       previous.evaluate(window)['zmp'], atol=1e-9)
            checked += 1
        predicted = plan.propagate(t, x, v, t + delay)
        state = plan.evaluate(np.array([t + delay]))
        np.testing.assert_allclose(state['com'][0], predicted[0], atol=1e-9)
        assert np.all(np.abs(plan.boundedness_error) < 1e-6)
        previous = plan
        x, v = plan.propagate(t, x, v, t + 0.01)
        t += 0.01
    assert checked > 200


@pytest.mark.parametrize('delay', [0.02, 0.06, 0.1])
def test_plans_acting_late_with_control_delay_walk_to_the_goal_through_a_push(delay):
    """A robot on which every plan acts ``delay`` after its state.

    Planned for with control_delay = delay, is pushed and still ends at rest within 3 cm of its
    goal.
    """
    params = PlannerParams(control_delay=delay)
    robot = LipRobot(params.omega, 0.002, Imperfections(delay=delay))
    result = walk(Planner(params), robot, GOAL, 8.0, pushes=[(1.3, (0.1, 0.05))])
    assert not result.diverged
    assert np.linalg.norm(result.final_position - GOAL[:2]) < 0.03
    assert result.final_speed < 0.01


@pytest.mark.parametrize('ratio', [1.05, 1.1])
def test_a_wrong_natural_frequency_still_ends_at_rest_on_the_goal(ratio):
    """A robot whose omega is 5-10 % above the planner's walks to the goal and rests.

    Its CoM is 10-20 % lower than modelled; it ends at rest within 3 cm, without extra steps at the
    end.
    """
    params = PlannerParams()
    robot = LipRobot(params.omega, 0.002, Imperfections(omega_ratio=ratio))
    planner = Planner(params)
    result = walk(planner, robot, GOAL, 9.0)
    assert not result.diverged and result.not_capturable == 0
    assert np.linalg.norm(result.final_position - GOAL[:2]) < 0.03
    assert result.final_speed < 0.01
    assert not planner.last_plan.footsteps


def test_the_robot_is_an_exact_lip_and_its_imperfections_do_what_they_say():
    """LipRobot: with a constant ZMP it follows the closed form of the LIP with its own omega.

    Noise is seeded; a delayed robot applies the plan made that long before.
    """
    omega = 3.5

    class Constant:
        def __init__(self, value):
            self.value = np.asarray(value, float)

        def evaluate(self, t):
            return {'zmp': np.tile(self.value, (len(t), 1))}

    robot = LipRobot(omega, 0.002, Imperfections(omega_ratio=1.2))
    robot.position, robot.velocity = np.array([0.01, 0.0]), np.array([0.0, 0.02])
    for _ in range(100):
        robot.step(Constant([0.0, 0.0]))
    w, t = 1.2 * omega, 0.2
    want_x = 0.01 * np.cosh(w * t)
    want_y = 0.02 / w * np.sinh(w * t)
    np.testing.assert_allclose(robot.position, [want_x, want_y], rtol=1e-9)
    a, b = (LipRobot(omega, 0.002, Imperfections(position_noise=0.01, seed=7)).measure()
            for _ in range(2))
    np.testing.assert_array_equal(a[1], b[1])
    late = LipRobot(omega, 0.002, Imperfections(delay=0.004))
    for value in ([1.0, 0.0], [2.0, 0.0], [3.0, 0.0]):
        late.step(Constant(value))
    np.testing.assert_array_equal(late.applied_zmp, [1.0, 0.0])


@pytest.mark.parametrize('push', [(0.2, 0.1), (0.3, 0.0), (-0.2, 0.0), (0.0, 0.2)])
def test_a_push_that_needs_the_whole_step_range_still_stops_at_the_goal(push):
    """After a push that puts the next step at its limit the walk slows down.

    The push puts the next step at its length or width limit; earlier touchdowns keep a reserve of
    the step range instead of running on at the limit past the goal: it ends at rest within 3 cm of
    it, never farther than 5 cm ahead.
    """
    params = PlannerParams()
    robot = LipRobot(params.omega, 0.002, Imperfections())
    result = walk(Planner(params), robot, GOAL, 8.0, pushes=[(1.3, push)])
    assert not result.diverged
    assert np.linalg.norm(result.final_position - GOAL[:2]) < 0.03
    assert result.final_speed < 0.01
    assert result.positions[:, 0].max() < GOAL[0] + 0.05
